"""Finite-element verification of MechanicsSolver (also run on 2 MPI ranks).

References are independent of the UFL forms: stresses of homogeneous deformations are
written out by hand from the same strain energies (numpy), equilibrium stretches are roots
found by scipy brentq, and the Land et al. 2015 beam is checked against the paper's
consensus. Every quantity compared is rank-independent (integrals, point values).
"""
import gc

import dolfinx.fem.petsc
import numpy as np
import pytest
import ufl
from dolfinx import fem
from dolfinx import mesh as dmesh
from mpi4py import MPI
from petsc4py import PETSc
from scipy.optimize import brentq

from emsolver.mechanics.linear_solver import LinearSolver
from emsolver.mechanics.solver import (Fixed, MechanicsDivergence, MechanicsSolver, PinnedPoint,
                                       Pressure, Roller, boundary_measure)
from emsolver_forms import kinematics
from emsolver_forms.materials import (CardiacMaterial, Guccione, Incompressible,
                                      OrthotropicExponential, VolumetricPenalty)

COMM = MPI.COMM_WORLD
PAPER = OrthotropicExponential()  # documented defaults (Guccione 1995 set, converted)
K = 100.0                         # kPa, the VolumetricPenalty default
# Homogeneous states are represented exactly by Q1; what remains is the Newton tolerance
# (rtol 1e-10 on the residual) amplified by the tangent's conditioning: 1e-8 relative.
HOMOGENEOUS_RTOL = 1e-8


def unit_square(n=2):
    return dmesh.create_unit_square(COMM, n, n, dmesh.CellType.quadrilateral)


def integral(expr, measure):
    return COMM.allreduce(fem.assemble_scalar(fem.form(expr * measure)), MPI.SUM)


def mean_first_piola(solver):
    """Volume average of P (exact for homogeneous states). One form for all components (P
    against a piecewise-constant tensor test function: each cell's integral of each P_ij),
    not one form per component: the stress of a law like Holzapfel-Ogden costs seconds to
    compile."""
    mesh = solver.mesh
    n = mesh.geometry.dim
    dx = ufl.Measure("dx", domain=mesh, metadata={"quadrature_degree": 2})
    W = fem.functionspace(mesh, ("DG", 0, (n, n)))
    cells = fem.assemble_vector(fem.form(ufl.inner(solver.first_piola(), ufl.TestFunction(W))
                                         * dx))
    local = cells.array[:W.dofmap.index_map.size_local * n * n].reshape(-1, n, n).sum(axis=0)
    vol = integral(fem.Constant(mesh, 1.0), dx)
    return COMM.allreduce(local, MPI.SUM) / vol


# Hand-written stresses for diagonal F = diag(l1, l2[, l3]), fibre e_x, sheet e_y ----------------
def paper_S_diag(l1, l2, law=PAPER, K=K):
    """S11, S22 of the seed-paper law in 2D (plane strain, J = l1 l2)."""
    Q = law.b_l * (l1 ** 2 - 1) ** 2 + law.b_t * (l2 ** 2 - 1) ** 2
    J = l1 * l2
    S11 = 2 * law.c * law.b_l * (l1 ** 2 - 1) * np.exp(Q) + 2 * K * (J - 1) * J / l1 ** 2
    S22 = 2 * law.c * law.b_t * (l2 ** 2 - 1) * np.exp(Q) + 2 * K * (J - 1) * J / l2 ** 2
    return S11, S22


def guccione_S_diag(lam, law, K):
    """S_ii of the Guccione law, dW/dE = C exp(Q) b_i E_ii, plus 2K(J-1)J/lam_i^2."""
    e = (np.asarray(lam) ** 2 - 1) / 2
    b = np.array([law.b_f, law.b_t, law.b_t])
    Q = np.sum(b * e ** 2)
    J = np.prod(lam)
    return law.C * np.exp(Q) * b * e + 2 * K * (J - 1) * J / np.asarray(lam) ** 2


def free_transverse_stretch(l1, Ta=0.0):
    """l2 with S22 = 0 (traction-free lateral faces) at fibre stretch l1."""
    return brentq(lambda l2: paper_S_diag(l1, l2)[1], 0.5, 2.0, xtol=1e-15)


