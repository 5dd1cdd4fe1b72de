"""MonodomainSolver verification.

* A manufactured solution on a deforming square with a non-uniform fibre field, pull-back and
  convection on (S4 without I_sac): L2 order 2 in space, order 1 in time.
* TT06 plane waves along and across fibres: self-convergence in dx and the continuum anisotropy
  ratio CV_t / CV_l = sqrt(sigma_t / sigma_l).
* A homogeneous stretch through F changes the reference-frame CV as the pulled-back tensor
  predicts (derivation in test_stretch_changes_cv_as_pullback_predicts).
* S1 ignores the deformation (no reassembly), the pull-back with u = 0 is S1, GAMG = BoomerAMG.
* Activation times do not depend on the number of ranks.
"""
import numpy as np
import pytest
import ufl
from dolfinx import fem, mesh
from mpi4py import MPI

from emsolver.electrics.monodomain import (Feedback, MonodomainParameters, MonodomainSolver,
                                           SolverOptions)
from emsolver.electrics.stimulus import Ball, Box, Stimulus, StimulusProtocol
from emsolver.ionic.tt06 import TT06
from emsolver.outputs.maps import ActivationTimes
from emsolver_forms.monodomain import conductivity_tensor

SIGMA_L, SIGMA_T = 1.2, 0.256     # mS/cm, docs/models.md


class LinearCell:
    """A CellModel with the linear "ionic current" I_ion = alpha (V - V0) - q(x, t); the
    manufactured source q is written into `q` by the test before each step."""
    state_names = ("V",)

    def __init__(self, num_points, v0, alpha):
        self.states = np.full((1, num_points), v0)
        self.v0, self.alpha = v0, alpha
        self.q = np.zeros(num_points)

    @property
    def num_points(self):
        return self.states.shape[1]

    def step(self, v, dt, iion_out=None):
        self.states[0] = v
        if iion_out is not None:
            self.ionic_current(v, iion_out)

    def ionic_current(self, v, out):
        out[:] = self.alpha * (v - self.v0) - self.q

    def step_godunov(self, dt, i_stim=0.0):
        raise NotImplementedError("not used by the monodomain solver")


# -- manufactured solution ----------------------------------------------------------------------
MMS_T = 0.5          # ms
MMS_V0, MMS_A, MMS_ALPHA = -80.0, 30.0, 1.0


def _mms_run(msh, nsteps, lumped=False):
    """Unit square, Q1, pull-back + convection. Exact (reference-frame) solution
        v = V0 + A cos(3t) sin^2(pi x) sin^2(pi y)   (Grad v = 0 on the boundary: insulated for
                                                      any tensor),
    displacement u = 0.08 (1 + t) (x^2 y, sin(pi x) y) (smooth, inhomogeneous, det F > 0),
    fibre angle 0.3 + 0.5 x y. chi = Cm = 1 and sigma ~ 1 make diffusion O(1) on the unit
    square. The source q follows from the pulled-back equation with the exact fields:
        q = v_t - F^-T Grad v . w - Div(K Grad v) / J + alpha (v - V0)."""
    V = fem.functionspace(msh, ("Lagrange", 1))
    W = fem.functionspace(msh, ("Lagrange", 1, (2,)))
    x = ufl.SpatialCoordinate(msh)
    t = fem.Constant(msh, 0.0)
    params = MonodomainParameters(chi=1.0, cm=1.0, sigma_l=1.0, sigma_t=0.2, lumped=lumped)
    shape = ufl.sin(ufl.pi * x[0]) ** 2 * ufl.sin(ufl.pi * x[1]) ** 2
    v_ex = MMS_V0 + MMS_A * ufl.cos(3 * t) * shape
    v_t = -3 * MMS_A * ufl.sin(3 * t) * shape
    u_dir = ufl.as_vector((x[0] ** 2 * x[1], ufl.sin(ufl.pi * x[0]) * x[1]))
    u_ex, w_ex = 0.08 * (1 + t) * u_dir, 0.08 * u_dir
    F = ufl.Identity(2) + ufl.grad(u_ex)
    J = ufl.det(F)
    theta = 0.3 + 0.5 * x[0] * x[1]
    a0 = ufl.as_vector((ufl.cos(theta), ufl.sin(theta)))
    K = conductivity_tensor(params.sigma_l, params.sigma_t, a0, F)
    q = v_t - ufl.dot(ufl.inv(F).T * ufl.grad(v_ex), w_ex) - ufl.div(K * ufl.grad(v_ex)) / J \
        + MMS_ALPHA * (v_ex - MMS_V0)

    ip_v, ip_w = V.element.interpolation_points(), W.element.interpolation_points()
    q_h, q_expr = fem.Function(V), fem.Expression(q, ip_v)
    fibre = fem.Function(W)
    fibre.interpolate(fem.Expression(a0, ip_w))
    n_own = V.dofmap.index_map.size_local
    cell = LinearCell(n_own, MMS_V0, MMS_ALPHA)
    v0 = fem.Function(V)
    v0.interpolate(fem.Expression(v_ex, ip_v))
    cell.states[0] = v0.x.array[:n_own]
    # The matrix changes every step; the AMG of the first one stays a good preconditioner for
    # these O(0.1) deformations (CG still converges to rtol), and it saves hypre setups.
    solver = MonodomainSolver(V, params, cell, fibre, [],
                              feedback=Feedback(pullback=True, convection=True),
                              options=SolverOptions(preconditioner="hypre",
                                                    pc_rebuild_every=10_000))
    u_now, u_next, u_expr = fem.Function(W), fem.Function(W), fem.Expression(u_ex, ip_w)
    u_now.interpolate(u_expr)
    dt = MMS_T / nsteps
    for k in range(nsteps):
        t.value = k * dt
        q_h.interpolate(q_expr)
        cell.q[:] = q_h.x.array[:n_own]
        solver.ode_step(k * dt, dt)
        t.value = (k + 1) * dt
        u_next.interpolate(u_expr)
        solver.set_deformation(u_next, u_now, dt)
        solver.pde_step(k * dt, dt)
        u_now.x.array[:] = u_next.x.array
    assert solver.timings["matrix_assemblies"] == nsteps     # F changes every step
    return solver.v, v_ex


