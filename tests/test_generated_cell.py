"""The generated cell-model path (emsolver/ionic/generated.py).

* TT06 from its CellML (emsolver/ionic/data/tt06/, epi) through myokit + gotranx + numba equals
  the hand-written kernels of emsolver/ionic/tt06.py (exact formulas, lut=False; f_atp = 0 and
  no I_sac: the CellML part) to round-off: one IMEX step from states taken along a beat, and
  a whole beat under the Godunov splitting. The scheme is the same (Rush-Larsen for the 12
  gates, forward Euler for the rest; R_prime, affine in itself and so a Rush-Larsen candidate,
  is named in euler_states because the hand kernel steps it by forward Euler).
* A user's model (tests/data/mitchell_schaeffer_mV.cellml: Mitchell & Schaeffer 2003 in mV,
  written by myokit without annotations, so V and the stimulus are found by myokit's guesses):
  its gate h, affine with constant coefficient -1/tau_close on the plateau, is stepped by
  Rush-Larsen, exact there: h^{n+1}/h^n = exp(-dt/tau_close) to round-off.
* Bad model files: one clear CellModelError (a ValueError; the CLI exits 2) each.
"""
from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
from cell_steps import TT06_SPEC, assert_same_steps, shipped_module

from emsolver.ionic import generated
from emsolver.ionic.tt06 import TT06

pytestmark = pytest.mark.serial

DATA = pathlib.Path(__file__).resolve().parent / "data"
MS = DATA / "mitchell_schaeffer_mV.cellml"


def test_the_stored_generated_tt06_is_current():
    """tests/data/generated_tt06/ holds the module of today's key (else the tests generate it
    again, ~6 s; refresh: scripts/run python -c "import sys; sys.path.insert(0, 'tests');
    from cell_steps import TT06_SPEC; from emsolver.ionic import generated;
    generated.ship(TT06_SPEC)")."""
    shipped_module(TT06_SPEC)


@pytest.mark.slow
def test_the_stored_generated_tt06_is_what_the_generator_makes():
    assert shipped_module(TT06_SPEC).read_text() == generated.generate_source(TT06_SPEC)


@pytest.fixture(scope="module")
def tt06_pair():
    gen = generated.GeneratedCell(TT06_SPEC, 1, Ko=5.4)
    hand = TT06(1, cell_type="epi", lut=False)
    return gen, hand


def test_generated_tt06_has_the_protocol(tt06_pair):
    gen, hand = tt06_pair
    assert gen.state_names == hand.state_names          # the CellML names, V first
    assert gen.calcium_index == hand.state_names.index("Ca_i")
    assert gen.region_fields == ("Ko",)                 # no K_ATP in the CellML
    assert gen.cell_type_names == ("epi",) and gen.cell_type.dtype == np.int8
    assert set(gen.gates) == {"Xr1", "Xr2", "Xs", "m", "h", "j", "d", "f", "f2", "fCass",
                              "s", "r"}
    np.testing.assert_array_equal(gen.states, hand.states)   # the CellML initial states


def test_generated_tt06_equals_hand_kernel(tt06_pair):
    """A 1000 ms beat at dt 0.01 (Godunov, stimulus at 10 ms): every state within 1e-7 of
    its range and V within 1e-5 mV, sampled every 0.1 ms (measured: 5.7e-7 mV). The two agree
    to ~1e-15 per step except where V passes within 0.03 mV of 15 mV, the removable
    singularity of the I_CaL GHK factor: there the CellML patches it by linear interpolation
    over [14.999, 15.001] mV (and gotranx by a Taylor series within 0.027 mV), the hand kernel by
    the exact limit's series (|x| < 1e-4), ~1e-9 apart; before the upstroke reaches 15 mV the
    beats agree to 1e-10 mV. Then one IMEX step (V held) from 10 states of the beat: equal to
    1e-12 relative, and so are the I_ion the step and ionic_current return."""
    gen, hand = tt06_pair
    kw = dict(stim_start=10.0, stim_amplitude=-52.0, record_every=10)
    rg = gen.pace(0.01, 100000, **kw)[:, :, 0]
    rh = hand.pace(0.01, 100000, **kw)[:, :, 0]
    assert rh[:, 0].max() > 30.0 and rh[-1, 0] < -80.0          # a whole action potential
    scale = np.abs(rh).max(axis=0)
    assert np.abs(rg[:, 0] - rh[:, 0]).max() < 1e-5
    # the first 20 ms (samples every 0.1 ms): upstroke and spike, V jumping over 15 mV; the
    # notch first dwells near 15 mV at ~22.8 ms
    assert np.abs(rg[:200, 0] - rh[:200, 0]).max() < 1e-10
    assert (np.abs(rg - rh) / scale).max() < 1e-7
    assert_same_steps(gen, hand, rh, 0.01, states_rtol=1e-12, iion_rtol=1e-12, iion_atol=1e-12,
                      ionic_current=True)