# ------------------------------------------------------------------------------------------
def test_uniaxial_stretch_first_piola_matches_analytic():
    l1 = 1.1
    solver = MechanicsSolver(unit_square(), CardiacMaterial(), fibre=(1, 0), sheet=(0, 1),
                             bcs=[Roller("left", 0), Roller("bottom", 1),
                                  Roller("right", 0, value=l1 - 1)])
    solver.solve()
    l2 = free_transverse_stretch(l1)
    P11 = l1 * paper_S_diag(l1, l2)[0]
    assert 1 + solver.displacement_at((1.0, 1.0))[1] == pytest.approx(l2, rel=HOMOGENEOUS_RTOL)
    P = mean_first_piola(solver)
    np.testing.assert_allclose(P, [[P11, 0], [0, 0]], rtol=HOMOGENEOUS_RTOL,
                               atol=HOMOGENEOUS_RTOL * P11)
    # the reaction on the pulled face is the same stress, integrated over the face
    reaction = integral(solver.first_piola()[0, 0], boundary_measure(solver.mesh, "right"))
    assert reaction == pytest.approx(P11, rel=HOMOGENEOUS_RTOL)


def test_equibiaxial_stretch_guccione_3d_matches_analytic():
    law, Kb, l = Guccione(C=2.0, b_f=8.0, b_t=2.0, b_fs=4.0), 50.0, 1.05
    mesh = dmesh.create_unit_cube(COMM, 2, 2, 2, dmesh.CellType.hexahedron)
    solver = MechanicsSolver(
        mesh, CardiacMaterial(law, VolumetricPenalty(Kb), active=None), fibre=(1, 0, 0),
        bcs=[Roller("left", 0), Roller("front", 1), Roller("bottom", 2),
             Roller("right", 0, value=l - 1), Roller("back", 1, value=l - 1)])
    solver.solve()
    l3 = brentq(lambda l3: guccione_S_diag([l, l, l3], law, Kb)[2], 0.5, 1.5, xtol=1e-15)
    S = guccione_S_diag([l, l, l3], law, Kb)
    assert 1 + solver.displacement_at((1.0, 1.0, 1.0))[2] == pytest.approx(l3,
                                                                         rel=HOMOGENEOUS_RTOL)
    P = mean_first_piola(solver)
    P_exact = np.diag([l * S[0], l * S[1], 0.0])
    np.testing.assert_allclose(P, P_exact, rtol=HOMOGENEOUS_RTOL,
                               atol=HOMOGENEOUS_RTOL * np.abs(P_exact).max())


def active_block(Ta_value, bcs=(Roller("left", 0), Roller("bottom", 1)), **kwargs):
    mesh = unit_square()
    Ta = fem.Function(fem.functionspace(mesh, ("Lagrange", 1)))
    Ta.x.array[:] = Ta_value
    solver = MechanicsSolver(mesh, CardiacMaterial(), fibre=(1, 0), sheet=(0, 1),
                             bcs=list(bcs), active_tension=Ta, **kwargs)
    return solver, Ta


def active_equilibrium_stretch(Ta):
    """Fibre stretch of a free block: S11 + S_A,11 = S11 + Ta/l1^2 = 0 with S22 = 0."""
    return brentq(lambda l1: paper_S_diag(l1, free_transverse_stretch(l1))[0] + Ta / l1 ** 2,
                  0.5, 1.0, xtol=1e-15)


def test_active_contraction_matches_scalar_equilibrium_and_newton_is_quadratic():
    Ta = 2.0  # kPa
    solver, _ = active_block(Ta)
    info = solver.solve()
    lam = active_equilibrium_stretch(Ta)
    assert 1 + solver.displacement_at((1.0, 1.0))[0] == pytest.approx(lam, rel=HOMOGENEOUS_RTOL)
    area = integral(fem.Constant(solver.mesh, 1.0), ufl.dx)
    assert integral(solver.stretch(), ufl.dx) / area == pytest.approx(lam, rel=HOMOGENEOUS_RTOL)
    assert lam < 0.95  # a real contraction, not a trivial state

    # Newton: observed order log(r_k+1/r_k)/log(r_k/r_k-1) on the last steps above round-off
    r = np.array(info.residuals)
    assert info.substeps == 1 and r[-1] < 1e-10 * r[0]
    above = r[r > 1e-13 * r[0]]  # below, round-off of the assembled residual dominates
    orders = np.log(above[2:] / above[1:-1]) / np.log(above[1:-1] / above[:-2])
    assert orders[-1] > 1.8, f"residuals {r}, orders {orders}"  # 2 for exact Newton


