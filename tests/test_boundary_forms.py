"""forms.boundary on the Land 2015 LV: cavity volume, follower pressure, Robin springs.

References:
* the analytic volume of the truncated ellipsoidal cavity, pi r_s^2 [(z_b - z_a) -
  (z_b^3 - z_a^3) / (3 r_l^2)], z_a = -r_l (LVEllipsoid.cavity_volume): the faceted cavity
  with vertices on the ellipsoid is inscribed, so it is smaller, by O(h^2) (measured 3.2 %,
  1.6 %, 0.88 %, 0.42 % at h = 3, 2, 1.5, 1 mm);
* exact kinematics: a rigid translation leaves V unchanged, a uniform scaling x = s X
  multiplies it by s^3 (to round-off: the faceted mesh maps onto itself);
* virtual work: the follower-pressure load is the derivative of -p V, i.e.
  int p J F^-T N . v dA = -p dV[v], exactly (discretely) for test functions that vanish on the
  base rim, at any deformed state.
"""
import numpy as np
import pytest
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fpetsc
from mpi4py import MPI
from petsc4py import PETSc

from emsolver.geometry.lv_ellipsoid import LVEllipsoid, lv_ellipsoid
from emsolver_forms.boundary import cavity_volume, follower_pressure, robin_spring, surface_moments


def assemble(form, comm):
    return comm.allreduce(fem.assemble_scalar(fem.form(form)))


def base_centroid(u, ds_base, comm):
    area, moments = surface_moments(u, ds_base)
    a = assemble(area, comm)
    return np.array([assemble(m, comm) for m in moments]) / a


@pytest.fixture(scope="module")
def lv():
    shape = LVEllipsoid(mesh_size=3.0)
    g = lv_ellipsoid(shape, unit="mm")
    V = fem.functionspace(g.mesh, ("Lagrange", 1, (3,)))
    ds = ufl.Measure("ds", domain=g.mesh, subdomain_data=g.facet_tags)
    return shape, g, V, ds


def test_undeformed_cavity_volume_matches_the_truncated_ellipsoid():
    """h = 1 mm: within 0.5 % of the smooth cavity, and below it (inscribed polyhedron)."""
    shape = LVEllipsoid(mesh_size=1.0)
    g = lv_ellipsoid(shape, unit="mm")
    u = fem.Function(fem.functionspace(g.mesh, ("Lagrange", 1, (3,))))
    ds = ufl.Measure("ds", domain=g.mesh, subdomain_data=g.facet_tags)
    V = assemble(cavity_volume(u, ds(g.marker("ENDO")), (0.0, 0.0, shape.z_base)), g.mesh.comm)
    exact = shape.cavity_volume()
    assert exact == pytest.approx(np.pi * 49 * (22 - (125 + 17 ** 3) / (3 * 289)), rel=1e-14)
    assert 0 < (exact - V) / exact < 0.005, (V, exact)


@pytest.mark.serial   # an identity of the form; its parallel sum: the truncated-ellipsoid volume
def test_cavity_volume_is_invariant_under_rigid_translation(lv):
    shape, g, Vu, ds = lv
    comm = g.mesh.comm
    endo, base = ds(g.marker("ENDO")), ds(g.marker("BASE"))
    u = fem.Function(Vu)
    x0 = (0.0, 0.0, shape.z_base)
    V0 = assemble(cavity_volume(u, endo, x0), comm)
    # in the base plane: the rim stays in z = z_base, the fixed x0 is right
    u.interpolate(lambda x: np.tile([[1.3], [-0.7], [0.0]], (1, x.shape[1])))
    assert assemble(cavity_volume(u, endo, x0), comm) == pytest.approx(V0, rel=1e-12)
    # out of the plane: x0 must follow the base (its deformed centroid) ...
    c = np.array([0.4, 0.2, 2.5])
    u.interpolate(lambda x: np.tile(c[:, None], (1, x.shape[1])))
    x0_moved = base_centroid(u, base, comm)
    assert assemble(cavity_volume(u, endo, x0_moved), comm) == pytest.approx(V0, rel=1e-12)
    # ... a fixed x0 errs by (distance from the lid plane) x (lid area) / 3, lid area =
    # e_z . int_ENDO N dA (the documented affine dependence on x0)
    N = ufl.FacetNormal(g.mesh)
    lid_area = assemble(N[2] * endo, comm)   # the rim polygon's area, about pi rho_rim^2
    assert 0.9 < lid_area / (np.pi * 49 * (1 - 25 / 289)) < 1.0
    V_fixed = assemble(cavity_volume(u, endo, x0), comm)
    assert V_fixed - V0 == pytest.approx(-c[2] * lid_area / 3, rel=1e-10)


@pytest.mark.serial   # an identity of the form; its parallel sum: the truncated-ellipsoid volume
def test_cavity_volume_scales_with_the_cube_of_a_uniform_stretch(lv):
    shape, g, Vu, ds = lv
    comm = g.mesh.comm
    endo, base = ds(g.marker("ENDO")), ds(g.marker("BASE"))
    u = fem.Function(Vu)
    V0 = assemble(cavity_volume(u, endo, (0.0, 0.0, shape.z_base)), comm)
    for s in (0.8, 1.25):
        u.interpolate(lambda x: (s - 1.0) * x)
        x0 = base_centroid(u, base, comm)
        assert x0[2] == pytest.approx(s * shape.z_base, rel=1e-12)
        assert assemble(cavity_volume(u, endo, x0), comm) == pytest.approx(s ** 3 * V0, rel=1e-12)


