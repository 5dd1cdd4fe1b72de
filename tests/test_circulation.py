"""The circulation (emsolver/circulation): the closed 0-D loop against a time-varying elastance
LV (volume conservation, the four phases) and the analytic Windkessel decay; the
volume-constrained mechanics on a coarse LV (isovolumic volume held, the inverse problem
consistent with the pressure-loaded one, P1/P2/Taylor-Hood, 1 and 2 ranks); the PV readouts on a
synthetic loop; [circulation] config errors; a coupled run through run_case."""
import json
import math

import numpy as np
import pytest
from dolfinx import fem
from mpi4py import MPI

from emsolver.app.loading import config_from_dict
from emsolver.circulation import (PHASES, ClosedLoopWindkessel, VolumeConstrainedSolve,
                                  WindkesselParameters)
from emsolver.circulation.pv_metrics import pv_metrics, pv_metrics_from_csv, read_pv_csv
from emsolver.config import CirculationConfig
from emsolver.errors import CirculationStepFailed, ConfigError
from emsolver.mechanics.cavity import CavityVolume
from emsolver.mechanics.solver import Fixed, MechanicsSolver, Pressure
from emsolver_forms.materials import (ActiveSecondPiolaFibreStress, CardiacMaterial, Guccione,
                                      Incompressible, VolumetricPenalty)

COMM = MPI.COMM_WORLD


def default_parameters() -> WindkesselParameters:
    c = CirculationConfig()
    return WindkesselParameters(R_c=c.R_c, R_p=c.R_p, C_a=c.C_a, R_av=c.R_av, R_mv=c.R_mv,
                                C_ven=c.C_ven)


# ------------------------------------------------------------------------ the 0-D loop
class Elastance:
    """A time-varying elastance LV, p = E(t) (V - V0), as a stand-in for the mechanics: the
    `circulation` package's default human LV (EA 2.5, EB 0.08 mmHg/mL, V0 15 mL, contraction
    250 ms, relaxation 150 ms, cosine ramps; 800 ms beat) scaled to 3 mL as the config's loop
    (CIRCULATION_VOLUME_SCALE = 1/40: elastances x 40, V0 / 40)."""

    EA, EB, V0, TC, TR, T = 2.5 * 0.133322 * 40, 0.08 * 0.133322 * 40, 15.0 / 40, 250.0, 150.0, 800.0

    def __call__(self, t):
        s = t % self.T
        if s < self.TC:
            e = 0.5 * (1 - math.cos(math.pi * s / self.TC))
        elif s < self.TC + self.TR:
            e = 0.5 * (1 + math.cos(math.pi * (s - self.TC) / self.TR))
        else:
            e = 0.0
        return self.EB + (self.EA - self.EB) * e


def beat_with_elastance(beats=3, dt=0.5):
    """Backward-Euler beats of the loop with the elastance LV (scalar Newton on p_lv: the same
    V(p) = V_0D(p) coupling as the mechanics, with V(p) = V0 + p / E)."""
    E = Elastance()
    loop = ClosedLoopWindkessel(default_parameters(), V_lv=3.0, p_ar=10.7, p_ven=1.2)
    p = E(0.0) * (3.0 - E.V0)
    rows = []
    for n in range(int(beats * E.T / dt)):
        t = (n + 1) * dt
        e = E(t)
        for _ in range(50):
            st = loop.outflow(p, dt)
            c = (E.V0 + p / e) - st.V_lv
            if abs(c) < 1e-14:
                break
            p -= c / (1.0 / e - st.dV_dp)
        loop.accept(st)
        rows.append((t, st.p_lv, st.V_lv, st.p_ar, st.p_ven, loop.phase(st), loop.total_volume()))
    return loop, np.array(rows)


@pytest.mark.serial
def test_closed_loop_conserves_volume_and_has_the_four_phases():
    loop, r = beat_with_elastance()
    t, p, V, p_ar, p_ven, phase, total = r.T
    total0 = loop.params.C_a * 10.7 + loop.params.C_ven * 1.2 + 3.0
    # backward Euler moves volume between compartments only: the total to round-off
    assert np.abs(total - total0).max() < 1e-12 * total0
    # the phases cycle filling -> isovolumic contraction -> ejection -> isovolumic relaxation
    changes = phase[np.r_[True, np.diff(phase) != 0]].astype(int)
    assert list(changes) == [1, 2, 3, 4] * 3 + [1]
    # isovolumic: both valves closed, V exactly the volume at the phase's start
    for code in (2, 4):
        sel = np.flatnonzero(phase == code)
        runs = np.split(sel, np.flatnonzero(np.diff(sel) > 1) + 1)
        for run in runs:
            assert np.all(V[run] == V[run[0] - 1])
    # the valves' pressure conditions: ejection p_lv >= p_ar, filling p_ven >= p_lv
    assert np.all(p[phase == 3] >= p_ar[phase == 3])
    assert np.all(p_ven[phase == 1] >= p[phase == 1])
    # the scaled human loop gives a human beat (last beat): EF 40-70 %, aortic 60-130 mmHg
    last = t > 2 * Elastance.T
    edv, esv = V[last].max(), V[last].min()
    assert 0.4 < (edv - esv) / edv < 0.7
    assert 60 < 7.50062 * p_ar[last].min() and 7.50062 * p_ar[last].max() < 130
    assert PHASES[int(phase[-1])] == "filling"