def test_pinned_point_instead_of_bottom_roller_gives_the_same_free_contraction():
    solver, _ = active_block(2.0, bcs=[Roller("left", 0), PinnedPoint((0.0, 0.0), (1,))])
    solver.solve()
    u = solver.displacement_at((1.0, 1.0)) - solver.displacement_at((1.0, 0.0))
    lam = active_equilibrium_stretch(2.0)
    assert 1 + solver.displacement_at((1.0, 0.5))[0] == pytest.approx(lam, rel=HOMOGENEOUS_RTOL)
    assert 1 + u[1] == pytest.approx(free_transverse_stretch(lam), rel=HOMOGENEOUS_RTOL)


def test_stretch_dependent_tension_callable_is_solved_implicitly():
    """T_A(u) = T0 lambda(u) given as a callable: equilibrium S11 + T0/lambda = 0."""
    T0 = 2.0
    solver = MechanicsSolver(unit_square(), CardiacMaterial(), fibre=(1, 0), sheet=(0, 1),
                             bcs=[Roller("left", 0), Roller("bottom", 1)],
                             active_tension=lambda u: T0 * kinematics.fibre_stretch(
                                 kinematics.deformation_gradient(u), ufl.as_vector([1.0, 0.0])))
    info = solver.solve()
    lam = brentq(lambda l1: paper_S_diag(l1, free_transverse_stretch(l1))[0] + T0 / l1,
                 0.5, 1.0, xtol=1e-15)
    assert 1 + solver.displacement_at((1.0, 1.0))[0] == pytest.approx(lam, rel=HOMOGENEOUS_RTOL)
    assert info.iterations <= 8  # consistent tangent incl. dT_A/du (5 for a given T_A)
    # a second solve starts from the accepted T_A and state: nothing left to do
    assert solver.solve().iterations == 0


@pytest.mark.serial   # counts; parallel runs are tested apart
def test_kept_jacobian_and_predictor_give_newtons_answers_with_fewer_builds():
    """A twitch-like load history on a non-homogeneous problem (T_A varies in space, clamped
    edge): modified Newton (kept Jacobian) from the linear predictor must land on the same
    equilibria as full Newton from u^n, to the Newton tolerance, with far fewer Jacobians."""
    mesh = unit_square(6)
    Vt = fem.functionspace(mesh, ("Lagrange", 1))
    runs = {}
    for fast in (False, True):
        Ta = fem.Function(Vt)
        solver = MechanicsSolver(mesh, CardiacMaterial(), fibre=(1, 0), sheet=(0, 1),
                                 bcs=[Fixed("left")], active_tension=Ta,
                                 reuse_jacobian=fast, extrapolate=fast)
        us, its = [], 0
        for k in range(1, 101):   # rise and fall, <= 0.1 kPa per step
            Ta.interpolate(lambda x, k=k: 2.0 * np.sin(np.pi * k / 100) * (1 + x[0] * x[1]))
            its += solver.solve(t=float(k), step=k).iterations
            us.append(solver.u.x.array.copy())
        runs[fast] = (np.array(us), solver.jacobian_builds, its)
    (u_ref, builds_ref, _), (u_fast, builds_fast, its_fast) = runs[False], runs[True]
    scale = COMM.allreduce(np.abs(u_ref).max(), MPI.MAX)
    diff = COMM.allreduce(np.abs(u_fast - u_ref).max(), MPI.MAX)
    assert scale > 1e-3 and diff <= HOMOGENEOUS_RTOL * scale
    assert builds_ref >= 100 and builds_fast <= builds_ref / 4
    assert its_fast <= 100 * 6    # never more than stale_max_it per step


