"""Metabolite sensitivity of the Land models (emsolver/active/metabolites.py): the fitted forms
reproduce the skinned-muscle data they cite; in Land 2012 and 2017 the steady-state force-Ca
curve moves by s_Ca on the Ca axis and its maximum by s_T (so Kentish 1986's 20 mM Pi point is
reproduced by the models themselves); a tissue region with ischemic Pi and pH develops less
tension; a region at the reference Pi and pH changes nothing, bit for bit; bad input is one
ConfigError."""
import functools
import math

import numpy as np
import pytest

from emsolver.active import Land2012, Land2017, LandParameters, MetaboliteSensitivity
from emsolver.active import myofilament_scales
from emsolver.app.loading import config_from_dict, load_config
from emsolver.errors import ConfigError

S = MetaboliteSensitivity()
PI_REF, PH_REF = 2.0, 7.2        # the config defaults (active.Pi, active.pH)


@pytest.mark.serial
def test_the_fits_reproduce_the_skinned_muscle_data():
    # Kentish 1986 (J Physiol 370:585): 20 mM Pi vs Pi-free, maximal force 31 %, Ca50 8.3 -> 19.8 uM
    assert S.force(20.0, 7.0) / S.force(0.0, 7.0) == pytest.approx(0.31, rel=1e-12)
    assert S.ca50(20.0, 7.0) / S.ca50(0.0, 7.0) == pytest.approx(19.8 / 8.3, rel=1e-12)
    # Ricciardi et al. 1994 (J Mol Cell Cardiol 26:601): pH 7.0 -> 6.6 -> 6.2, force -30 %, -49 %;
    # one log-linear slope through both points: residuals 1.6 % and 0.8 % (stated tolerance 2 %)
    assert S.force(2.0, 6.6) / S.force(2.0, 7.0) == pytest.approx(0.70, rel=0.02)
    assert S.force(2.0, 6.2) / S.force(2.0, 7.0) == pytest.approx(0.51, rel=0.02)
    # Fabiato & Fabiato 1978 (J Physiol 276:233): pH 7.40 -> 6.20 raises Ca50 about 5-fold
    assert S.ca50(2.0, 6.2) / S.ca50(2.0, 7.4) == pytest.approx(5.0, rel=1e-12)
    # the reference is 1 exactly; ischemia (Pi 15 mM, pH 6.6) depresses and desensitises
    assert myofilament_scales(PI_REF, PH_REF, PI_REF, PH_REF) == (1.0, 1.0)
    s_t, s_ca = myofilament_scales(15.0, 6.6, PI_REF, PH_REF)
    assert s_t == pytest.approx(0.458 * 0.600, rel=2e-3) and s_ca == pytest.approx(1.791 * 2.236,
                                                                                   rel=2e-3)
    with pytest.raises(ValueError, match="Pi"):
        myofilament_scales(-1.0, 7.0, PI_REF, PH_REF)


def _steady_force(model, cai_mM, t_total=4000.0, dt=5.0):
    """Isometric (lambda = 1) steady-state tension at each point's Ca_i."""
    n = model.num_points
    for _ in range(int(t_total / dt)):
        model.step(dt, cai_mM, np.ones(n), np.zeros(n))
    out = np.empty(n)
    model.tension(np.ones(n), out)
    return out


def _half_activation(ca_uM, force):
    """Ca at half of the maximal force, by log-linear interpolation of a monotone curve."""
    half = 0.5 * force[-1]
    k = np.searchsorted(force, half)
    w = (half - force[k - 1]) / (force[k] - force[k - 1])
    return 10.0 ** ((1 - w) * np.log10(ca_uM[k - 1]) + w * np.log10(ca_uM[k]))


@pytest.mark.serial
@pytest.mark.parametrize("make", [lambda n: Land2012(n, LandParameters(A1=0.0, A2=0.0)),
                                  lambda n: Land2017(n)], ids=["land2012", "land2017"])
def test_force_pca_curve_of_the_models_moves_as_kentish_1986(make):
    """20 mM Pi against Pi-free (pH 7.0): the models' own steady-state force-Ca curves have
    their half-activating Ca 19.8/8.3 times higher (within the grid's 0.5 %) and their maximal
    force at 31 % (at 1 mM Ca, saturating: within 0.1 %)."""
    ca_uM = np.concatenate([np.logspace(-1.5, 2.0, 281), [1000.0]])
    n = len(ca_uM)
    s_t, s_ca = myofilament_scales(20.0, 7.0, 0.0, 7.0)
    curves = []
    for scales in ((1.0, 1.0), (s_t, s_ca)):
        model = make(n)
        model.set_myofilament_scales(*scales)
        curves.append(_steady_force(model, ca_uM * 1e-3))
    base, pi20 = curves
    assert np.all(np.diff(base) >= 0) and np.all(np.diff(pi20) >= 0)
    assert pi20[-1] / base[-1] == pytest.approx(0.31, rel=1e-3)
    shift = _half_activation(ca_uM, pi20) / _half_activation(ca_uM, base)
    assert shift == pytest.approx(19.8 / 8.3, rel=5e-3)


# a coarse tissue, its left edge stimulated (a plane wave through both halves)
TISSUE = ("tissue.mech_cells=[4, 4]", "tissue.refinement=4", "case.t_end=120.0",
          "case.mechanics_every=10", "cell.prepace_beats=0", "output.plots=false",
          "stimuli=[{lower=[0.0, 0.0], upper=[0.1, 1.0]}]")
