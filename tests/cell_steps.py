"""Test helpers shared by the cell-model tests: TT06's CellML through the generated path, and
the comparison of one IMEX step of two cell models from states along a recorded beat."""
from __future__ import annotations

import pathlib

import numpy as np

from emsolver.ionic import generated

# TT06's epicardial CellML through the generated path, stepped as the hand kernel steps it
# (R_prime, affine in itself, by forward Euler as tt06.py does).
TT06_EPI = (pathlib.Path(generated.__file__).parent / "data" / "tt06"
            / "ten_tusscher_model_2006_epi.cellml")
# Its generated module is stored in tests/data/generated_tt06/ (used while its key is current;
# test_generated_cell.py checks that it is, and, slow, that the generator still makes it).
TT06_SPEC = generated.ModelSpec(name="TT06 CellML epi", sources=(str(TT06_EPI),),
                                cell_type_names=("epi",), euler_states=("R_prime",),
                                shipped=str(pathlib.Path(__file__).resolve().parent / "data"
                                            / "generated_tt06"))


def assert_same_steps(cell, reference, beat: np.ndarray, dt: float, states_rtol: float,
                      iion_rtol: float, iion_atol: float, ionic_current: bool = False) -> None:
    """From 10 states of `beat` (rows: samples of the reference's states, 1 point), one IMEX
    step of each model (V held, base.CellModel.step): the new states agree to states_rtol and
    the I_ion both return to (iion_rtol, iion_atol); with ionic_current, so does `cell`'s
    ionic_current at the new states."""
    for k in range(0, beat.shape[0], beat.shape[0] // 10):
        cell.states[:, 0] = beat[k]
        reference.states[:, 0] = beat[k]
        v = beat[k, :1].copy()
        i_cell, i_ref = np.zeros(1), np.zeros(1)
        cell.step(v, dt, i_cell)
        reference.step(v, dt, i_ref)
        np.testing.assert_allclose(cell.states, reference.states, rtol=states_rtol,
                                   atol=1e-300)
        np.testing.assert_allclose(i_cell, i_ref, rtol=iion_rtol, atol=iion_atol)
        if ionic_current:
            cell.ionic_current(v, i_cell)
            np.testing.assert_allclose(i_cell, i_ref, rtol=iion_rtol, atol=iion_atol)


def shipped_module(spec: generated.ModelSpec) -> pathlib.Path:
    """The one module in spec.shipped, checked to carry today's key (a stale one would make
    every new machine generate the model again: refresh it with generated.ship(spec))."""
    names = sorted(p.name for p in pathlib.Path(spec.shipped).glob("*.py"))
    assert names == [f"{generated.generated_key(spec)}.py"]
    return pathlib.Path(spec.shipped) / names[0]
