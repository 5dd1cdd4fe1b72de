"""Fibre fields: transmural coordinates, the helix rule on the LV and the slab, LDRB, files.

References:
* the Laplace transmural solver against the exact solution between concentric spheres,
  t = (1/r_endo - 1/r) / (1/r_endo - 1/r_epi), on a hemispherical shell cut at z = 0 (where
  the zero-flux base condition holds exactly), with its convergence order;
* the helix angle measured against Land et al. 2015's own parametrisation of the ellipsoid
  (Proc R Soc A 471:20150641, problem 3): e_u = dx/du, e_v = dx/dv of
  x = (r_s sin u cos v, r_s sin u sin v, r_l cos u), r_s = 7 + 3t, r_l = 17 + 3t (mm), u, v
  recovered from the point -- computed here independently of emsolver's frame code.
"""
import numpy as np
import pytest
import ufl
from dolfinx import fem, mesh as dmesh
from mpi4py import MPI

from emsolver.fibres import Microstructure
from emsolver.fibres.coordinates import ellipsoid_transmural, transmural_laplace
from emsolver.fibres.fibre_file import FibreFileError, read_microstructure, write_microstructure
from emsolver.fibres.rule_based import lv_rule, slab_rule
from emsolver.geometry.lv_ellipsoid import LVEllipsoid, lv_ellipsoid

ROUND = 1e-12


def arrays(ms: Microstructure):
    return [getattr(ms, k).x.array.reshape(-1, 3) for k in ("f0", "s0", "n0")]


def assert_orthonormal_right_handed(ms):
    f, s, n = arrays(ms)
    for v in (f, s, n):
        np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, atol=ROUND)
    for a, b in ((f, s), (f, n), (s, n)):
        assert np.abs(np.sum(a * b, axis=1)).max(initial=0) < ROUND
    np.testing.assert_allclose(np.cross(f, s), n, atol=ROUND)


def land_directions(x_mm, shape, t):
    """Land's unit e_u (apex -> base) and e_v at points x (mm) on the level ellipsoid t."""
    rs, rl = shape.radii(t)
    v = np.arctan2(-x_mm[:, 1], -x_mm[:, 0])        # x = r_s sin(u) cos(v) with sin(u) < 0
    rho = np.hypot(x_mm[:, 0], x_mm[:, 1])
    u = np.arctan2(-rho / rs, x_mm[:, 2] / rl)       # sin(u) = -rho/r_s, cos(u) = z/r_l
    e_u = np.column_stack([rs * np.cos(u) * np.cos(v), rs * np.cos(u) * np.sin(v),
                           -rl * np.sin(u)])
    e_v = np.column_stack([-rs * np.sin(u) * np.sin(v), rs * np.sin(u) * np.cos(v),
                           np.zeros_like(u)])
    return (e_u / np.linalg.norm(e_u, axis=1)[:, None], e_v / np.linalg.norm(e_v, axis=1)[:, None])


def helix_angle_land(f, x_mm, shape, t):
    """atan2(f . e_u, f . e_v) in degrees, folded to (-90, 90] (f and -f are one fibre)."""
    e_u, e_v = land_directions(x_mm, shape, t)
    a = np.degrees(np.arctan2(np.sum(f * e_u, 1), np.sum(f * e_v, 1)))
    return (a + 90.0) % 180.0 - 90.0


@pytest.fixture(scope="module")
def lv():
    shape = LVEllipsoid(mesh_size=3.0)
    return shape, lv_ellipsoid(shape, unit="cm")


# ------------------------------------------------------------------------ transmural t
def sphere_shell_error(h):
    """L2 error of the Laplace t on the hemispherical shell 7 <= r <= 10 mm, z <= 0."""
    geometry = lv_ellipsoid(LVEllipsoid(7.0, 7.0, 10.0, 10.0, z_base=0.0, mesh_size=h), unit="mm")
    t = transmural_laplace(geometry)
    msh = geometry.mesh
    r = ufl.sqrt(ufl.inner(ufl.SpatialCoordinate(msh), ufl.SpatialCoordinate(msh)))
    exact = (1 / 7 - 1 / r) / (1 / 7 - 1 / 10)
    dx = ufl.dx(domain=msh, metadata={"quadrature_degree": 6})
    err2, vol = (msh.comm.allreduce(fem.assemble_scalar(fem.form(e * dx)))
                 for e in ((t - exact) ** 2, 1.0 + 0 * r))
    return np.sqrt(err2 / vol)


@pytest.mark.serial   # a convergence rate; the solve on 2 ranks: the transmural tests below
def test_laplace_transmural_converges_to_the_sphere_solution():
    """P1 on flat-faceted shells: the L2 error should fall like h^2 (measured order 1.97 for
    h = 1 -> 0.5 mm; asserted > 1.7 to allow the unstructured meshes' scatter)."""
    e1, e2 = sphere_shell_error(1.0), sphere_shell_error(0.5)
    order = np.log(e1 / e2) / np.log(2.0)
    assert e2 < 3e-3 and order > 1.7, (e1, e2, order)