def _unit_square(comm, n):
    return mesh.create_unit_square(comm, n, n, mesh.CellType.quadrilateral)


def _l2_error(v_h, v_ex, msh):
    e2 = fem.assemble_scalar(fem.form((v_h - v_ex) ** 2 * ufl.dx(metadata={"quadrature_degree": 6})))
    return np.sqrt(msh.comm.allreduce(e2, op=MPI.SUM))


@pytest.mark.parametrize("lumped", [False, True])
def test_mms_order_two_in_space(comm, lumped):
    """Time error removed by Richardson extrapolation (2 v_{dt/2} - v_dt, error O(dt^2)), so the
    remaining error is spatial. Measured (consistent mass): 0.141, 0.0373, 0.00946 for
    n = 8, 16, 32 -> orders 1.92, 1.98; a run with 2000 steps gives 0.140, 0.0345 (the
    extrapolation leaves < 10 % time error). Accepted: each order in [1.8, 2.2], the coarse pair
    being pre-asymptotic."""
    errors = []
    for n in (8, 16, 32):
        msh = _unit_square(comm, n)        # one mesh: v1 and v2 share the DOF layout
        v1, _ = _mms_run(msh, 2 * n, lumped)
        v2, v_ex = _mms_run(msh, 4 * n, lumped)
        v2.x.array[:] = 2 * v2.x.array - v1.x.array
        errors.append(_l2_error(v2, v_ex, msh))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    print(f"MMS space (lumped={lumped}): errors {errors}, orders {orders}")
    assert np.all((orders > 1.8) & (orders < 2.2)), orders


def test_mms_order_one_in_time(comm):
    """n = 48: the spatial error (~0.004) is under 1/20 of the smallest time error (~0.4).
    Measured orders 0.99, 1.00, 1.00; accepted [0.9, 1.1]."""
    errors = []
    msh = _unit_square(comm, 48)
    for nsteps in (4, 8, 16, 32):
        v, v_ex = _mms_run(msh, nsteps)
        errors.append(_l2_error(v, v_ex, msh))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    print(f"MMS time: errors {errors}, orders {orders}")
    assert np.all((orders > 0.9) & (orders < 1.1)), orders