@pytest.mark.serial
def test_windkessel_decay_is_the_analytic_exponential_to_first_order_in_dt():
    """Both valves closed (p_lv between p_ven and p_ar): the arterial compliance discharges
    through R_p into the venous one, p_ar - p_ven = D0 exp(-t / tau) with
    1 / tau = (1 / C_a + 1 / C_ven) / R_p; backward Euler's error is first order in dt."""
    P = default_parameters()
    tau = P.R_p / (1.0 / P.C_a + 1.0 / P.C_ven)
    T = 640.0                 # ms, about tau / 2, a multiple of every dt below
    errors = []
    for dt in (8.0, 4.0, 2.0):
        loop = ClosedLoopWindkessel(P, V_lv=3.0, p_ar=10.0, p_ven=1.0)
        for _ in range(int(round(T / dt))):
            st = loop.outflow(5.0, dt)
            assert not (st.aortic_open or st.mitral_open)
            assert st.V_lv == 3.0 and st.dV_dp == 0.0
            loop.accept(st)
        errors.append(abs((loop.p_ar - loop.p_ven) - 9.0 * math.exp(-T / tau)))
    assert errors[-1] < 1e-3 * 9.0
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.02)
    assert errors[1] / errors[2] == pytest.approx(2.0, rel=0.02)


@pytest.mark.serial
@pytest.mark.parametrize("p_lv", [0.5, 1.3, 5.0, 11.0, 14.0])
def test_outflow_slope_is_the_derivative_of_the_demanded_volume(p_lv):
    """dV_0D/dp (the bordered Newton's) equals the difference quotient away from valve
    switches, in every valve state (filling, closed, ejecting)."""
    loop = ClosedLoopWindkessel(default_parameters(), V_lv=3.0, p_ar=10.7, p_ven=1.2)
    h, dt = 1e-6, 1.0
    st = loop.outflow(p_lv, dt)
    fd = (loop.outflow(p_lv + h, dt).V_lv - loop.outflow(p_lv - h, dt).V_lv) / (2 * h)
    assert st.dV_dp == pytest.approx(fd, rel=1e-6, abs=1e-12)
    assert st.dV_dp <= 0.0


@pytest.mark.serial
def test_bad_windkessel_parameters_are_refused():
    with pytest.raises(ValueError, match="R_p"):
        WindkesselParameters(R_c=1.0, R_p=-1.0, C_a=1.0, R_av=1.0, R_mv=1.0, C_ven=1.0)


# ----------------------------------------------------------------------- PV readouts
@pytest.mark.serial
def test_pv_metrics_of_a_synthetic_loop():
    """V = 2.5 - 0.75 cos(w t) (EDV 3.25, ESV 1.75 mL), p = 6 + 5 sin(w t) kPa: peak 11 kPa,
    dP/dt max = 5 w, sampled finely (central in time: the difference quotient's error is
    O(dt^2))."""
    T = 800.0
    w = 2 * math.pi / T
    t = np.linspace(0.0, T, 8001)
    V = 2.5 - 0.75 * np.cos(w * t)
    p = 6.0 + 5.0 * np.sin(w * t)
    m = pv_metrics(t, p, V)
    assert m["EDV"] == pytest.approx(3.25, rel=1e-9)
    assert m["ESV"] == pytest.approx(1.75, rel=1e-9)
    assert m["SV"] == pytest.approx(1.5, rel=1e-9)
    assert m["EF"] == pytest.approx(100 * 1.5 / 3.25, rel=1e-9)
    assert m["peak_pressure_kPa"] == pytest.approx(11.0, rel=1e-9)
    assert m["peak_pressure_mmHg"] == pytest.approx(11.0 * 7.50062, rel=1e-9)
    assert m["dPdt_max_kPa_per_ms"] == pytest.approx(5 * w, rel=1e-6)
    assert m["dPdt_max_mmHg_per_s"] == pytest.approx(5 * w * 7500.62, rel=1e-6)
    assert m["dPdt_min_kPa_per_ms"] == pytest.approx(-5 * w, rel=1e-6)
    assert m["units"]["EF"] == "%" and m["units"]["dPdt_max_mmHg_per_s"] == "mmHg/s"
    with pytest.raises(ValueError, match="increasing"):
        pv_metrics([0.0, 0.0], [1.0, 2.0], [1.0, 1.0])


