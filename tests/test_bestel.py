"""The benchmark's Bestel curves (emsolver/mechanics/bestel.py): the active stress tau(t) and the cavity
pressures p(t) of Arostica et al. 2025 (CMAME 435:117485), their active model and config.

References: scipy's solve_ivp (DOP853, rtol 1e-12) on the same ODE; the closed form
tau = sigma_0 (1 - exp(-a_max t)) when the switches are held on; and the key values the
benchmark's own problem files assert (finsberg/cardiac_benchmark tests/test_active_model.py and
test_pressue_model.py: max tau = 118068.748 Pa, max p = 16073.142 Pa, sampled at
t = k dt - alpha_f dt, dt = 1 ms, alpha_f = 0.4, by Radau at scipy's default rtol 1e-3).
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from emsolver.active import make_active_model
from emsolver.app.loading import load_config
from emsolver.config import ConfigError
from emsolver.mechanics.bestel import (PRESSURE_PRESETS, BestelActivation, BestelCurve,
                                       activation_curve, pressure_curve)
from emsolver.mechanics.cavity import pressure_curve as load_pressure_curve

T_BENCH = np.arange(1, 1000) - 0.4      # ms: the benchmark's evaluation times (alpha_f = 0.4)
ODE_RTOL = 1e-6                         # of the peak: RK4 at h = 0.05 ms across |a|_+'s kinks


def reference(curve, times):
    sol = solve_ivp(lambda t, y: [curve.rate(t, y[0])], (0.0, float(times[-1])), [0.0],
                    t_eval=times, method="DOP853", rtol=1e-12, atol=1e-12, max_step=0.5)
    assert sol.success
    return sol.y[0]


@pytest.mark.serial   # 0-D curves: no mesh, nothing distributed
@pytest.mark.parametrize("name", ["activation", *PRESSURE_PRESETS])
def test_curve_matches_solve_ivp(name):
    curve = activation_curve() if name == "activation" else pressure_curve(name)
    y, ref = curve.sample(T_BENCH), reference(curve, T_BENCH)
    np.testing.assert_allclose(y, ref, atol=ODE_RTOL * np.abs(ref).max())


def test_held_switches_give_the_closed_form():
    """f = 1 on [0, 1000] ms (t_sys far before, t_dias far after): tau' = a_max (sigma_0 - tau)."""
    p = BestelActivation(t_sys=-1e4, t_dias=1e5)
    t = np.linspace(0.0, 1000.0, 501)
    exact = p.sigma_0 * (1 - np.exp(-p.a_max * t))
    np.testing.assert_allclose(BestelCurve(p).sample(t), exact, rtol=1e-10, atol=1e-10)


@pytest.mark.serial   # 0-D curves: no mesh, nothing distributed
def test_benchmark_published_peaks():
    """Our accurate curves against the values the benchmark's files assert (computed by Radau at
    rtol 1e-3, so agreement to 1e-3 is what those values carry). Measured: tau 118.1058 vs
    118.0687 kPa (3.1e-4), p 16.0739 vs 16.0731 kPa (4.7e-5); the peaks at 479.6 and 481.6 ms
    (just before t_dias = 484 ms, where the decay takes over)."""
    tau, p = activation_curve().sample(T_BENCH), pressure_curve("lv").sample(T_BENCH)
    assert tau.max() == pytest.approx(118.06874829471917, rel=1e-3)
    assert p.max() == pytest.approx(16.073142358747114, rel=1e-3)
    assert T_BENCH[tau.argmax()] == pytest.approx(479.6) and T_BENCH[p.argmax()] == 481.6
    # diastole: tau decays at |a_min| = 0.03/ms, ~0 by the end of the beat; p keeps its
    # preload sigma_pre/|b| -> 0 as g_pre switches off
    assert tau[-1] < 1e-3 * tau.max() and p[-1] < 1e-2 * p.max()
    # the BiV: LV above RV, both peaking around the end of systole
    lv, rv = (pressure_curve(k).sample(T_BENCH) for k in ("biv-lv", "biv-rv"))
    assert lv.max() == pytest.approx(16.4886, rel=1e-4) and rv.max() == pytest.approx(4.1631,
                                                                                      rel=1e-4)


def test_curve_is_a_pure_function_of_time():
    a, b = activation_curve(), activation_curve()
    late = a(700.0)
    assert [a(t) for t in (10.0, 300.3, 0.0)] == [b(t) for t in (10.0, 300.3, 0.0)]
    assert a(700.0) == late == b(700.0) and a(-5.0) == 0.0


