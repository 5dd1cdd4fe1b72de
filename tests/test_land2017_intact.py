"""Land 2017 in a coupled run (issue 18 item 7): the "intact" parameter set of simcardems' coupled
ORd-Land / ToR-ORd-Land models as the default, the skinned crossbridge set by name.

The twitch of a paced TT06 epicardial cell (1 Hz, isometric, lambda = 1) drives each set. The
skinned set (Ca50 2.5 uM) barely responds to TT06's Ca_i (peak 0.86 uM): T_A about 0.5 kPa, the
0.02 % contraction of the issue. The intact set (Ca50 0.805 uM, T_ref 120 kPa) gives a twitch of
tens of kPa; Land 2012 (TT06 set) is unchanged at docs/models.md's "about 24 kPa".
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from emsolver.active import PRESETS, LandParameters2017, make_active_model, preset_parameters
from emsolver.app.loading import load_config
from emsolver.errors import ConfigError
from emsolver.ionic.cell import run_cell

STIM = 100.0     # ms, run_cell's stimulus start within the beat


def _replayed_peak(model, cai, dt):
    """Peak isometric tension of `model` on the Ca_i transient `cai`, replayed twice (the
    first pass forgets the model's initial state). The cell does not feel the tension (TT06
    + Land is one-way coupled at lambda = 1), so this is the model run beside the cell."""
    out, peak, lam, zero = np.zeros(1), 0.0, np.ones(1), np.zeros(1)
    cai = cai.reshape(-1, 1)
    for sweep in range(2):
        for c in cai[:-1]:
            model.step(dt, c, lam, zero)
            if sweep:
                model.tension(lam, out)
                peak = max(peak, out[0])
    return peak


def test_intact_is_the_default_and_skinned_is_the_ode_set():
    intact, skinned = LandParameters2017(), LandParameters2017.skinned()
    # simcardems fully_coupled_Tor_Land / ORdmm_Land default_parameters (ms, uM, kPa)
    assert (intact.ca50_ref, intact.T_ref, intact.k_u, intact.k_uw, intact.k_ws,
            intact.n_tm, intact.tm_cap) == (0.805, 120.0, 0.04, 0.182, 0.012, 2.4, 100.0)
    # crossbridge 0.5.0 land2017.ode (the set tests/test_land.py integrates)
    assert (skinned.ca50_ref, skinned.T_ref, skinned.k_u, skinned.n_tm) == (2.5, 40.5, 1.0, 2.2)
    assert skinned.tm_cap == float("inf")
    assert make_active_model("land2017", 1).params == intact
    assert make_active_model("land2017", 1, preset="skinned").params == skinned
    assert make_active_model("land2017", 1, preset="skinned", T_ref=60.0).params.T_ref == 60.0
    with pytest.raises(ValueError, match="carp"):
        make_active_model("land2017", 1, preset="carp")


def test_config_preset_per_model():
    from emsolver.app.build import build_active_model
    cfg = load_config(None, ["active.model=land2017"])
    assert cfg.active.preset == "default"
    # without velocity dependence (the default) Zs, Zw are switched off: A_eff = 0
    assert build_active_model(cfg, 2).params == dataclasses.replace(LandParameters2017(),
                                                                    A_eff=0.0)
    cfg = load_config(None, ["active.model=land2017", "active.velocity_dependence=true"])
    assert build_active_model(cfg, 2).params == LandParameters2017()
    cfg = load_config(None, ["active.model=land2017", "active.preset=skinned",
                             "active.velocity_dependence=true"])
    assert build_active_model(cfg, 2).params == LandParameters2017.skinned()
    cfg = load_config(None, ["active.preset=carp"])      # Land 2012's second set still works
    assert build_active_model(cfg, 2).params.T_ref == 117.1
    assert build_active_model(load_config(None, []), 2).params == dataclasses.replace(
        preset_parameters("land2012"), A1=0.0, A2=0.0)
    with pytest.raises(ConfigError, match="active.preset = 'intact' is not a land2012"):
        load_config(None, ["active.preset=intact"])
    with pytest.raises(ConfigError, match="active.preset = 'tt06' is not a land2017"):
        load_config(None, ["active.model=land2017", "active.preset=tt06"])


@pytest.mark.serial   # a check of the numbers; 2 ranks = 1 rank is tested apart
def test_tt06_twitch_amplitudes():
    r = run_cell(active="land2017", beats=10, dt=0.02, active_beats=2)   # the intact default
    t, ta = r["t"], r["traces"]["T_A"]
    peak_i, ttp_i, rest_i = float(ta.max()), float(t[np.argmax(ta)] - STIM), float(ta[0])
    print(f"Land 2017 intact: peak T_A {peak_i:.2f} kPa, {ttp_i:.0f} ms after the stimulus, "
          f"diastolic {rest_i:.3f} kPa")
    # A twitch activates part of the maximal tension T_ref h(1) = 120 kPa: CaTRPN peaks near
    # (0.86/0.805)^2 / (1 + (0.86/0.805)^2) = 0.53 at TT06's Ca_i peak. Measured 54.9 kPa,
    # 156 ms to peak, 0.11 kPa at diastole.
    assert 0.2 * 120.0 < peak_i < 0.6 * 120.0
    assert 100.0 < ttp_i < 250.0        # human isometric twitch: peak 0.1-0.25 s after the AP
    assert rest_i < 0.01 * peak_i       # relaxed at diastole

    # the other sets on the same Ca_i transient (the last beat's), isometric as in the cell driver
    cai = r["traces"]["Ca_i"]
    peak_s = _replayed_peak(make_active_model("land2017", 1, preset="skinned"), cai, 0.02)
    assert peak_s < 1.0                 # the 0.63 kPa: Ca_i << Ca50 = 2.5 uM
    peak_12 = _replayed_peak(make_active_model("land2012", 1), cai, 0.02)
    print(f"skinned {peak_s:.3f} kPa, Land 2012 {peak_12:.2f} kPa")
    assert abs(peak_12 - 24.0) < 1.0    # docs/models.md: "about 24 kPa" (TT06 set)


TINY = ["tissue.size=[0.2, 0.1]", "tissue.mech_cells=[4, 2]", "tissue.refinement=2",
        "case.dt=0.1", "case.t_end=60", "case.scenario=S2", "cell.prepace_beats=1",
        "output.vtx_interval=0", "output.snapshots=[]", "output.plots=false",
        "output.electrodes=[]", "output.checkpoint_interval=0", "active.model=land2017",
        'stimuli=[{lower=[0.0, 0.0], upper=[0.025, 0.1]}]', 'probes=[{name="A", x=[0.1, 0.05]}]']


@pytest.mark.serial   # S enters at quadrature points as T_A does; 2-rank runs: test_coupled
def test_intact_set_in_a_coupled_run(tmp_shared):
    """60 ms of a coupled run with the intact set: past the 27 ms at which the explicitly
    handed-over T_A diverged (the default case), the tension rises to tens of kPa. (The strip
    is on rollers, nearly isometric: lambda moves by 0.02 %; the contraction of the default case
    is in the report.)"""
    from mpi4py import MPI

    from emsolver.app.run import run_case
    from emsolver.outputs.iohelpers import read_csv
    info = run_case(load_config(None, TINY), tmp_shared, progress=False)
    assert info["status"] == "finished"
    if MPI.COMM_WORLD.rank == 0:
        p = read_csv(tmp_shared / "probes.csv")
        print(f"t = 60 ms: T_A {p['A.T_A'][-1]:.2f} kPa, lambda {p['A.lambda'][-1]:.4f}")
        assert p["A.T_A"].max() > 5.0      # kPa (measured 21.8); the skinned set stays < 1
        assert np.all(np.isfinite(p["A.lambda"]))