@pytest.mark.serial
def test_pv_metrics_read_the_valve_phases(tmp_path):
    """From the elastance beats written as a pv.csv: EDV/ESV are the isovolumic volumes."""
    _, r = beat_with_elastance(beats=1)
    t, p, V, phase = r[:, 0], r[:, 1], r[:, 2], r[:, 5]
    path = tmp_path / "pv.csv"
    lines = ["t,p_kPa,V_mL,phase"] + [f"{a:.17g},{b:.17g},{c:.17g},{int(d)}" for a, b, c, d in
                                      zip(t, p, V, phase)]
    path.write_text("\n".join(lines) + "\n")
    assert set(read_pv_csv(path)) == {"t", "p_kPa", "V_mL", "phase"}
    m = pv_metrics_from_csv(path)
    assert m["EDV"] == V[phase == 2][0] and m["ESV"] == V[phase == 4][0]
    rise = np.diff(p) / np.diff(t)
    assert m["dPdt_max_kPa_per_ms"] == pytest.approx(rise[np.isin(phase[1:], (2, 3))].max())


def test_pv_metrics_read_the_phases_from_the_valve_flows(tmp_path):
    """A closed loop's pv.csv (Regazzoni's: valve flows, no phase column), one beat from the
    unloaded cavity that refills above its end-diastolic volume: EDV and ESV are the volumes
    held while both valves are closed (before and after ejection), not the last volume twice
    (EF 0 before). Flows: the mitral open (forward) while filling, the aortic while ejecting,
    each leaking backwards when closed; the initial row has none."""
    t = np.arange(0.0, 800.0, 1.0)
    fill, ivc, eject, ivr = t < 40, (t >= 40) & (t < 90), (t >= 90) & (t < 145), \
        (t >= 145) & (t < 650)
    Q_mv = np.where(fill | (t >= 650), 0.7, -1e-7)
    Q_av = np.where(eject, 0.15, -1e-6)
    Q_mv[0] = Q_av[0] = 0.0
    V = np.where(fill, 141.0 + 0.7 * t, 169.0)
    V = np.where(eject, 169.0 - 0.15 * (t - 90.0), V)
    V = np.where(ivr, 169.0 - 0.15 * 55.0, V)
    V = np.where(t >= 650, 169.0 - 0.15 * 55.0 + 0.1 * (t - 650.0), V)   # refills to 175
    p = np.where(ivc | eject, 10.0, 1.5)
    path = tmp_path / "pv.csv"
    rows = np.column_stack([t, p, V, Q_mv, Q_av])
    path.write_text("t,p_kPa,V_mL,Q_MV_mL_per_ms,Q_AV_mL_per_ms\n" +
                    "".join(",".join(f"{x:.17g}" for x in row) + "\n" for row in rows))
    m = pv_metrics_from_csv(path)
    assert m["EDV"] == pytest.approx(169.0) and m["ESV"] == pytest.approx(169.0 - 8.25)
    assert m["EF"] == pytest.approx(100 * 8.25 / 169.0)
    assert V[-1] > m["EDV"]


# ----------------------------------------------------------- volume-constrained mechanics
FORMULATIONS = {"p1": 1, "p2": 2, "taylor-hood": 2}


def lv_mechanics(formulation, comm=COMM, keep_unfolded=False, linear_solver=None):
    """A coarse LV (cm; gmsh edge 6 mm: ~300 tetrahedra), Land problem 3's Guccione set,
    +60/-60 degree fibres, base fixed, a follower pressure on ENDO and a T_A Function."""
    from emsolver.fibres.rule_based import lv_rule
    from emsolver.geometry.lv_ellipsoid import LVEllipsoid, lv_ellipsoid
    shape = LVEllipsoid(mesh_size=6.0)
    g = lv_ellipsoid(shape, unit="cm", comm=comm)
    degree = FORMULATIONS[formulation]
    q = 2 * degree
    micro = lv_rule(g, 60.0, -60.0, space=("Quadrature", q), ellipsoid=shape)
    comp = Incompressible() if formulation == "taylor-hood" else VolumetricPenalty(K=1000.0)
    material = CardiacMaterial(passive=Guccione(C=2.0, b_f=8.0, b_t=2.0, b_fs=4.0),
                               compressibility=comp, active=ActiveSecondPiolaFibreStress())
    Ta = fem.Function(fem.functionspace(g.mesh, ("DG", 0)))
    base, endo = (g.facet_tags.find(g.marker(n)) for n in ("BASE", "ENDO"))
    solver = MechanicsSolver(g.mesh, material, fibre=micro.f0, bcs=[Fixed(base)],
                             loads=[Pressure(endo, 0.0)], active_tension=Ta, degree=degree,
                             quadrature_degree=q, keep_unfolded=keep_unfolded,
                             linear_solver=linear_solver)
    return solver, Ta, CavityVolume(g, solver.u)