def test_load_substepping_recovers_and_divergence_is_reported():
    Ta = 6.0
    solver, _ = active_block(Ta, petsc_options={"snes_max_it": 4})
    info = solver.solve(t=1.0, step=1)
    assert info.substeps > 1  # 4 Newton steps cannot take the full load at once
    lam = active_equilibrium_stretch(Ta)
    assert 1 + solver.displacement_at((1.0, 1.0))[0] == pytest.approx(lam, rel=HOMOGENEOUS_RTOL)

    failing, Ta_f = active_block(Ta, petsc_options={"snes_max_it": 1}, max_halvings=0)
    with pytest.raises(MechanicsDivergence, match=r"DIVERGED_MAX_IT.*t=0.5, step=3"):
        failing.solve(t=0.5, step=3)
    assert np.all(failing.u.x.array == 0.0)  # the last converged state is restored


def test_iterative_option_gmres_gamg_gives_the_same_equilibrium():
    solver, _ = active_block(2.0, linear_solver=LinearSolver("iterative"))
    solver.solve()
    assert solver.snes.getKSP().getPC().getType() == "gamg"
    assert solver.linear_solver_kind == "iterative"
    lam = active_equilibrium_stretch(2.0)
    # ksp_rtol 1e-8 per Newton step; the converged Newton residual is still 1e-10 relative
    assert 1 + solver.displacement_at((1.0, 1.0))[0] == pytest.approx(lam, rel=HOMOGENEOUS_RTOL)


def test_residual_taylor_remainder_is_second_order():
    """|R(u + h du) - R(u) - h J(u) du| = O(h^2) for the full residual (follower pressure,
    T_A(X), fibre fields)."""
    mesh = unit_square(3)
    Ta = fem.Function(fem.functionspace(mesh, ("Lagrange", 1)))
    Ta.interpolate(lambda x: 3.0 * (1 + x[1]))
    # fibres as Functions, rotating across the wall as in tissue
    V_f = fem.functionspace(mesh, ("Lagrange", 1, (2,)))
    fibre, sheet = fem.Function(V_f), fem.Function(V_f)
    fibre.interpolate(lambda x: np.vstack([np.cos(x[1]), np.sin(x[1])]))
    sheet.interpolate(lambda x: np.vstack([-np.sin(x[1]), np.cos(x[1])]))
    solver = MechanicsSolver(mesh, CardiacMaterial(), fibre=fibre, sheet=sheet,
                             bcs=[Fixed("left")], loads=[Pressure("top", 0.5)],
                             active_tension=Ta)
    # smooth, rank-independent state and direction (random nodal values can nearly invert
    # elements, where the exponential makes the O(h^3) term dominate at these h)
    solver.u.interpolate(lambda x: np.vstack([0.05 * np.sin(2 * x[0] + x[1]),
                                              0.05 * np.cos(x[0] * x[1])]))
    u0 = solver.u.x.array.copy()
    du_fn = fem.Function(solver.V)
    du_fn.interpolate(lambda x: np.vstack([x[0] * x[1], x[0] - x[1] ** 2]))

    def residual():
        b = dolfinx.fem.petsc.assemble_vector(solver._F)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        return b

    R0 = residual()
    A = dolfinx.fem.petsc.assemble_matrix(solver._J)
    A.assemble()
    Jdu = A.createVecLeft()
    A.mult(du_fn.x.petsc_vec, Jdu)
    remainders = []
    for h in [4e-2, 2e-2, 1e-2, 5e-3]:
        solver.u.x.array[:] = u0 + h * du_fn.x.array
        R = residual()
        R.axpy(-1.0, R0)
        R.axpy(-h, Jdu)
        remainders.append(R.norm())
    rates = np.log2(np.array(remainders[:-1]) / remainders[1:])
    # exact second order in the limit; 1.9 leaves room for the O(h^3) term at h = 4e-2
    assert np.all(rates > 1.9), f"remainders {remainders}, rates {rates}"


def bending_plate(n, degree):
    """Non-homogeneous: T_A rising with height bends a plate held by symmetry rollers.

    Rollers + traction-free sides give a smooth solution (no corner singularity). K = 2 kPa
    keeps the material compressible: with K = 100 kPa >> c, Q1 locks volumetrically and the
    observed orders on these meshes are only 1.6-1.8 (use degree 2 for such K)."""
    mesh = unit_square(n)
    Ta = fem.Function(fem.functionspace(mesh, ("Lagrange", degree)))
    Ta.interpolate(lambda x: 2.0 * (1 + x[1]) + np.sin(np.pi * x[0]))
    material = CardiacMaterial(compressibility=VolumetricPenalty(2.0))
    solver = MechanicsSolver(mesh, material, fibre=(1, 0), sheet=(0, 1),
                             bcs=[Roller("left", 0), Roller("bottom", 1)], active_tension=Ta,
                             degree=degree)
    solver.solve()
    return solver.u