# -- plane waves with TT06 ----------------------------------------------------------------------
def _strip_cv(comm, dx, fibre, x1, x2, dt=0.01, stretch=None, sigma_l=SIGMA_L,
              feedback=Feedback(), length=1.0):
    """CV [cm/s] between x1 and x2 of a plane wave along a one-cell-wide strip [0, length] x
    [0, dx], stimulated in x <= 0.1 cm (5e4 uA/cm^3 for 2 ms). stretch = (lam_x, lam_y) applies
    the homogeneous deformation u = ((lam_x - 1) X, (lam_y - 1) Y): CV is in reference length."""
    nx = int(round(length / dx))
    msh = mesh.create_rectangle(comm, [[0.0, 0.0], [length, dx]], [nx, 1],
                                mesh.CellType.quadrilateral)
    V = fem.functionspace(msh, ("Lagrange", 1))
    cell = TT06(V.dofmap.index_map.size_local, cell_type="epi")
    params = MonodomainParameters(sigma_l=sigma_l, sigma_t=SIGMA_T)
    stim = [Stimulus(Box((0.0, 0.0), (0.1, dx)), start=0.0, duration=2.0, amplitude=5e4)]
    solver = MonodomainSolver(V, params, cell, fibre, stim, feedback=feedback)
    if stretch is not None:
        W = fem.functionspace(msh, ("Lagrange", 1, (2,)))
        u = fem.Function(W)
        u.interpolate(lambda x: np.vstack(((stretch[0] - 1) * x[0], (stretch[1] - 1) * x[1])))
        solver.set_deformation(u, u, dt)      # static deformation: w = 0
    at = ActivationTimes(solver.v, threshold=0.0)
    X = V.tabulate_dof_coordinates()
    t, k = 0.0, 0
    while True:
        solver.step(t, dt)
        at.update(t, t + dt)
        k += 1
        t = k * dt
        if k % 50 == 0:       # every 0.5 ms: a collective per step is costly on busy cores
            mine = at.times.x.array[np.isclose(X[:, 0], x2)]
            done = comm.allreduce(int(mine.size == 0 or np.all(np.isfinite(mine))), op=MPI.MIN)
            if done or t > 80.0:
                break
    times = []
    for xp in (x1, x2):
        local = at.times.x.array[np.isclose(X[:, 0], xp) & np.isclose(X[:, 1], 0.0)]
        times.append(comm.allreduce(local.min() if local.size else np.inf, op=MPI.MIN))
    assert np.all(np.isfinite(times)), "the wave did not reach the measuring points"
    return 1000.0 * (x2 - x1) / (times[1] - times[0]), solver


@pytest.mark.serial   # physics of the 1-D wave; the parallel path is covered by the MMS
                      # and test_activation_times_independent_of_ranks
def test_cv_along_and_across_fibres_converge(comm):
    """sigma_l = 1.2, sigma_t = 0.256 mS/cm, dt = 0.01 ms, dx = 0.25 ... 0.03125 mm.
    Measured CV_l 72.1, 70.6, 69.4, 69.0 cm/s; CV_t 31.0, 33.3, 32.7 cm/s (dx 0.25-0.0625 mm).
    Checks: (i) self-convergence: successive CV differences shrink (CV_l: 1.56, 1.17, 0.38);
    (ii) the two finest CV_l agree within 1 %; (iii) CV_t/CV_l -> sqrt(sigma_t/sigma_l) = 0.462,
    the exact continuum scaling of the monodomain (x -> x sqrt(sigma)), within 3 % at the finest
    common dx (CV_t there is only as resolved as CV_l at dx/0.46: measured 2 % off)."""
    cv_l = [_strip_cv(comm, dx, (1.0, 0.0), 0.4, 0.8)[0]
            for dx in (0.025, 0.0125, 0.00625, 0.003125)]
    cv_t = [_strip_cv(comm, dx, (0.0, 1.0), 0.3, 0.6, length=0.7)[0]
            for dx in (0.025, 0.0125, 0.00625)]
    print(f"CV along {cv_l}, across {cv_t} cm/s")
    for cv in (cv_l, cv_t):
        d = np.abs(np.diff(cv))
        assert np.all(d[1:] < d[:-1]), cv
    assert abs(cv_l[-2] / cv_l[-1] - 1) < 0.01, cv_l
    assert abs(cv_t[-1] / cv_l[2] / np.sqrt(SIGMA_T / SIGMA_L) - 1) < 0.03, (cv_l, cv_t)