def test_isovolumic_contraction_holds_the_volume_to_the_solver_tolerance():
    """P1 penalty: inflate to 1 kPa, then raise T_A with V held (both valves closed): V stays
    the filled volume to the constraint's tolerance (1e-10 relative), and the pressure rises
    with the tension (isovolumic contraction)."""
    solver, Ta, cavity = lv_mechanics("p1")
    solver.pressures[0].value = 1.0
    solver.solve()
    V_filled = cavity()
    constrained = VolumeConstrainedSolve(solver, cavity, 0, volume_rtol=1e-10)
    pressures = []
    for T in (5.0, 10.0, 20.0, 40.0):
        Ta.x.array[:] = T
        info = constrained.solve(lambda p: (V_filled, 0.0))
        assert abs(cavity() - V_filled) <= 1e-10 * V_filled
        assert info.volume_error == pytest.approx(0.0, abs=1e-10 * V_filled)
        assert info.pressure == solver.pressures[0].value
        pressures.append(info.pressure)
    assert np.all(np.diff([1.0] + pressures) > 0)
    assert pressures[-1] > 10.0       # 40 kPa of fibre tension: isovolumic pressure > 10 kPa


def isovolumic_ramp(formulation, tensions, comm=COMM, linear_solver=None, **kwargs):
    """Inflate the LV to 1 kPa, then raise T_A through `tensions` with V held: the infos of
    the constrained solves and the VolumeConstrainedSolve (kwargs: its settings)."""
    solver, Ta, cavity = lv_mechanics(formulation, comm=comm, linear_solver=linear_solver)
    solver.pressures[0].value = 1.0
    solver.solve()
    V = cavity()
    constrained = VolumeConstrainedSolve(solver, cavity, 0, **kwargs)
    infos = []
    for T in tensions:
        Ta.x.array[:] = T
        infos.append(constrained.solve(lambda p: (V, 0.0)))
    return infos, constrained


@pytest.mark.serial   # counts; 2 ranks: test_newton_krylov_on_two_ranks_equals_one_rank
def test_modified_newton_gives_the_full_newton_answer_with_fewer_jacobians():
    """reuse_jacobian (kept K and LU factors) in the bordered Newton: the same pressures as
    full Newton to the tolerances over a tension ramp, with fewer Jacobian builds; a stricter
    stale_rate (rebuild unless the kept K contracts the residual 20x an iteration) builds
    more often, with the same answer. (Without Newton-Krylov, which would take over where
    the kept K is stale.)"""
    results = {}
    for name, reuse, rate in (("full", False, 0.5), ("kept", True, 0.5),
                              ("strict", True, 0.05)):
        infos, constrained = isovolumic_ramp("p1", np.linspace(1.0, 8.0, 8),
                                             reuse_jacobian=reuse, stale_rate=rate,
                                             krylov=False)
        results[name] = (np.array([i.pressure for i in infos]), constrained.jacobian_builds)
    for name in ("kept", "strict"):
        np.testing.assert_allclose(results[name][0], results["full"][0], rtol=1e-8)
    assert results["kept"][1] <= 0.6 * results["full"][1]
    assert results["kept"][1] < results["strict"][1] < results["full"][1]   # measured 8, 9, 32


@pytest.mark.serial   # counts; 2 ranks: test_newton_krylov_on_two_ranks_equals_one_rank
def test_the_factorisation_cost_sets_how_long_a_kept_jacobian_lives():
    """The renewal rule (constrained.py, VolumeConstrainedSolve._stale): a K kept from an
    earlier solve is rebuilt once this solve's iterations, taken and predicted, exceed its
    average cost per solve with the factorisation counted as `factorisation_cost`
    iterations. Free factorisations rebuild K as soon as a solve costs more than average,
    dear ones keep it to the stagnation guard; the pressures agree to the tolerances. (The
    rule without Newton-Krylov, as for an iterative linear solver.)"""
    results = {}
    for cost in (0.0, 1e6):
        infos, constrained = isovolumic_ramp("p1", np.linspace(1.0, 8.0, 8),
                                             reuse_jacobian=True, factorisation_cost=cost,
                                             krylov=False)
        results[cost] = (np.array([i.pressure for i in infos]), constrained.jacobian_builds,
                         sum(i.iterations for i in infos))
    np.testing.assert_allclose(results[0.0][0], results[1e6][0], rtol=1e-8)
    assert results[0.0][1] > results[1e6][1]        # more factorisations (measured 8 vs 4)
    assert results[0.0][2] < results[1e6][2]        # for fewer iterations (58 vs 139)