def test_transmural_coordinates_are_0_on_endo_and_1_on_epi(lv):
    shape, geometry = lv
    t_laplace = transmural_laplace(geometry)
    x = t_laplace.function_space.tabulate_dof_coordinates()
    t_exact = ellipsoid_transmural(x, shape, scale=0.1)
    assert t_exact.min() >= 0 and t_exact.max() <= 1
    msh = geometry.mesh
    for name, value in (("ENDO", 0.0), ("EPI", 1.0)):
        facets = geometry.facet_tags.find(geometry.marker(name))
        dofs = fem.locate_dofs_topological(t_laplace.function_space, 2, facets)
        assert np.abs(t_laplace.x.array[dofs] - value).max(initial=0) < 1e-10
        assert np.abs(t_exact[dofs] - value).max(initial=0) < 1e-6   # CAD projection
    # inside the wall the two differ only by the thick-wall curvature effect (a few %)
    diff = msh.comm.allreduce(np.abs(t_laplace.x.array - t_exact).max(), op=MPI.MAX)
    assert diff < 0.05


# --------------------------------------------------------------------------- the LV rule
@pytest.mark.parametrize("space", [("Lagrange", 1), ("Quadrature", 2)])
def test_lv_rule_is_land_2015s_fibre_field(lv, space):
    """With Land's analytic t the rule is the paper's f = sin(a) e_u + cos(a) e_v, a(t) linear
    from alpha_endo to alpha_epi, at every point (not only at the surfaces)."""
    shape, geometry = lv
    ms = lv_rule(geometry, 60.0, -60.0, space=space, ellipsoid=shape)
    assert_orthonormal_right_handed(ms)
    f, s, _ = arrays(ms)
    x_mm = 10.0 * ms.f0.function_space.tabulate_dof_coordinates()
    t = ellipsoid_transmural(x_mm, shape)
    off_axis = np.hypot(x_mm[:, 0], x_mm[:, 1]) > 1e-6     # e_u, e_v undefined at the apex
    alpha = helix_angle_land(f, x_mm, shape, t)[off_axis]
    np.testing.assert_allclose(alpha, 60.0 - 120.0 * t[off_axis], atol=1e-9)
    e_u, e_v = land_directions(x_mm, shape, t)
    # the fibre lies in Land's tangent plane, and the sheet is its normal
    assert np.abs(np.sum(s * e_u, 1)[off_axis]).max(initial=0) < 1e-9
    assert np.abs(np.sum(s * e_v, 1)[off_axis]).max(initial=0) < 1e-9
    if space[0] == "Lagrange":   # surface nodes: exactly +60 at ENDO and -60 at EPI
        endo, epi = (t < 1e-9) & off_axis, (t > 1 - 1e-9) & off_axis
        assert geometry.mesh.comm.allreduce(int(endo.sum())) > 50
        assert geometry.mesh.comm.allreduce(int(epi.sum())) > 50
        np.testing.assert_allclose(helix_angle_land(f[endo], x_mm[endo], shape, t[endo]), 60.0,
                                   atol=1e-6)
        np.testing.assert_allclose(helix_angle_land(f[epi], x_mm[epi], shape, t[epi]), -60.0,
                                   atol=1e-6)


def test_lv_rule_problem_3_angles_are_longitudinal_at_the_surfaces(lv):
    """Land 2015 problem 3: +90 at the endocardium, -90 at the epicardium: f = +-e_u there,
    circumferential (e_v) at mid-wall."""
    shape, geometry = lv
    ms = lv_rule(geometry, 90.0, -90.0, ellipsoid=shape)
    f = arrays(ms)[0]
    x_mm = 10.0 * ms.f0.function_space.tabulate_dof_coordinates()
    t = ellipsoid_transmural(x_mm, shape)
    e_u, e_v = land_directions(x_mm, shape, t)
    off_axis = np.hypot(x_mm[:, 0], x_mm[:, 1]) > 1e-6
    surface = ((t < 1e-9) | (t > 1 - 1e-9)) & off_axis
    np.testing.assert_allclose(np.abs(np.sum(f * e_u, 1))[surface], 1.0, atol=1e-9)
    expected = np.abs(np.cos(np.deg2rad(90.0 - 180.0 * t)))[off_axis]
    np.testing.assert_allclose(np.abs(np.sum(f * e_v, 1))[off_axis], expected, atol=1e-9)