# the right half (its edges on the tissue's boundary are region edges too: membership 1/2 there)
ZONE = {"shape": "box", "lower": [0.5, 0.0], "upper": [1.0, 1.0], "width": 0.1}


@functools.lru_cache(maxsize=None)
def _peak_tension(*overrides):
    """Max over the run of T_A at each owned electrical DOF, the DOFs' x, y, and the max of
    their fibre stretch (a run of the TISSUE case with the overrides; each computed once per
    session)."""
    from emsolver.app.build import build_solver
    cfg = load_config(None, list(TISSUE) + list(overrides))
    solver = build_solver(cfg)
    n = solver.n_owned
    peak, lam_max = np.zeros(n), np.ones(n)
    while solver.t < cfg.case.t_end - 1e-9:
        solver.step()
        np.maximum(peak, solver.Ta_e.x.array[:n], out=peak)
        np.maximum(lam_max, solver.lam, out=lam_max)
    return peak, solver.electrics.V.tabulate_dof_coordinates()[:n, :2], lam_max


@pytest.mark.serial   # regions on 2 ranks: test_maps_rest
def test_ischemic_metabolites_lower_the_tension_in_the_zone():
    """The 2-D tissue, x >= 0.5 at Pi 15 mM, pH 6.6 (phase 1a): the zone's peak tension falls
    below 1 % of the healthy run's (s_T 0.27 and Ca50 x 4.0 on the steep Land 2012 tt06 twitch:
    measured 0.005 of 27 kPa), its fibres are lengthened; the far side (x <= 0.3) keeps its
    tension within 10 %."""
    _check_zone(_peak_tension(), _peak_tension("regions=[" + _region(Pi=15.0, pH=6.6) + "]"),
                0.01, 0.1)


@pytest.mark.serial
def test_land2017_in_tissue_carries_the_metabolites_too():
    """The same with Land 2017 (intact set), whose S goes to the mechanics: the zone's tension
    below 5 % of the healthy run's (measured 2.4 %) and its fibres lengthened."""
    model = 'active.model="land2017"'
    _check_zone(_peak_tension(model),
                _peak_tension(model, "regions=[" + _region(Pi=15.0, pH=6.6) + "]"), 0.05, 0.2)


def _check_zone(healthy_run, ischemic_run, fraction, far_rtol):
    """The zone's peak tension below `fraction` of the healthy run's, its fibres lengthened by
    the healthy half (the mechanics saw the lower tension: max lambda higher); the far side's
    tension within far_rtol (it shortens more against the weak half, and its length dependence
    lowers it: Land 2017's beta0 2.3 by up to 15 %, Land 2012's 1.65 by less)."""
    (healthy, xy, lam_h), (ischemic, _, lam_i) = healthy_run, ischemic_run
    x, y = xy[:, 0], xy[:, 1]
    zone = (x >= 0.65) & (x <= 0.9) & (y >= 0.1) & (y <= 0.9)     # membership 1
    far = x <= 0.3
    if zone.any():
        assert healthy[zone].min() > 5.0                              # kPa: it contracts
        assert np.all(ischemic[zone] < fraction * healthy[zone])
        # stretched by the contracting half: max lambda 1.012-1.015 (Land 2012), 1.021-1.030
        # (Land 2017) against 1.002-1.006 healthy
        assert np.all(lam_i[zone] > lam_h[zone] + 0.004)
    if far.any():
        np.testing.assert_allclose(ischemic[far], healthy[far], rtol=far_rtol)


@pytest.mark.serial
def test_a_region_at_the_reference_metabolites_changes_nothing():
    """Pi and pH at active.Pi / active.pH: factors exactly 1, the run bit for bit the healthy
    one (one rank: two runs on two ranks differ at the solvers' tolerance)."""
    healthy, _, lam = _peak_tension()
    at_ref, _, lam_ref = _peak_tension("regions=[" + _region(Pi=PI_REF, pH=PH_REF) + "]")
    assert np.array_equal(at_ref, healthy) and np.array_equal(lam_ref, lam)


def _region(**values) -> str:
    items = [f"{k}={v!r}" if not isinstance(v, str) else f'{k}="{v}"' for k, v in ZONE.items()]
    items = [i.replace("'", '"') for i in items]
    return "{" + ", ".join(items + [f"{k}={float(v)!r}" for k, v in values.items()]) + "}"


@pytest.mark.serial
@pytest.mark.parametrize("region, match", [
    ({"Pi": -1.0}, r"regions\[0\]\.Pi = -1\.0: must be >= 0"),
    ({"Pi": 40.0}, r"regions\[0\]\.Pi = 40\.0: must be <= 30"),
    ({"pH": 5.5}, r"regions\[0\]\.pH = 5\.5: must be >= 6"),
    ({"pH": 8.5}, r"regions\[0\]\.pH = 8\.5: must be <= 8"),
])
def test_bad_metabolite_values_are_one_config_error(region, match):
    with pytest.raises(ConfigError, match=match):
        config_from_dict({"regions": [{"shape": "box", **region}]})


@pytest.mark.serial
def test_metabolites_need_a_land_model():
    with pytest.raises(ConfigError, match=r"regions\[0\]\.pH: scales the myofilaments"):
        load_config(None, ['active.model="bestel"', "regions=[{shape=\"box\", pH=6.6}]"])
    with pytest.raises(ConfigError, match="active.pH = 9.0: must be <= 8"):
        config_from_dict({"active": {"pH": 9.0}})
    assert not math.isnan(load_config(None, ["regions=[{shape=\"box\", Pi=15.0}]"]).regions[0].Pi)