def _isovolumic_solve_with(target_of, tension=4.0, **kwargs):
    """Inflate the P1 LV to 1 kPa, raise T_A to `tension` kPa with the volume held through
    target_of(V) (a target built on the filled volume V): the solve's info."""
    solver, Ta, cavity = lv_mechanics("p1")
    solver.pressures[0].value = 1.0
    solver.solve()
    constrained = VolumeConstrainedSolve(solver, cavity, 0, **kwargs)
    Ta.x.array[:] = tension
    return constrained.solve(target_of(cavity()))


def _held(V, fail_at=None, lie_at=None):
    """The isovolumic target V_0D = V, except that its call number fail_at raises
    CirculationStepFailed (a 0-D step that does not converge at that trial pressure) and its
    call number lie_at returns V + 1000 mL (a 0-D volume that jumps between two trial
    pressures, as where a valve switches)."""
    calls = []

    def target(p):
        calls.append(p)
        if len(calls) == fail_at:
            raise CirculationStepFailed("the 0-D step failed at this trial pressure")
        return (V + 1000.0 if len(calls) == lie_at else V), 0.0
    return target


def test_a_trial_pressure_the_circulation_cannot_step_fails_the_iteration_not_the_run():
    """The human LV beat stopped inside the Regazzoni step at a trial pressure of 3.7e18 kPa
    (benchmarks/RESULTS.md, Human LV beat: running through): a 0-D step that fails at a trial
    pressure fails that Newton iteration, and the solve's retries (a fresh K, sub-steps) find
    the pressure of the undisturbed solve."""
    reference = _isovolumic_solve_with(_held, tension=1.0, reuse_jacobian=True, krylov=False)
    failed = _isovolumic_solve_with(lambda V: _held(V, fail_at=2), tension=1.0,
                                    reuse_jacobian=True, krylov=False)
    assert failed.pressure == pytest.approx(reference.pressure, rel=1e-8)
    assert abs(failed.volume_error) <= 1e-10 * failed.volume


def test_a_diverging_step_with_the_kept_tangent_is_taken_back():
    """A chord step (kept K) that blows the residual up (here: the 0-D volume jumps by 1000 mL
    for one trial pressure) is taken back and taken again with K fresh at the iterate before:
    the solve ends in its one sub-step at the undisturbed pressure, instead of failing the
    sub-step (or, the residual finite, converging against a tolerance inflated by it)."""
    reference = _isovolumic_solve_with(_held, tension=1.0, reuse_jacobian=True, krylov=False)
    jumped = _isovolumic_solve_with(lambda V: _held(V, lie_at=2), tension=1.0,
                                    reuse_jacobian=True, krylov=False)
    assert jumped.substeps == 1
    assert jumped.pressure == pytest.approx(reference.pressure, rel=1e-8)
    assert abs(jumped.volume_error) <= 1e-10 * jumped.volume


# P2 runs the same algorithm as P1 in 5-10x its time: marked slow (make test-slow).
@pytest.mark.parametrize("formulation", ["p1", pytest.param("p2", marks=pytest.mark.slow)])
def test_a_symmetric_tangent_is_factorised_by_cholesky_with_the_lu_answer(formulation):
    """Guccione + penalty + the follower pressure on the LV closed by a fixed base: K is
    symmetric, so the bordered Newton factorises it by LDL^T (half the work of LU); the
    pressures and iteration counts are LU's."""
    results = {}
    for symmetric in (True, False):
        infos, constrained = isovolumic_ramp(formulation, (2.0, 6.0), reuse_jacobian=True,
                                             symmetric_factorisation=symmetric)
        results[symmetric] = (np.array([(i.pressure, i.iterations) for i in infos]),
                              constrained.factorisation)
    assert results[True][1] == "cholesky" and results[False][1] == "lu"
    np.testing.assert_allclose(results[True][0][:, 0], results[False][0][:, 0], rtol=1e-11)
    assert np.array_equal(results[True][0][:, 1], results[False][0][:, 1])


STEEP = np.linspace(2.0, 40.0, 6)   # kPa of T_A in steps the kept K does not contract well
DEAR = 1000.0   # a factorisation's cost in iterations: Newton-Krylov is taken where it is cheaper


# P2 runs the same algorithm as P1 in 5-10x its time: marked slow (make test-slow).
@pytest.mark.serial   # counts; on 2 ranks: test_newton_krylov_on_two_ranks_equals_one_rank
@pytest.mark.parametrize("formulation", ["p1", pytest.param("p2", marks=pytest.mark.slow)])
def test_newton_krylov_gives_the_direct_answer_with_fewer_factorisations(formulation):
    """Newton-Krylov preconditioned by the kept factors (bordered_krylov.py) where the chord
    stalls: over a steep tension ramp the pressures are the factorising Newton's to the
    tolerances, with GMRES iterations in place of factorisations (measured: P1 1 vs 19
    factorisations, 457 GMRES iterations; P2 3 vs 48)."""
    results = {}
    for krylov in (True, False):
        infos, constrained = isovolumic_ramp(formulation, STEEP, reuse_jacobian=True,
                                             krylov=krylov, factorisation_cost=DEAR)
        results[krylov] = (np.array([i.pressure for i in infos]), constrained.jacobian_builds,
                           constrained.krylov_iterations)
    np.testing.assert_allclose(results[True][0], results[False][0], rtol=1e-8)
    assert results[True][2] > 0 and results[False][2] == 0
    assert results[True][1] < results[False][1]