def test_user_model_rush_larsen_is_exact_for_a_linear_gate():
    cell = generated.GeneratedCell(generated.ModelSpec(name="MS", sources=(str(MS),)), 1)
    assert cell.state_names == ("V", "h") and cell.gates == ("h",)
    assert cell.region_fields == () and cell.calcium_index == -1
    dt = 0.01
    rec = cell.pace(dt, 40001, stim_start=10.0, stim_amplitude=-50.0, record_every=1)[:, :, 0]
    V, h = rec[:, 0], rec[:, 1]
    assert V[0] == -80.0 and V.max() > 10.0             # rests at V_rest, then fires
    u = (V + 80.0) / 100.0
    plateau = np.nonzero(u[:-1] >= cell.params["u_gate"])[0]
    plateau = plateau[plateau > 1200]                   # once the upstroke is over
    assert plateau.size > 10000
    ratio = h[plateau + 1] / h[plateau]
    np.testing.assert_allclose(ratio, math.exp(-dt / cell.params["tau_close"]), rtol=1e-13)


def test_unreadable_file_is_one_clear_error(tmp_path):
    bad = tmp_path / "broken.cellml"
    bad.write_text("<model name='x' xmlns='http://www.cellml.org/cellml/1.0#'><component")
    with pytest.raises(generated.CellModelError, match="could not be read as CellML"):
        generated.compile_model(generated.ModelSpec(name="broken", sources=(str(bad),)))
    with pytest.raises(generated.CellModelError, match="does not exist"):
        generated.compile_model(generated.ModelSpec(name="gone",
                                                    sources=(str(tmp_path / "no.cellml"),)))


def test_model_without_membrane_potential_is_one_clear_error(tmp_path):
    """A valid CellML (a decaying concentration, no voltage anywhere)."""
    no_v = tmp_path / "no_v.cellml"
    no_v.write_text(_NO_V)
    with pytest.raises(generated.CellModelError, match="no membrane potential"):
        generated.compile_model(generated.ModelSpec(name="no V", sources=(str(no_v),)))


_NO_V = """<?xml version='1.0' encoding='UTF-8'?>
<model name="decay" xmlns="http://www.cellml.org/cellml/1.0#"
       xmlns:cellml="http://www.cellml.org/cellml/1.0#">
  <units name="ms"><unit prefix="milli" units="second"/></units>
  <units name="mM"><unit prefix="milli" units="mole"/><unit exponent="-1" units="litre"/></units>
  <units name="per_ms"><unit exponent="-1" units="ms"/></units>
  <component name="pool">
    <variable name="time" units="ms"/>
    <variable name="c" initial_value="1" units="mM"/>
    <variable name="k" initial_value="0.1" units="per_ms"/>
    <math xmlns="http://www.w3.org/1998/Math/MathML">
      <apply><eq/><apply><diff/><bvar><ci>time</ci></bvar><ci>c</ci></apply>
        <apply><times/><apply><minus/><ci>k</ci></apply><ci>c</ci></apply></apply>
    </math>
  </component>
</model>
"""


def test_cli_user_model_and_bad_files(tmp_path):
    """`emsolver cell --model file --file M.cellml`: the same outputs as for TT06 (every state,
    no Ca_i here); an unreadable file or one without V is one error line and exit 2."""
    from emsolver.app import cli
    assert cli.main(["cell", "--model", "file", "--file", str(MS), "--beats", "1",
                     "--stim-amplitude", "-50", "--outdir", str(tmp_path)]) == 0
    assert (tmp_path / "traces.csv").read_text().splitlines()[0] == "t,V,h"
    saved = (tmp_path / "biomarkers.json").read_text()
    assert '"model": "file"' in saved and '"APD90"' in saved and "Ca_i" not in saved
    bad = tmp_path / "bad.cellml"
    bad.write_text("not xml")
    no_v = tmp_path / "no_v.cellml"
    no_v.write_text(_NO_V)
    for path, match in ((bad, "could not be read"), (no_v, "no membrane potential")):
        with pytest.raises(SystemExit) as e:
            cli.main(["cell", "--model", "file", "--file", str(path)])
        assert e.value.code == 2 and match in str(e.value)
    assert cli.main(["cell", "--model", "file"]) == 2              # no --file