@pytest.mark.serial   # physics of the 1-D wave; the parallel path is covered by the MMS
                      # and test_activation_times_independent_of_ranks
def test_stretch_changes_cv_as_pullback_predicts(comm):
    """Homogeneous F = diag(lx, ly), fibre along x, wave along x. With J = lx ly,
    C^-1 = diag(lx^-2, ly^-2), a0.C a0 = lx^2 the reference-frame equation reads
        chi Cm J v_t - Div(J diag(sigma_l / lx^2, sigma_t / ly^2) Grad v) + chi Cm J I_ion = J I_app,
    i.e. (divide by J) the undeformed monodomain with sigma_l -> sigma_l / lx^2. Hence
      (a) the reference-frame solution equals the S1 one with sigma_l / lx^2 (an identity of the
          discrete equations too: activation times agree to solver tolerance);
      (b) CV_ref = CV / lx, i.e. the physical CV lx CV_ref is unchanged; ly has no effect on a
          wave along x. By (a) and the scaling x -> x / lx, CV_ref at dx is CV/lx computed at
          lx dx, so (b) holds up to the CV change between dx = 0.125 and 0.15 mm: measured
          lx CV_ref / CV = 1.007 (70.56 -> 59.21 cm/s for lx = 1.2); accepted 1.5 %."""
    dx, lam = 0.0125, 1.2
    pb = Feedback(pullback=True)
    cv0, _ = _strip_cv(comm, dx, (1.0, 0.0), 0.4, 0.8)
    cv_x, _ = _strip_cv(comm, dx, (1.0, 0.0), 0.4, 0.8, stretch=(lam, 1.0), feedback=pb)
    cv_y, _ = _strip_cv(comm, dx, (1.0, 0.0), 0.4, 0.8, stretch=(1.0, lam), feedback=pb)
    cv_s1, _ = _strip_cv(comm, dx, (1.0, 0.0), 0.4, 0.8, sigma_l=SIGMA_L / lam ** 2)
    print(f"CV ref frame: unstretched {cv0}, lam_x {cv_x}, lam_y {cv_y}, S1 sigma/lam^2 {cv_s1}")
    # (a) the same discrete problem up to KSP tolerance (rtol 1e-8): 1e-6 relative in CV.
    assert abs(cv_x / cv_s1 - 1) < 1e-6
    # (b)
    assert abs(lam * cv_x / cv0 - 1) < 0.015
    assert abs(cv_y / cv0 - 1) < 1e-6   # exact: the xx entry is sigma_l for any ly


# -- switches, solver options --------------------------------------------------------------------
def _square_problem(comm, n=12, feedback=Feedback(), options=SolverOptions(), cell_type="quad"):
    ct = mesh.CellType.quadrilateral if cell_type == "quad" else mesh.CellType.triangle
    msh = mesh.create_rectangle(comm, [[0.0, 0.0], [0.3, 0.3]], [n, n], ct)
    V = fem.functionspace(msh, ("Lagrange", 1))
    cell = TT06(V.dofmap.index_map.size_local)
    stim = [Stimulus(Ball((0.0, 0.0), 0.06), start=0.0, duration=2.0, amplitude=5e4)]
    fibre = (np.cos(np.pi / 6), np.sin(np.pi / 6))
    solver = MonodomainSolver(V, MonodomainParameters(sigma_l=SIGMA_L, sigma_t=SIGMA_T), cell,
                              fibre, stim, feedback=feedback, options=options)
    return msh, V, solver


def _displacement(msh, scale):
    W = fem.functionspace(msh, ("Lagrange", 1, (2,)))
    u = fem.Function(W)
    u.interpolate(lambda x: scale * np.vstack((x[0] * x[1], np.sin(4 * x[0]))))
    return u