@pytest.mark.serial   # a convergence rate; parallel runs are tested apart
def test_displacement_converges_at_second_order_in_l2():
    reference = bending_plate(32, degree=2)  # Q2: error ~h^3, 100x below the finest Q1's
    V_ref = reference.function_space
    cells = np.arange(V_ref.mesh.topology.index_map(2).size_local, dtype=np.int32)
    errors = []
    for n in (4, 8, 16):
        u_h = bending_plate(n, degree=1)
        u_i = fem.Function(V_ref)  # Q1 on a nested coarse mesh is exactly Q2 on the fine one
        u_i.interpolate_nonmatching(u_h, cells, fem.create_interpolation_data(
            V_ref, u_h.function_space, cells, padding=1e-10))
        e = u_i - reference
        errors.append(np.sqrt(integral(ufl.inner(e, e), ufl.dx)))
    rates = np.log2(np.array(errors[:-1]) / errors[1:])
    # Q1 in L2: order 2 (measured 1.95, 1.98); 0.1 covers the pre-asymptotic coarsest pair
    assert np.all(np.abs(rates - 2.0) < 0.1), f"errors {errors}, rates {rates}"


@pytest.mark.serial   # a check of the numbers; parallel runs are tested apart
def test_land2015_beam_tip_matches_consensus():
    """Land et al. 2015 problem 1: Guccione beam, clamped at x = 0, follower pressure 0.004 kPa
    on z = 0; the deformed z of (10, 0.5, 1) mm. Consensus about 4.17 mm (paper fig. 3;
    converged submissions roughly 4.15-4.19 mm).

    Q2, K = 100 kPa (demos/land2015_beam.py): 10x1x1 3.942, 20x2x2 4.081, 30x3x3 4.121,
    40x4x4 4.140 mm; fitting e ~ h^p to the last three (p = 1.3 observed, p = 2 theory)
    extrapolates to 4.16-4.18 mm, on the consensus. The 20x2x2 mesh is 2.0-2.4 % below its
    own limit, hence a 3 % tolerance."""
    mesh = dmesh.create_box(COMM, [[0.0, 0.0, 0.0], [10.0, 1.0, 1.0]], [20, 2, 2],
                            dmesh.CellType.hexahedron)
    material = CardiacMaterial(Guccione(C=2.0, b_f=8.0, b_t=2.0, b_fs=4.0),
                               VolumetricPenalty(100.0), active=None)
    solver = MechanicsSolver(mesh, material, fibre=(1.0, 0.0, 0.0), bcs=[Fixed("left")],
                             loads=[Pressure("bottom", 0.004)], degree=2)
    solver.solve()
    z = 1.0 + solver.displacement_at((10.0, 0.5, 1.0))[2]
    assert z == pytest.approx(4.17, rel=0.03)
    # 1 and 2 ranks solve the same discrete problem: the serial value to Newton tolerance
    assert z == pytest.approx(4.0814738, rel=1e-6)


@pytest.mark.parametrize("spec, message", [
    (Roller("left", 2), "component"),
    (Fixed("nowhere"), "unknown boundary part"),
    (PinnedPoint((0.5, 0.3)), "not a vertex"),
    (Fixed(lambda x: x[0] > 5.0), "contains no facet"),
])
def test_bad_boundary_specs_raise(spec, message):
    with pytest.raises(ValueError, match=message):
        MechanicsSolver(unit_square(), CardiacMaterial(), fibre=(1, 0), sheet=(0, 1),
                        bcs=[spec])


def test_bad_inputs_raise():
    mesh = unit_square()
    with pytest.raises(ValueError, match="fibre"):
        MechanicsSolver(mesh, CardiacMaterial(), fibre=(0, 0), sheet=(0, 1))
    with pytest.raises(ValueError, match="material"):
        MechanicsSolver(mesh, "guccione", fibre=(1, 0))
    with pytest.raises(ValueError, match="degree"):
        MechanicsSolver(mesh, CardiacMaterial(), fibre=(1, 0), sheet=(0, 1), degree=0)