def test_iterative_linear_solver_gives_the_direct_answer():
    """The bordered Newton with an iterative linear solver (Newton-Krylov on the bordered
    system, preconditioned by the Schur fieldsplit of the kept K): over a steep tension ramp
    the pressures are the direct solver's to the tolerances, on 1 and 2 ranks. Taylor-Hood,
    the path that scales: with the LV's stiff penalty (p2, K/C = 500) GAMG is too weak for
    the initial inflation on 2 ranks (benchmarks/RESULTS.md, AMG against the penalty's
    stiffness), so `auto` keeps a penalty direct."""
    from emsolver.mechanics.linear_solver import LinearSolver
    results = {}
    for kind in ("direct", "iterative"):
        infos, constrained = isovolumic_ramp("taylor-hood", STEEP, reuse_jacobian=True,
                                             linear_solver=LinearSolver(kind))
        results[kind] = np.array([i.pressure for i in infos])
        if kind == "iterative":
            assert constrained.solver.linear_solver_kind == "iterative"
            assert constrained.krylov_iterations > 0
    np.testing.assert_allclose(results["iterative"], results["direct"], rtol=1e-8)


@pytest.mark.serial   # a check of the numbers; 2 ranks = 1 rank is tested apart
@pytest.mark.parametrize("formulation", ["p1", pytest.param("p2", marks=pytest.mark.slow)])
def test_the_difference_action_follows_the_assembled_tangent(formulation):
    """The tangent's action in GMRES by a difference of residuals (the default) against the
    assembled K: the same pressures, and GMRES needs the same iterations (to one) each time,
    so the difference is the tangent to GMRES's tolerance. (P2, the ventricle's element, in
    5x P1's time: marked slow.)"""
    results = {}
    for matrix in ("difference", "assembled"):
        infos, constrained = isovolumic_ramp(formulation, STEEP, reuse_jacobian=True,
                                             krylov_matrix=matrix, factorisation_cost=DEAR)
        results[matrix] = (np.array([i.pressure for i in infos]), constrained.krylov_iterations,
                           constrained.jacobian_builds)
    np.testing.assert_allclose(results["difference"][0], results["assembled"][0], rtol=1e-8)
    assert results["assembled"][1] > 0
    assert abs(results["difference"][1] - results["assembled"][1]) <= len(STEEP)
    assert results["difference"][2] == results["assembled"][2]


def test_constrained_solve_refuses_bad_rebuild_settings():
    solver, _, cavity = lv_mechanics("p1")
    for kwargs, match in (({"stale_rate": 1.0}, "stale_rate must lie in"),
                          ({"stale_rate": 0.0}, "stale_rate must lie in"),
                          ({"factorisation_cost": -1.0}, "factorisation_cost must be >= 0"),
                          ({"stale_max_it": 0}, "stale_max_it must be an integer"),
                          ({"krylov_rtol": 1.0}, "krylov_rtol must lie in"),
                          ({"krylov_max_it": 0}, "krylov_max_it must be an integer"),
                          ({"krylov_matrix": "jfnk"}, "krylov_matrix must be")):
        with pytest.raises(ValueError, match=match):
            VolumeConstrainedSolve(solver, cavity, 0, **kwargs)


@pytest.mark.serial   # an identity of the solve; on 2 ranks: test_two_ranks_equal_one_rank
@pytest.mark.parametrize("formulation", ["p1", "p2", "taylor-hood"])
def test_constrained_solve_at_a_volume_reproduces_the_pressure_loaded_solve(formulation):
    """The inverse problem: at T_A = 5 kPa, solve with p = 0 (state A), then with p = 1 kPa
    (pressure load) and note V; back in state A, solve for that V with p unknown: p = 1 kPa
    and the same u."""
    solver, Ta, cavity = lv_mechanics(formulation)
    Ta.x.array[:] = 5.0
    solver.solve()
    u_A = solver.u.x.array.copy()
    p_A = None if solver.p is None else solver.p.x.array.copy()   # Taylor-Hood's pressure
    solver.pressures[0].value = 1.0
    solver.solve()
    V1, u1 = cavity(), solver.u.x.array.copy()
    solver.u.x.array[:] = u_A
    if p_A is not None:
        solver.p.x.array[:] = p_A
    solver.hold_pressure(0, 0.0)
    info = VolumeConstrainedSolve(solver, cavity, 0).solve(lambda p: (V1, 0.0))
    assert info.pressure == pytest.approx(1.0, rel=1e-7)
    assert abs(cavity() - V1) <= 1e-10 * V1
    scale = COMM.allreduce(np.abs(u1).max(), MPI.MAX)
    diff = COMM.allreduce(np.abs(solver.u.x.array - u1).max(), MPI.MAX)
    assert diff < 1e-6 * scale