def test_active_model_steps_the_curve_and_restores_from_its_state():
    model = make_active_model("bestel", 3, sigma_0=100.0)
    curve = activation_curve(sigma_0=100.0)
    out = np.empty(3)
    for _ in range(300):
        model.step(1.0, np.zeros(3), np.ones(3), np.zeros(3))
    model.tension(np.ones(3), out)
    np.testing.assert_allclose(out, curve(300.0), rtol=1e-12)
    assert out[0] > 10.0
    saved = model.states.copy()
    model.step(1.0, 0.0, 1.0, 0.0)
    model.states[:] = saved                 # a rewind: the time is a state
    model.step(1.0, 0.0, 1.0, 0.0)
    model.tension(1.0, out)
    assert out[0] == curve(301.0)


def test_bad_time_tables_are_refused():
    with pytest.raises(ValueError, match="t_sys"):
        make_active_model("bestel", 2, t_sys=500.0)
    with pytest.raises(ValueError, match="a_min"):
        BestelActivation(a_min=0.01)
    with pytest.raises(ValueError, match="t_sys_pre"):
        pressure_curve("lv", t_sys_pre=490.0)
    with pytest.raises(ValueError, match="preset"):
        pressure_curve("rv")


LOAD = ["mechanics.loads=[{type = \"pressure\", where = \"top\", curve = \"bestel\"}]"]


def test_config_pressure_curve_bestel():
    cfg = load_config(None, ["mechanics.loads=[{type = \"pressure\", where = \"top\", curve = "
                             "\"bestel\", bestel = {preset = \"biv-rv\", sigma_mid = 5.0}}]"])
    p = load_pressure_curve(cfg.mechanics.loads[0])
    ref = pressure_curve("biv-rv", sigma_mid=5.0)
    assert p(300.0) == ref(300.0) and p(300.0) != pressure_curve("biv-rv")(300.0)


@pytest.mark.parametrize("overrides, key", [
    (["active.model=bestel", "active.bestel.t_dias=100"], "active.bestel.t_sys"),
    (["active.model=bestel", "active.bestel.a_min=0.01"], "active.bestel.a_min"),
    (["active.bestel.sigma_0=10"], "active.bestel"),
    (["mechanics.loads=[{type = \"pressure\", where = \"top\", curve = \"bestel\", "
      "bestel = {t_sys_pre = 500.0}}]"], "mechanics.loads[0].bestel.t_sys_pre"),
    (["mechanics.loads=[{type = \"pressure\", where = \"top\", "
      "bestel = {preset = \"biv-lv\"}}]"], "mechanics.loads[0].bestel"),
])
def test_config_errors_name_the_key(overrides, key):
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        load_config(None, overrides)


def test_config_active_bestel_builds_the_model():
    from emsolver.app.build import build_active_model, build_material
    from emsolver_forms.materials import ActiveSecondPiolaFibreStress
    cfg = load_config(None, ["active.model=bestel", "active.bestel.sigma_0=90"])
    model = build_active_model(cfg, 4)
    assert model.params == BestelActivation(sigma_0=90.0)
    assert isinstance(build_material(cfg).active, ActiveSecondPiolaFibreStress)
    assert math.isclose(model.curve(200.0), activation_curve(sigma_0=90.0)(200.0))


def test_a_run_with_the_bestel_tension_follows_the_curve(tmp_shared):
    """End to end (pre-pacing included, which must leave the model's clock at t = 0): the
    probed T_A of a tiny coupled run is tau(t) of the curve."""
    from mpi4py import MPI

    import emsolver.app.run as run_mod
    from emsolver.outputs.iohelpers import read_csv
    fast = dict(t_sys=0.5, t_dias=3.0, gamma=0.2, a_max=1.0, sigma_0=5.0)
    cfg = load_config(None, ["tissue.size=[0.2, 0.1]", "tissue.mech_cells=[4, 2]",
                             "tissue.refinement=2", "case.dt=0.1", "case.t_end=4",
                             "cell.prepace_beats=1", "output.interval=0.5",
                             "output.vtx_interval=0", "output.plots=false",
                             "output.snapshots=[]", 'probes=[{name="A", x=[0.1, 0.05]}]',
                             "active.model=bestel"]
                      + [f"active.bestel.{k}={v}" for k, v in fast.items()])
    run_mod.run_case(cfg, tmp_shared, progress=False)
    if MPI.COMM_WORLD.rank == 0:
        probes = read_csv(tmp_shared / "probes.csv")
        curve = activation_curve(**fast)
        expected = curve.sample(probes["t"])
        assert expected.max() > 4.0
        np.testing.assert_allclose(probes["A.T_A"], expected, rtol=1e-6, atol=1e-9)