def test_s1_ignores_deformation_and_zero_deformation_is_s1(comm):
    """S1: set_deformation changes nothing and never reassembles the matrix. Pull-back and
    convection with u = 0 (F = I, w = 0) give the S1 solution to solver tolerance."""
    dt, nsteps = 0.02, 100
    runs = {}
    for name, fb, scale in (("s1", Feedback(), 0.0), ("s1_deformed", Feedback(), 0.1),
                            ("s4_zero", Feedback(pullback=True, convection=True), 0.0)):
        msh, V, solver = _square_problem(comm, feedback=fb)
        u = _displacement(msh, scale)
        for k in range(nsteps):
            solver.ode_step(k * dt, dt)
            solver.set_deformation(u, u, dt)
            solver.pde_step(k * dt, dt)
        runs[name] = (solver.v.x.array.copy(), solver.timings)
    v_s1, tm = runs["s1"]
    assert tm["matrix_assemblies"] == 1 and tm["pc_setups"] == 1
    assert runs["s1_deformed"][1]["matrix_assemblies"] == 1
    np.testing.assert_array_equal(runs["s1_deformed"][0], v_s1)
    # the wave is under way: the comparison is not trivial
    assert comm.allreduce(v_s1.max(), op=MPI.MAX) > 0
    # KSP rtol 1e-8 on a ~100 mV field: agreement to 1e-4 mV.
    np.testing.assert_allclose(runs["s4_zero"][0], v_s1, rtol=0, atol=1e-4)
    assert runs["s4_zero"][1]["matrix_assemblies"] == nsteps


def test_gamg_and_pc_reuse_agree_with_boomeramg(comm):
    """Preconditioners change iterations, not the solution (rtol 1e-10 -> 1e-5 mV). PC reuse
    across deformation updates keeps the AMG of an earlier matrix, still a valid SPD
    preconditioner: same answer, fewer setups."""
    dt, nsteps = 0.02, 40
    out = {}
    for name, opts in (("hypre", SolverOptions(preconditioner="hypre", rtol=1e-10)),
                       ("gamg", SolverOptions(preconditioner="gamg", rtol=1e-10)),
                       ("reuse", SolverOptions(preconditioner="hypre", rtol=1e-10,
                                               pc_rebuild_every=10))):
        msh, V, solver = _square_problem(comm, feedback=Feedback(pullback=True), options=opts)
        u_prev = _displacement(msh, 0.0)
        for k in range(nsteps):
            solver.ode_step(k * dt, dt)
            u = _displacement(msh, 0.1 * (k + 1) / nsteps)
            solver.set_deformation(u, u_prev, dt)
            solver.pde_step(k * dt, dt)
            u_prev = u
        out[name] = (solver.v.x.array.copy(), dict(solver.timings))
    ref = out["hypre"][0]
    # the stimulus has lifted v well above rest (-85 mV): the comparison is not trivial
    assert comm.allreduce(ref.max(), op=MPI.MAX) > -60.0
    for name in ("gamg", "reuse"):
        np.testing.assert_allclose(out[name][0], ref, rtol=0, atol=1e-5)
    assert out["reuse"][1]["pc_setups"] == nsteps // 10
    assert out["hypre"][1]["pc_setups"] == nsteps


def test_sac_receives_fibre_stretch(comm):
    """S3: the fibre stretch |F a0| / |a0| reaches cell_model.stretch at the owned DOFs.
    F = diag(1.1, 0.9) and a0 at 30 degrees: lambda^2 = 1.21 cos^2 + 0.81 sin^2 (exact for a
    linear u, interpolation exact)."""
    msh = mesh.create_unit_square(comm, 4, 4, mesh.CellType.quadrilateral)
    V = fem.functionspace(msh, ("Lagrange", 1))
    W = fem.functionspace(msh, ("Lagrange", 1, (2,)))
    cell = TT06(V.dofmap.index_map.size_local, sac=True)
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    solver = MonodomainSolver(V, MonodomainParameters(), cell, (2 * c, 2 * s), [],
                              feedback=Feedback.situation("S3"))
    u = fem.Function(W)
    u.interpolate(lambda x: np.vstack((0.1 * x[0], -0.1 * x[1])))
    solver.set_deformation(u, u, 0.1)
    np.testing.assert_allclose(cell.stretch, np.sqrt(1.21 * c ** 2 + 0.81 * s ** 2), rtol=1e-12)


# -- parallel -------------------------------------------------------------------------------------
def _activation_map(comm, cell_type):
    msh, V, solver = _square_problem(comm, n=16, cell_type=cell_type)
    at = ActivationTimes(solver.v, 0.0)
    dt = 0.02
    for k in range(700):               # 14 ms: the far corner fires at about 11 ms
        solver.step(k * dt, dt)
        at.update(k * dt, (k + 1) * dt)
    n = V.dofmap.index_map.size_local
    X = V.tabulate_dof_coordinates()[:n, :2]
    X, T = np.vstack(comm.allgather(X)), np.concatenate(comm.allgather(at.times.x.array[:n]))
    order = np.lexsort((np.round(X[:, 1], 9), np.round(X[:, 0], 9)))
    return X[order], T[order]