def test_constrained_solve_with_unfolding_precheck_and_the_loop():
    """keep_unfolded (det F > 0 step control) in the bordered Newton, with V_0D(p) of the loop
    (filling from the unloaded cavity): the solution has V = V_0D(p) and the loop's mitral
    inflow; det F > 0."""
    from emsolver.mechanics.step import CoupledCirculation, WindkesselCirculation
    solver, Ta, cavity = lv_mechanics("p2", keep_unfolded=True)
    loop = ClosedLoopWindkessel(default_parameters(), V_lv=cavity(), p_ar=10.7, p_ven=1.2)
    coupling = CoupledCirculation(VolumeConstrainedSolve(solver, cavity, 0),
                                  WindkesselCirculation(loop), initial_volume=loop.V_lv)
    V_before, total = loop.V_lv, loop.total_volume()
    info = coupling.advance(1.0, 1.0, 1)
    assert loop.last.mitral_open and not loop.last.aortic_open
    assert loop.V_lv == pytest.approx(cavity(), rel=1e-10)
    assert loop.V_lv - V_before == pytest.approx(1.0 * loop.last.Q_mv, rel=1e-12)
    assert loop.total_volume() == pytest.approx(total, rel=1e-14)
    assert 0.0 < info.pressure < 1.2
    row = coupling.record(1.0)
    assert len(row) == len(coupling.columns) and row[-1] == 1      # filling


@pytest.mark.skipif(COMM.size == 1, reason="compares this run's ranks with one rank")
@pytest.mark.parametrize("formulation", ["p1", "taylor-hood"])
def test_two_ranks_equal_one_rank(formulation):
    """The isovolumic constrained solve partitioned equals the same mesh on one rank. (P2
    with the penalty converges on 2 ranks in the inverse test above; its isovolumic solve
    needs load sub-steps on this coarse mesh, as its pressure-loaded solve does.)"""
    out = []
    for comm in (COMM, MPI.COMM_SELF):
        solver, Ta, cavity = lv_mechanics(formulation, comm=comm)
        solver.pressures[0].value = 1.0
        solver.solve()
        V = cavity()
        Ta.x.array[:] = 10.0
        info = VolumeConstrainedSolve(solver, cavity, 0).solve(lambda p: (V, 0.0))
        out.append((V, info.pressure, cavity()))
    assert out[0] == pytest.approx(out[1], rel=1e-8)


@pytest.mark.skipif(COMM.size == 1, reason="compares this run's ranks with one rank")
def test_newton_krylov_on_two_ranks_equals_one_rank():
    """The bordered GMRES partitioned (the pressure update on the last rank) gives the
    pressures of the same mesh on one rank."""
    out = []
    for comm in (COMM, MPI.COMM_SELF):
        infos, constrained = isovolumic_ramp("p2", STEEP, comm=comm, reuse_jacobian=True,
                                             factorisation_cost=DEAR)
        out.append(np.array([i.pressure for i in infos]))
        assert constrained.krylov_iterations > 0
    np.testing.assert_allclose(out[0], out[1], rtol=1e-8)


# ---------------------------------------------------------------------------- config
LV = {"geometry": {"kind": "lv_ellipsoid", "mesh_size": 6.0},
      "mechanics": {"loads": [{"type": "pressure", "where": "ENDO"}]},
      "circulation": {"model": "windkessel"}}


@pytest.mark.serial
@pytest.mark.parametrize("change, key", [
    ({"circulation": {"model": "windkessel", "R_p": -1.0}}, "circulation.R_p"),
    ({"circulation": {"model": "windkessel", "C_a": 0.0}}, "circulation.C_a"),
    ({"circulation": {"model": "windkessel", "cavity": "EPIC"}}, "circulation.cavity"),
    ({"mechanics": {"loads": []}}, "circulation.cavity"),
    ({"geometry": {"kind": "box"}, "mechanics": {}}, "circulation.model"),
    ({"circulation": {"model": "lumped"}}, "circulation.model"),
])
def test_bad_circulation_config_names_the_key(change, key):
    data = {**LV, **change}
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        config_from_dict(data)