# Exactly incompressible (mixed u-p, Taylor-Hood) -------------------------------------------
def incompressible_paper_state(l1, Ta=0.0):
    """Plane strain, J = 1: l2 = 1/l1. S = S_P - p C^-1 + S_A with S_A,11 = Ta/l1^2, and
    S22 = 2 c b_t (l2^2 - 1) e^Q - p / l2^2 = 0 (traction-free lateral faces) gives the
    pressure p = 2 c b_t (l2^2 - 1) e^Q l2^2. Returns (l2, p, S11)."""
    law = PAPER
    l2 = 1.0 / l1
    Q = law.b_l * (l1 ** 2 - 1) ** 2 + law.b_t * (l2 ** 2 - 1) ** 2
    p = 2 * law.c * law.b_t * (l2 ** 2 - 1) * np.exp(Q) * l2 ** 2
    S11 = 2 * law.c * law.b_l * (l1 ** 2 - 1) * np.exp(Q) - p / l1 ** 2 + Ta / l1 ** 2
    return l2, p, S11


def test_incompressible_uniaxial_stretch_keeps_volume_and_matches_analytic_pressure():
    l1 = 1.1
    solver = MechanicsSolver(unit_square(), CardiacMaterial(compressibility=Incompressible()),
                             fibre=(1, 0), sheet=(0, 1), degree=2,
                             bcs=[Roller("left", 0), Roller("bottom", 1),
                                  Roller("right", 0, value=l1 - 1)])
    solver.solve()
    l2, p, S11 = incompressible_paper_state(l1)
    assert p < 0 < S11  # lateral contraction is resisted by the sheet term: p is a tension
    assert 1 + solver.displacement_at((1.0, 1.0))[1] == pytest.approx(l2, rel=HOMOGENEOUS_RTOL)
    assert solver.p.function_space.ufl_element().embedded_superdegree == 1  # Q2-Q1
    area = integral(fem.Constant(solver.mesh, 1.0), ufl.dx)
    assert integral(solver.p, ufl.dx) / area == pytest.approx(p, rel=HOMOGENEOUS_RTOL)
    J = kinematics.jacobian(solver.deformation_gradient())
    assert np.sqrt(integral((J - 1) ** 2, ufl.dx)) < HOMOGENEOUS_RTOL
    P = mean_first_piola(solver)
    np.testing.assert_allclose(P, [[l1 * S11, 0], [0, 0]], rtol=HOMOGENEOUS_RTOL,
                               atol=HOMOGENEOUS_RTOL * l1 * S11)


def test_incompressible_active_contraction_with_pinned_point_and_kept_jacobian():
    """Free active contraction (Roller + PinnedPoint on the displacement sub-space), T_A
    ramped over steps with the kept Jacobian and the predictor: S11 = 0 at J = 1."""
    mesh = unit_square()
    Ta = fem.Function(fem.functionspace(mesh, ("Lagrange", 1)))
    solver = MechanicsSolver(mesh, CardiacMaterial(compressibility=Incompressible()),
                             fibre=(1, 0), sheet=(0, 1), degree=2, active_tension=Ta,
                             bcs=[Roller("left", 0), PinnedPoint((0.0, 0.0), (1,))],
                             reuse_jacobian=True, extrapolate=True)
    for k in range(1, 5):
        Ta.x.array[:] = 0.5 * k
        solver.solve(step=k)
    lam = brentq(lambda l1: incompressible_paper_state(l1, Ta=2.0)[2], 0.5, 1.0, xtol=1e-15)
    assert lam < 0.95
    assert 1 + solver.displacement_at((1.0, 0.5))[0] == pytest.approx(lam, rel=HOMOGENEOUS_RTOL)
    u = solver.displacement_at((1.0, 1.0)) - solver.displacement_at((1.0, 0.0))
    assert 1 + u[1] == pytest.approx(1 / lam, rel=HOMOGENEOUS_RTOL)
    area = integral(fem.Constant(mesh, 1.0), ufl.dx)
    assert integral(solver.stretch(), ufl.dx) / area == pytest.approx(lam, rel=HOMOGENEOUS_RTOL)
    p = incompressible_paper_state(lam, Ta=2.0)[1]
    assert integral(solver.p, ufl.dx) / area == pytest.approx(p, rel=HOMOGENEOUS_RTOL)
    assert solver.jacobian_builds < 4 * 3  # kept across steps