@pytest.mark.skipif(MPI.COMM_WORLD.size == 1, reason="compares this run's ranks with one rank")
@pytest.mark.parametrize("cell_type", ["quad", "triangle"])
def test_activation_times_independent_of_ranks(comm, cell_type):
    """The same problem on COMM_WORLD and on COMM_SELF (serial, on every rank) gives the same
    activation times: on 2 ranks this compares a partitioned run to a serial one. Differences
    come only from KSP tolerance (rtol 1e-8, v error ~1e-6 mV, upstroke ~100 mV/ms):
    accepted 1e-5 ms."""
    X_par, T_par = _activation_map(comm, cell_type)
    X_ser, T_ser = _activation_map(MPI.COMM_SELF, cell_type)
    np.testing.assert_allclose(X_par, X_ser, atol=1e-12)
    assert np.all(np.isfinite(T_ser)), "the wave must cross the whole square"
    np.testing.assert_allclose(T_par, T_ser, rtol=0, atol=1e-5)


# -- input checks and the stimulus protocol ---------------------------------------------------------
def test_bad_input_raises(comm):
    msh = mesh.create_unit_square(comm, 2, 2, mesh.CellType.quadrilateral)
    V = fem.functionspace(msh, ("Lagrange", 1))
    n = V.dofmap.index_map.size_local
    ok = dict(params=MonodomainParameters(), fibre=(1.0, 0.0))
    with pytest.raises(ValueError, match="owned DOFs"):
        MonodomainSolver(V, ok["params"], TT06(n + 1), ok["fibre"])
    with pytest.raises(ValueError, match="fibre"):
        MonodomainSolver(V, ok["params"], TT06(n), (1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="zero vector"):
        MonodomainSolver(V, ok["params"], TT06(n), (0.0, 0.0))
    with pytest.raises(ValueError, match="degree-1"):
        MonodomainSolver(fem.functionspace(msh, ("Lagrange", 2)), ok["params"], TT06(n), ok["fibre"])
    with pytest.raises(ValueError, match="stretch"):
        MonodomainSolver(V, ok["params"], LinearCell(n, -80, 1), ok["fibre"],
                         feedback=Feedback.situation("S3"))
    with pytest.raises(ValueError, match="3-D"):
        MonodomainSolver(V, ok["params"], TT06(n), ok["fibre"],
                         [Stimulus(Box((0, 0, 0), (1, 1, 1)), 0.0, 1.0, 1.0)])
    with pytest.raises(ValueError, match="sigma_t"):
        MonodomainParameters(sigma_t=0.0)
    with pytest.raises(ValueError, match="preconditioner"):
        SolverOptions(preconditioner="ilu")
    with pytest.raises(ValueError, match="S5"):
        Feedback.situation("S5")
    solver = MonodomainSolver(V, ok["params"], TT06(n), ok["fibre"])
    with pytest.raises(ValueError, match="positive"):
        solver.pde_step(0.0, 0.0)


@pytest.mark.serial
def test_stimulus_windows_and_regions():
    s = Stimulus(Box((0.0, 0.0), (0.15, 0.15)), start=1.0, duration=2.0, amplitude=5.0,
                 period=10.0)
    # [start, start + duration) every period; t = n dt with dt = 0.1 counts exactly 20 steps.
    steps = [k * 0.1 for k in range(400) if s.active(k * 0.1)]
    assert len(steps) == 4 * 20
    assert s.active(1.0) and not s.active(3.0) and s.active(11.0) and not s.active(0.99)
    pts = np.array([[0.0, 0.0, 0.0], [0.15, 0.15, 0.0], [0.1500001, 0.0, 0.0], [0.2, 0.1, 0.0]])
    proto = StimulusProtocol([s, Stimulus(Ball((0.2, 0.1), 0.01), 0.0, 1.0, 7.0)], pts, 2)
    out = np.empty(4)
    proto.evaluate(1.5, out)
    np.testing.assert_array_equal(out, [5.0, 5.0, 0.0, 0.0])  # faces count as inside
    proto.evaluate(0.5, out)
    np.testing.assert_array_equal(out, [0.0, 0.0, 0.0, 7.0])
    for bad in (dict(duration=0.0), dict(period=1.0), dict(start=-1.0)):
        kw = dict(region=Ball((0.0, 0.0), 1.0), start=0.0, duration=2.0, amplitude=1.0) | bad
        with pytest.raises(ValueError):
            Stimulus(**kw)
    with pytest.raises(ValueError, match="radius"):
        Ball((0.0, 0.0), 0.0)
    with pytest.raises(ValueError, match="exceeds"):
        Box((1.0, 0.0), (0.0, 1.0))


@pytest.mark.parametrize("lumped", [False, True])
def test_s1_mass_matrix_rhs_equals_the_assembled_form(lumped):
    """The S1 fast path (b = M w) gives the vector that assembling L gives, to round-off."""
    from dolfinx import mesh as _mesh
    from dolfinx.fem import petsc as fp
    from mpi4py import MPI as _MPI
    from petsc4py import PETSc as _PETSc

    from emsolver.ionic.tt06 import TT06

    msh = _mesh.create_rectangle(_MPI.COMM_WORLD, [[0, 0], [0.3, 0.2]], [6, 4],
                                 _mesh.CellType.quadrilateral)
    V = fem.functionspace(msh, ("Lagrange", 1))
    n = V.dofmap.index_map.size_local
    s = MonodomainSolver(V, MonodomainParameters(lumped=lumped), TT06(n), (1.0, 0.0),
                         feedback=Feedback())
    assert s._M is not None
    s.v.interpolate(lambda x: -80 + 300 * x[0] * x[1])
    s.iion.interpolate(lambda x: np.sin(9 * x[0]) + x[1])
    s.iapp.interpolate(lambda x: 1e4 * (x[0] < 0.1))
    dt, c = 0.05, s.params.chi * s.params.cm
    s._dt.value = dt
    s._w.array_w[:] = c / dt * s.v.x.array[:n] - c * s.iion.x.array[:n] + s.iapp.x.array[:n]
    fast = s._b.duplicate()
    s._M.mult(s._w, fast)
    ref = s._b.duplicate()
    with ref.localForm() as loc:
        loc.set(0.0)
    fp.assemble_vector(ref, s._L)
    ref.ghostUpdate(addv=_PETSc.InsertMode.ADD, mode=_PETSc.ScatterMode.REVERSE)
    assert (fast - ref).norm() <= 1e-12 * ref.norm()


@pytest.mark.parametrize("splitting,v_scheme", [("godunov", "euler"), ("strang", "euler"),
                                                ("godunov", "rush_larsen")])
def test_godunov_splitting_of_a_uniform_tissue_is_the_cell_model_alone(comm, splitting,
                                                                       v_scheme):
    """splittings "godunov"/"strang": on a uniform tissue diffusion does nothing, so v must
    follow the cell model's own Godunov step (v <- v - dt I_ion, or its generalized Rush-Larsen
    V step; two of dt/2 for Strang) point for point; an AP started by a depolarised initial state makes it non-trivial."""
    msh = _unit_square(comm, 4)
    V = fem.functionspace(msh, ("Lagrange", 1))
    n = V.dofmap.index_map.size_local
    cell = TT06(n, stim_in_Ki=False, v_scheme=v_scheme)
    cell.states[0] = -30.0           # above threshold: the cells fire on their own
    ref = TT06(1, stim_in_Ki=False, v_scheme=v_scheme)
    ref.states[:, 0] = cell.states[:, 0]
    solver = MonodomainSolver(V, MonodomainParameters(), cell, (1.0, 0.0),
                              options=SolverOptions(splitting=splitting))
    dt, vmax = 0.02, -np.inf
    for k in range(500):
        solver.step(k * dt, dt)
        if splitting == "strang":
            ref.step_godunov(dt / 2)
            ref.step_godunov(dt / 2)
        else:
            ref.step_godunov(dt)
        vmax = max(vmax, ref.states[0, 0])
        np.testing.assert_allclose(solver.v.x.array[:n], ref.states[0, 0], rtol=0, atol=1e-9)
    assert vmax > 20.0               # the AP happened
    if splitting == "strang":
        with pytest.raises(ValueError, match="use step"):
            solver.ode_step(0.0, dt)
    with pytest.raises(ValueError, match="splitting"):
        SolverOptions(splitting="leapfrog")
