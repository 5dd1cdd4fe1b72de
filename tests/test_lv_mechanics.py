"""LV mechanics on the Land et al. 2015 ellipsoid (emsolver/mechanics/lv_benchmark.py): small-load limit
against linear elasticity, problem 2 on the coarse mesh against the converged benchmark value,
1 and 2 ranks. The full tables are benchmarks/bench_lv.py's (benchmarks/RESULTS.md)."""
import numpy as np
import pytest
import ufl
from dolfinx import fem
from dolfinx.fem.petsc import LinearProblem
from mpi4py import MPI

from emsolver.mechanics import lv_benchmark as lvb

COMM = MPI.COMM_WORLD
COARSE = 3.0    # mm, the coarsest mesh of the benchmark series (1047 tetrahedra)


@pytest.fixture(scope="module")
def case2():
    return lvb.make_case(lvb.PROBLEM_2, COARSE, comm=COMM)


def linear_volume_change(case, pressure):
    """Cavity volume change of linearised problem 2 on the same mesh and Taylor-Hood pair.

    Guccione with b_f = b_t = b_fs = 1 is W = (C/2)(exp(E:E) - 1) = (C/2) E:E + O(E^4), so
    S = C E to first order and the linearised incompressible law is sigma = C eps(u) - p I
    (shear modulus C/2), with div u = 0. The follower load linearises to the dead load
    p_endo N, and dV = -int_ENDO u . N dA (N points out of the wall, into the cavity)."""
    import basix.ufl

    g = case.geometry
    msh = g.mesh
    cell = msh.basix_cell()
    W = fem.functionspace(msh, basix.ufl.mixed_element([
        basix.ufl.element("Lagrange", cell, 2, shape=(3,)), basix.ufl.element("Lagrange", cell, 1)]))
    (u, p), (v, q) = ufl.TrialFunctions(W), ufl.TestFunctions(W)
    C = lvb.PROBLEM_2.passive.C
    md = {"quadrature_degree": case.quadrature_degree}
    dx = ufl.Measure("dx", domain=msh, metadata=md)
    ds = ufl.Measure("ds", domain=msh, subdomain_data=g.facet_tags, metadata=md)
    N = ufl.FacetNormal(msh)
    eps = ufl.sym(ufl.grad(u))
    a = (C * ufl.inner(eps, ufl.sym(ufl.grad(v))) - p * ufl.div(v) - q * ufl.div(u)) * dx
    L = -pressure * ufl.inner(N, v) * ds(g.marker("ENDO"))
    V0, _ = W.sub(0).collapse()
    zero = fem.Function(V0)
    msh.topology.create_connectivity(2, 3)
    dofs = fem.locate_dofs_topological((W.sub(0), V0), 2, g.facet_tags.find(g.marker("BASE")))
    bc = fem.dirichletbc(zero, dofs, W.sub(0))
    w = LinearProblem(a, L, bcs=[bc], petsc_options={
        "ksp_type": "preonly", "pc_type": "lu", "pc_factor_mat_solver_type": "mumps"}).solve()
    u_h = w.sub(0).collapse()
    dV = -ufl.inner(u_h, N) * ds(g.marker("ENDO"))
    return COMM.allreduce(fem.assemble_scalar(fem.form(dV)), MPI.SUM)


@pytest.mark.serial   # a check of the numbers; 2 ranks = 1 rank is tested apart
def test_small_inflation_volume_change_is_the_linearised_one(case2):
    """At small pressures the nonlinear volume change tends to the linear one, with an error
    first order in p: r(p) = dV(p) / dV_lin(p) = 1 + a p + O(p^2), so r(2p) - 1 = 2 (r(p) - 1)
    up to O(p^2) (same mesh: the test sees the tangent of the discrete problem at u = 0 --
    material law, follower pressure and volume functional -- not a mesh error)."""
    p = 0.02   # kPa (C = 10 kPa: strains of order 0.1 %)
    compliance = linear_volume_change(case2, 1.0)    # mm^3 per kPa (the problem is linear)
    ratios = []
    for load in (p, 2 * p):
        res = lvb.solve(lvb.PROBLEM_2.scaled(load / lvb.PROBLEM_2.pressure), case=case2,
                        load_steps=1)
        ratios.append((res.volume - res.volume0) / (compliance * load))
    dev = np.array(ratios) - 1.0
    assert 1e-4 < abs(dev[0]) < 0.05, ratios          # close, yet not the linear solve itself
    assert dev[1] / dev[0] == pytest.approx(2.0, abs=0.05), ratios


@pytest.mark.serial   # a check of the numbers; 2 ranks = 1 rank is tested apart
def test_problem2_coarse_apex_within_its_measured_mesh_error(case2):
    """Land 2015 problem 2 (10 kPa) on the 3 mm mesh, Taylor-Hood P2-P1. The series
    3 / 2.5 / 2 mm (benchmarks/RESULTS.md, bench_lv.py --series) gives the endocardial apex
    at -26.2554 / -26.3367 / -26.4082 mm and the epicardial at -28.0217 / -28.0624 / -28.1040;
    Richardson limits -26.50 .. -26.57 and -28.18 .. -28.29 (the spread: h taken as the target
    size or as cells^-1/3). Limits used: the midpoints; the 3 mm mesh is 0.28 / 0.22 mm from
    them. Bound: 1.5 x that measured error, and on the stiff side (a coarse mesh inflates less)."""
    res = lvb.solve(lvb.PROBLEM_2, case=case2)
    for z, limit, err in ((res.endo_apex_z, -26.53, 0.28), (res.epi_apex_z, -28.24, 0.22)):
        assert abs(z - limit) < 1.5 * err, res
        assert z > limit, res
    assert res.volume > 4 * res.volume0    # the cavity inflates over fourfold at 10 kPa
    assert res.min_det_F > 0.3             # no folded element (lv_benchmark.min_det_F)


@pytest.mark.skipif(COMM.size == 1, reason="compares this run's ranks with one rank")
def test_two_ranks_equal_one_rank():
    """Problem 3 (fibres, active tension, pressure) at a tenth of its load: the partitioned
    solve equals the same mesh solved on one rank, to Newton tolerance."""
    small = lvb.PROBLEM_3.scaled(0.1)
    par = lvb.solve(small, COARSE, comm=COMM, load_steps=1)
    ser = lvb.solve(small, COARSE, comm=MPI.COMM_SELF, load_steps=1)
    assert par.cells == ser.cells
    for key in ("endo_apex_z", "epi_apex_z", "volume", "volume0", "min_det_F"):
        assert getattr(par, key) == pytest.approx(getattr(ser, key), rel=1e-8), key


def test_bad_inputs_raise_before_meshing():
    with pytest.raises(ValueError, match="formulation must be one of"):
        lvb.solve(lvb.PROBLEM_2, formulation="p3")
    with pytest.raises(ValueError, match="load_steps"):
        lvb.solve(lvb.PROBLEM_2, load_steps=0)