def test_lv_rule_with_laplace_t_matches_the_surfaces_angles(lv):
    """The general-mesh rule (Laplace t, frame from the L2-projected grad t): exactly
    alpha_endo/alpha_epi in its own frame at the surface nodes; against Land's exact frame the
    angle differs by the projected gradient's tilt, O(h): on this 3 mm mesh 0.18 deg (endo) and
    0.23 deg (epi) on average, a few degrees at worst nodes."""
    shape, geometry = lv
    ms = lv_rule(geometry, 60.0, -60.0)
    assert_orthonormal_right_handed(ms)
    f = arrays(ms)[0]
    x_mm = 10.0 * ms.f0.function_space.tabulate_dof_coordinates()
    t = ellipsoid_transmural(x_mm, shape)
    off_axis = np.hypot(x_mm[:, 0], x_mm[:, 1]) > 3.0
    comm = geometry.mesh.comm
    for mask, target in (((t < 1e-9) & off_axis, 60.0), ((t > 1 - 1e-9) & off_axis, -60.0)):
        dev = np.abs(helix_angle_land(f[mask], x_mm[mask], shape, t[mask]) - target)
        total, count = comm.allreduce(dev.sum()), comm.allreduce(len(dev))
        assert count > 50 and total / count < 1.0, (target, total / count)


def test_slab_rule_rotates_linearly_through_the_thickness(comm):
    box = dmesh.create_box(comm, [[0, 0, 0], [1.0, 0.5, 0.2]], [4, 2, 4],
                           dmesh.CellType.hexahedron)
    ms = slab_rule(box, alpha_endo=60.0, alpha_epi=-60.0)
    assert_orthonormal_right_handed(ms)
    f, s, _ = arrays(ms)
    z = ms.f0.function_space.tabulate_dof_coordinates()[:, 2]
    alpha = np.degrees(np.arctan2(f[:, 1], f[:, 0]))   # e_c = x, e_l = y, e_t = z
    np.testing.assert_allclose(alpha, 60.0 - 120.0 * z / 0.2, atol=1e-9)
    np.testing.assert_allclose(s, np.tile([0.0, 0.0, 1.0], (len(s), 1)), atol=ROUND)
    with pytest.raises(ValueError, match="orthogonal"):
        slab_rule(box, circumferential=(1.0, 0.0, 1.0))


def test_ldrb_agrees_with_the_helix_sign_convention(lv):
    """fenicsx-ldrb (0.1.18) with alpha +60/-60: the median helix angle at the ENDO / EPI
    nodes, measured in Land's frame, is the configured one (its spread, like the Laplace
    rule's, comes from the Laplace gradient's tilt: 5-95 % within about +-9 deg here)."""
    from emsolver.fibres.ldrb import ldrb_available, ldrb_fibres

    if not ldrb_available():   # not importorskip: importing ldrb first breaks adios4dolfinx
        pytest.skip("fenicsx-ldrb is optional (pip install fenicsx-ldrb==0.1.18)")

    shape, geometry = lv
    ms = ldrb_fibres(geometry, alpha_endo=60.0, alpha_epi=-60.0)
    assert_orthonormal_right_handed(ms)
    f, s, _ = arrays(ms)
    x_mm = 10.0 * ms.f0.function_space.tabulate_dof_coordinates()
    t = ellipsoid_transmural(x_mm, shape)
    off_axis = np.hypot(x_mm[:, 0], x_mm[:, 1]) > 3.0
    comm = geometry.mesh.comm
    for mask, target in (((t < 1e-9) & off_axis, 60.0), ((t > 1 - 1e-9) & off_axis, -60.0)):
        angles = np.concatenate(comm.allgather(helix_angle_land(f[mask], x_mm[mask], shape,
                                                                t[mask])))
        assert abs(np.median(angles) - target) < 1.5, (target, np.median(angles))
    # emsolver's sheet is the transmural direction: close to Land's surface normal
    e_u, e_v = land_directions(x_mm, shape, t)
    normal = np.cross(e_u, e_v)
    cos = np.concatenate(comm.allgather(np.abs(np.sum(s * normal, 1))[off_axis]))
    assert np.median(cos) > 0.98


# ------------------------------------------------------------------------------- files
def test_fibre_file_round_trip_and_mesh_mismatch(lv, tmp_shared):
    shape, geometry = lv
    ms = lv_rule(geometry, 60.0, -60.0, ellipsoid=shape)
    path = write_microstructure(tmp_shared / "fibres.bp", geometry.mesh, ms)
    again = lv_ellipsoid(shape, unit="cm")          # the same mesh, made anew
    read = read_microstructure(path, again.mesh)
    expected = lv_rule(again, 60.0, -60.0, ellipsoid=shape)
    for a, b in zip(arrays(read), arrays(expected)):
        np.testing.assert_allclose(a, b, atol=1e-12)
    other = lv_ellipsoid(LVEllipsoid(mesh_size=4.0), unit="cm")
    with pytest.raises(FibreFileError, match="its mesh is not this mesh"):
        read_microstructure(path, other.mesh)
    with pytest.raises(FibreFileError, match="no such file"):
        read_microstructure(tmp_shared / "missing.bp", again.mesh)
    quadrature = lv_rule(geometry, 60.0, -60.0, space=("Quadrature", 2), ellipsoid=shape)
    with pytest.raises(FibreFileError, match="continuous Lagrange"):
        write_microstructure(tmp_shared / "q.bp", geometry.mesh, quadrature)