@pytest.mark.serial
def test_circulation_config_defaults_are_the_scaled_human_loop():
    cfg = config_from_dict(LV)
    c = cfg.circulation
    assert c.R_p * c.C_a == pytest.approx(1.05 * 1.3 * 1000, rel=1e-3)   # ms: human tau
    assert config_from_dict({}).circulation.model == "none"


def test_coupled_run_with_the_windkessel(tmp_shared):
    """A coarse LV (P1) through run_case: filling from the unloaded cavity, then the
    stimulus closes the mitral valve and the volume is held while the pressure rises; pv.csv
    has the loop's columns, the loop's total volume (mechanics V + arterial + venous) is
    conserved, and run.json has the PV readouts. On 2 ranks also: equal to one rank."""
    from emsolver.app.run import run_case
    data = {"case": {"name": "lv_wk", "scenario": "S1", "t_end": 40.0, "dt": 0.1,
                     "mechanics_every": 5},
            "geometry": {"kind": "lv_ellipsoid", "mesh_size": 6.0},
            "fibres": {"kind": "lv_rule", "alpha_endo": 60.0, "alpha_epi": -60.0},
            "cell": {"prepace_beats": 0},
            "mechanics": {"element": "p1", "loads": [{"type": "pressure", "where": "ENDO"}],
                          "passive": {"law": "guccione", "c": 2.0, "b_l": 8.0, "b_t": 2.0,
                                      "b_lt": 4.0, "K": 1000.0}},
            "circulation": {"model": "windkessel"},
            "stimuli": [{"lower": [-1.0, -1.0, -2.0], "upper": [1.0, 1.0, -1.2],
                         "start": 15.0, "duration": 2.0}],
            "output": {"vtx_interval": 0.0, "snapshots": [], "checkpoint_interval": 0.0,
                       "plots": False}}
    cfg = config_from_dict(data)
    runs = [(COMM, tmp_shared / "par")] + ([(MPI.COMM_SELF, tmp_shared / f"ser{COMM.rank}")]
                                           if COMM.size > 1 else [])
    tables = []
    for comm, out in runs:
        run_case(cfg, out, comm=comm, progress=False)
        tables.append(read_pv_csv(out / "pv.csv"))
    d = tables[0]
    assert list(d)[:3] == ["t", "p_kPa", "V_mL"] and "phase" in d and "Q_mv_mL_per_ms" in d
    c = cfg.circulation
    total = d["V_mL"] + c.C_a * d["p_ar_kPa"] + c.C_ven * d["p_ven_kPa"]
    assert np.abs(total - total[0]).max() < 1e-8 * total[0]
    phase = d["phase"][1:]
    assert phase[0] == 1 and 2 in phase           # filling, then isovolumic contraction
    iv = d["phase"] == 2
    assert np.ptp(d["V_mL"][iv]) <= 1e-9 * d["V_mL"][iv][0]
    assert d["p_kPa"][iv][-1] > d["p_kPa"][iv][0]  # the pressure rises with V held
    if COMM.rank == 0:
        info = json.loads((runs[0][1] / "run.json").read_text())
        assert info["pv_metrics"]["units"]["EDV"] == "mL"
        assert info["pv_metrics"]["EDV"] == pytest.approx(d["V_mL"].max())
    if len(tables) == 2:
        for name in ("p_kPa", "V_mL", "p_ar_kPa", "phase"):
            np.testing.assert_allclose(tables[0][name], tables[1][name], rtol=1e-7, atol=1e-10)


def test_restart_repeats_the_coupled_run(tmp_shared):
    """A checkpoint carries the loop's state (circulation.* in the solver's state): a run
    restarted during filling (the loop's pressures and the cavity volume changing) repeats
    the uninterrupted one bit for bit."""
    from emsolver.app.loading import load_config
    from emsolver.app.run import run_case
    lv = ["geometry.kind=lv_ellipsoid", "geometry.mesh_size=6.0", "fibres.kind=lv_rule",
          "case.dt=0.1", "case.mechanics_every=5", "case.scenario=S1", "mechanics.element=p1",
          "cell.prepace_beats=0", "output.plots=false", "output.vtx_interval=0",
          "output.snapshots=[]", "output.checkpoint_interval=0",
          'mechanics.loads=[{where="ENDO"}]', 'circulation.model="windkessel"']
    run_case(load_config(None, lv + ["case.t_end=8"]), tmp_shared / "whole", progress=False)
    part = tmp_shared / "part"
    run_case(load_config(None, lv + ["case.t_end=4"]), part, progress=False)
    run_case(load_config(None, lv + ["case.t_end=8"]), part, progress=False, restart=True)
    if COMM.rank == 0:
        a, b = read_pv_csv(tmp_shared / "whole" / "pv.csv"), read_pv_csv(part / "pv.csv")
        after = a["t"] > 4.0
        assert np.all(a["phase"][1:] == 1) and np.ptp(a["p_ven_kPa"][after]) > 0
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