@pytest.mark.serial   # a check of the numbers; parallel runs are tested apart
def test_land2015_beam_incompressible_q2q1_matches_consensus():
    """The benchmark as specified (incompressible), Taylor-Hood Q2-Q1 on the coarsest mesh
    10x1x1, 4 load steps: within 0.5 % of the consensus 4.17 mm (penalty Q2 on this mesh:
    3.942 mm, -5.5 %)."""
    mesh = dmesh.create_box(COMM, [[0.0, 0.0, 0.0], [10.0, 1.0, 1.0]], [10, 1, 1],
                            dmesh.CellType.hexahedron)
    material = CardiacMaterial(Guccione(C=2.0, b_f=8.0, b_t=2.0, b_fs=4.0), Incompressible(),
                               active=None)
    solver = MechanicsSolver(mesh, material, fibre=(1.0, 0.0, 0.0), bcs=[Fixed("left")],
                             loads=[Pressure("bottom", 0.0)], degree=2)
    for k in range(1, 5):  # the beam bends by 40 % of its length: ramp the load
        solver.pressures[0].value = 0.004 * k / 4
        solver.solve(step=k)
    z = 1.0 + solver.displacement_at((10.0, 0.5, 1.0))[2]
    assert z == pytest.approx(4.17, rel=0.005)
    # 1 and 2 ranks solve the same discrete problem: the serial value to Newton tolerance
    assert z == pytest.approx(4.1575275, rel=1e-6)


def test_incompressible_bad_combinations_raise():
    material = CardiacMaterial(compressibility=Incompressible())
    with pytest.raises(ValueError, match=r"needs degree >= 2 \(Taylor-Hood"):
        MechanicsSolver(unit_square(), material, fibre=(1, 0), sheet=(0, 1), degree=1)
    with pytest.raises(ValueError, match="direct solve"):
        MechanicsSolver(unit_square(), material, fibre=(1, 0), sheet=(0, 1), degree=2,
                        petsc_options={"ksp_type": "gmres", "pc_type": "gamg"})


def test_adaptive_continuation_grows_after_easy_steps_and_names_the_fraction_reached():
    """A failed load step is retried from the last converged sub-step at half the size and an
    easy sub-step doubles the next: with 4 Newton iterations a Newton solve the full T_A
    fails and the solve finishes in fewer sub-steps than the smallest size would need; with 1
    iteration it stops at the smallest sub-step, naming the load fraction it reached."""
    Ta = 6.0
    solver, _ = active_block(Ta, petsc_options={"snes_max_it": 4}, max_halvings=6)
    info = solver.solve(t=1.0, step=1)
    assert 1 < info.substeps < 2 ** 6
    lam = active_equilibrium_stretch(Ta)
    assert 1 + solver.displacement_at((1.0, 1.0))[0] == pytest.approx(lam, rel=HOMOGENEOUS_RTOL)
    failing, _ = active_block(1e4, petsc_options={"snes_max_it": 1}, max_halvings=2)
    with pytest.raises(MechanicsDivergence, match=r"at load fraction [0-9.e-]+ with sub-steps "
                                                  r"down to 0.25 of the load"):
        failing.solve(t=0.5, step=3)
    assert np.all(failing.u.x.array == 0.0)


def test_a_dead_solvers_petsc_options_do_not_reach_the_next():
    """Each solver's SNES options sit in PETSc's global database under its own prefix, never
    reused: a prefix made from id() once let a solver at a recycled address inherit a dead
    one's options (an intermittent Krylov count in test_linear_solver.py)."""
    def make(**options):
        return MechanicsSolver(unit_square(), CardiacMaterial(), fibre=(1, 0), sheet=(0, 1),
                               bcs=[Roller("left", 0), Roller("bottom", 1)],
                               petsc_options=options)

    first = make(snes_max_it=7)
    prefix = first.snes.getOptionsPrefix()
    assert PETSc.Options().hasName(prefix + "snes_max_it")
    second = make()
    assert second.snes.getOptionsPrefix() != prefix
    assert second.snes.getTolerances()[3] != 7
    del first
    gc.collect()
    assert not PETSc.Options().hasName(prefix + "snes_max_it")