def test_follower_pressure_is_minus_p_times_the_volume_derivative(lv):
    shape, g, Vu, ds = lv
    endo = ds(g.marker("ENDO"))
    u = fem.Function(Vu)
    # a smooth, non-trivial deformation; the rim may move, only rim-free v are compared
    u.interpolate(lambda x: np.vstack([0.05 * x[1] * x[2], -0.03 * x[0] ** 2 / 10,
                                       0.02 * (x[2] - shape.z_base) * x[0] / 10]))
    v = ufl.TestFunction(Vu)
    p = 1.7
    load = fpetsc.assemble_vector(fem.form(follower_pressure(p, u, v, endo)))
    dV = fpetsc.assemble_vector(fem.form(ufl.derivative(
        cavity_volume(u, endo, (0.0, 0.0, shape.z_base)), u, v)))
    for vec in (load, dV):
        vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    fdim = g.mesh.topology.dim - 1
    rim = fem.locate_dofs_topological(Vu, fdim, g.facet_tags.find(g.marker("BASE")))
    keep = np.setdiff1d(np.arange(Vu.dofmap.index_map.size_local), rim)
    blocks = (3 * keep[:, None] + np.arange(3)).ravel()
    a, b = load.array[blocks], -p * dV.array[blocks]
    scale = np.abs(b).max(initial=0)
    scale = Vu.mesh.comm.allreduce(scale, op=MPI.MAX)
    assert scale > 0
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale)


def test_robin_springs_full_normal_and_dashpot(lv):
    shape, g, Vu, ds = lv
    comm = g.mesh.comm
    base = ds(g.marker("BASE"))
    area = assemble(1.0 * base, comm)
    c, c_prev = np.array([0.3, -0.2, 0.5]), np.array([0.1, 0.1, 0.1])
    u, u_prev = fem.Function(Vu), fem.Function(Vu)
    u.interpolate(lambda x: np.tile(c[:, None], (1, x.shape[1])))
    u_prev.interpolate(lambda x: np.tile(c_prev[:, None], (1, x.shape[1])))
    k, eta, dt = 2.0, 0.5, 0.25
    # with v = u the term is the work k |u|^2 A; the base normal is +z
    assert assemble(robin_spring(k, u, u, base), comm) == pytest.approx(k * c @ c * area,
                                                                        rel=1e-12)
    assert assemble(robin_spring(k, u, u, base, "normal"), comm) == pytest.approx(
        k * c[2] ** 2 * area, rel=1e-12)
    force = k * c + eta * (c - c_prev) / dt
    assert assemble(robin_spring(k, u, u, base, eta=eta, u_prev=u_prev, dt=dt),
                    comm) == pytest.approx(force @ c * area, rel=1e-12)
    with pytest.raises(ValueError, match="u_prev"):
        robin_spring(k, u, u, base, eta=eta)
    with pytest.raises(ValueError, match="direction"):
        robin_spring(k, u, u, base, direction="tangential")


def test_robin_spring_along_the_current_normal_in_simple_shear():
    """current=True (fenicsx-pulse's RobinBC spring): k (u.n) n da with n da = J F^-T N dA.
    Unit cube, simple shear u = gamma Y e_x (J = 1): on the face X = 1 (N = e_x) the current
    normal is n = (1, -gamma, 0)/s, da = s dA, s = sqrt(1 + gamma^2); against v = e_x the work
    is k int (gamma Y / s)(1 / s) s dA = k gamma / (2 s), the reference spring's k gamma / 2,
    the full current spring's k (gamma / 2) s. The dashpot stays on the reference normal."""
    from dolfinx import mesh as dmesh

    comm = MPI.COMM_WORLD
    msh = dmesh.create_unit_cube(comm, 2, 2, 2)
    facets = dmesh.locate_entities_boundary(msh, 2, lambda x: np.isclose(x[0], 1.0))
    tags = dmesh.meshtags(msh, 2, np.sort(facets), np.ones(len(facets), dtype=np.int32))
    face = ufl.Measure("ds", domain=msh, subdomain_data=tags)(1)
    gamma, k, eta = 0.4, 3.0, 0.7
    s = np.sqrt(1 + gamma ** 2)
    u = fem.Function(fem.functionspace(msh, ("Lagrange", 1, (3,))))
    u.interpolate(lambda x: np.vstack([gamma * x[1], 0 * x[1], 0 * x[1]]))
    e_x = ufl.as_vector((1.0, 0.0, 0.0))
    work = {(d, c): assemble(robin_spring(k, u, e_x, face, d, current=c), comm)
            for d in ("normal", "full") for c in (False, True)}
    assert work["normal", True] == pytest.approx(k * gamma / (2 * s), rel=1e-12)
    assert work["normal", False] == pytest.approx(k * gamma / 2, rel=1e-12)
    assert work["full", True] == pytest.approx(k * gamma / 2 * s, rel=1e-12)
    assert work["full", False] == pytest.approx(k * gamma / 2, rel=1e-12)
    # the dashpot on the velocity u (as if from rest over dt = 1): along N on dA, also current
    damped = assemble(robin_spring(0.0, u, e_x, face, "normal", eta=eta, velocity=u,
                                   current=True), comm)
    assert damped == pytest.approx(eta * gamma / 2, rel=1e-12)
