"""Curved (second-order) LV geometry, geometry.order = 2 (issue 25 item 3).

References: the smooth truncated ellipsoid's volumes (closed form, checked here against the
half ellipsoid's 2/3 pi a^2 c); the ellipsoids' equations, which every boundary node (vertices
and edge nodes) must satisfy to gmsh's CAD projection accuracy; the base plane. The volume
margins are those measured by benchmarks/bench_curved_geometry.py (benchmarks/RESULTS.md,
Curved LV geometry): at 4 mm the straight mesh's cavity is 136 mm^3 (5.4 %) and its wall 34 mm^3
(1.0 %) short, the curved one's 1.4 and 0.7 mm^3. Runs on 1 and 2 ranks.
"""
import math

import numpy as np
import pytest
import ufl
from dolfinx import fem
from mpi4py import MPI

from emsolver.app import build
from emsolver.app.loading import load_config
from emsolver.coupling.transfer import Transfer
from emsolver.errors import ConfigError
from emsolver.geometry.curved import geometry_order, jacobian_determinant_range, plane_deviation
from emsolver.geometry.lv_ellipsoid import (MARKERS, LVEllipsoid, lv_ellipsoid, lv_ellipsoid_meshes,
                                            write_msh)
from emsolver.geometry.refine import refine_uniformly
from emsolver.mechanics import lv_benchmark as lvb
from emsolver.mechanics.cavity import CavityVolume

COMM = MPI.COMM_WORLD
SIZE = 4.0          # mm: 638 tetrahedra, 1310 P2 nodes
CAD_TOL = 1e-6      # relative: gmsh projects boundary nodes onto the OCC surfaces
LV = ["geometry.kind=lv_ellipsoid", "geometry.mesh_size=6.0"]


@pytest.fixture(scope="module")
def lv():
    """{order: Geometry} of the 4 mm ellipsoid in mm."""
    return {order: lv_ellipsoid(LVEllipsoid(mesh_size=SIZE, order=order), unit="mm", comm=COMM)
            for order in (1, 2)}


def volumes(g, comm=COMM):
    """(cavity by CavityVolume at u = 0, wall = int 1 dx) of a Geometry."""
    msh = g.mesh
    u = fem.Function(fem.functionspace(msh, ("Lagrange", 2, (3,))))
    dx = ufl.dx(domain=msh, metadata={"quadrature_degree": 4})
    wall = comm.allreduce(fem.assemble_scalar(fem.form(fem.Constant(msh, 1.0) * dx)), MPI.SUM)
    return CavityVolume(g, u)(), wall


def test_smooth_volumes_are_the_closed_form():
    """Cut at the equator (z_base = 0) both ellipsoids are halves: 2/3 pi a^2 c each."""
    half = LVEllipsoid(z_base=0.0)
    assert half.cavity_volume() == pytest.approx(2 / 3 * math.pi * 7 ** 2 * 17, rel=1e-14)
    assert half.wall_volume() == pytest.approx(2 / 3 * math.pi * (10 ** 2 * 20 - 7 ** 2 * 17),
                                               rel=1e-14)
    land = LVEllipsoid()
    assert land.cavity_volume() == pytest.approx(2492.127, abs=1e-3)   # RESULTS.md: 2492.1


def test_curved_mesh_markers_nodes_on_the_ellipsoids_base_flat_no_inverted_cell(lv):
    g, shape = lv[2], LVEllipsoid()
    assert geometry_order(g.mesh) == 2 and geometry_order(lv[1].mesh) == 1
    assert g.markers == MARKERS
    assert g.mesh.topology.index_map(3).size_global == lv[1].mesh.topology.index_map(3).size_global
    from dolfinx.cpp.mesh import entities_to_geometry
    g.mesh.topology.create_connectivity(2, 3)
    for name, (rs, rl) in (("ENDO", (shape.r_short_endo, shape.r_long_endo)),
                           ("EPI", (shape.r_short_epi, shape.r_long_epi)),
                           ("BASE", (None, None))):
        facets = g.facet_tags.find(g.marker(name))
        assert COMM.allreduce(facets.size, MPI.SUM) > 0, name
        if facets.size == 0:      # entities_to_geometry dies (SIGFPE) on an empty list
            continue
        nodes = entities_to_geometry(g.mesh._cpp_object, 2, facets, False)
        assert nodes.shape[1:] == (6,)                  # second-order triangles
        x = g.mesh.geometry.x[nodes.ravel()]
        if rs is None:
            assert np.abs(x[:, 2] - shape.z_base).max(initial=0) < CAD_TOL * shape.z_base
            continue
        level = (x[:, 0] ** 2 + x[:, 1] ** 2) / rs ** 2 + x[:, 2] ** 2 / rl ** 2
        assert np.abs(level - 1).max(initial=0) < CAD_TOL, name
    assert plane_deviation(g) < 1e-12 * shape.z_base
    lo, hi = jacobian_determinant_range(g.mesh)
    assert lo > 0 and hi > lo


def test_curved_volumes_are_the_smooth_shapes_to_far_less_than_the_straight(lv):
    shape = LVEllipsoid()
    (cav1, wall1), (cav2, wall2) = volumes(lv[1]), volumes(lv[2])
    e1 = np.array([cav1 - shape.cavity_volume(), wall1 - shape.wall_volume()])
    e2 = np.array([cav2 - shape.cavity_volume(), wall2 - shape.wall_volume()])
    assert np.all(e1 < 0)                             # chords cut the convex surfaces
    # measured at 4 mm: straight -136 / -34 mm^3, curved -1.4 / +0.7 mm^3 (95x, 50x closer)
    assert np.all(np.abs(e2) < np.abs(e1) / 20), (e1, e2)
    assert abs(e2[0]) < 1e-3 * shape.cavity_volume() and abs(e2[1]) < 5e-4 * shape.wall_volume()


def test_base_closure_is_exact_for_a_curved_endocardium(lv):
    """ENDO's rim lies in the base plane (its edge nodes on the plane's circle), so the
    closed-surface volume does not depend on which point of the plane closes it."""
    from emsolver_forms.boundary import cavity_volume
    g = lv[2]
    u = fem.Function(fem.functionspace(g.mesh, ("Lagrange", 2, (3,))))
    ds = ufl.Measure("ds", domain=g.mesh, subdomain_data=g.facet_tags,
                     metadata={"quadrature_degree": 4})

    def V(x0):
        return COMM.allreduce(fem.assemble_scalar(fem.form(
            cavity_volume(u, ds(g.marker("ENDO")), x0))), MPI.SUM)
    v0 = V((0.0, 0.0, 5.0))
    assert V((3.0, -2.0, 5.0)) == pytest.approx(v0, rel=1e-12)
    assert abs(V((0.0, 0.0, 6.0)) - v0) > 1.0       # off the plane it is not closed


@pytest.mark.skipif(COMM.size == 1, reason="compares this run's ranks with one rank")
def test_two_ranks_give_the_volumes_of_one():
    shape = LVEllipsoid(mesh_size=6.0, order=2)
    here = volumes(lv_ellipsoid(shape, unit="mm", comm=COMM))
    alone = volumes(lv_ellipsoid(shape, unit="mm", comm=MPI.COMM_SELF), comm=MPI.COMM_SELF)
    np.testing.assert_allclose(here, alone, rtol=1e-12)


def test_electrical_mesh_is_straight_through_the_curved_nodes():
    """gmsh refines the curved mesh into 8 straight cells per cell with the ten nodes as
    vertices: the coordinate field x (exactly P2 on an isoparametric mesh) transfers to the
    electrical vertices exactly, and back; the markers keep their areas' order."""
    mech, elec = lv_ellipsoid_meshes(LVEllipsoid(mesh_size=6.0, order=2), unit="cm", comm=COMM,
                                     refinement=1)
    assert geometry_order(elec.mesh) == 1 and elec.markers == mech.markers
    cells = [g.mesh.topology.index_map(3).size_global for g in (mech, elec)]
    assert cells[1] == 8 * cells[0]
    assert (elec.mesh.geometry.index_map().size_global
            == mech.mesh.geometry.index_map().size_global)
    assert plane_deviation(elec) < 1e-12
    V2 = fem.functionspace(mech.mesh, ("Lagrange", 2, (3,)))
    Ve = fem.functionspace(elec.mesh, ("Lagrange", 1, (3,)))
    Vm = fem.functionspace(mech.mesh, ("Lagrange", 1, (3,)))
    x2, xe, xm = fem.Function(V2), fem.Function(Ve), fem.Function(Vm)
    x2.interpolate(lambda x: x)
    Transfer(Ve, V2)(x2, xe)
    n = Ve.dofmap.index_map.size_local
    np.testing.assert_allclose(xe.x.array.reshape(-1, 3)[:n],
                               Ve.tabulate_dof_coordinates()[:n], atol=1e-12)
    xe.interpolate(lambda x: x)
    Transfer(Vm, Ve)(xe, xm)
    n = Vm.dofmap.index_map.size_local
    np.testing.assert_allclose(xm.x.array.reshape(-1, 3)[:n],
                               Vm.tabulate_dof_coordinates()[:n], atol=1e-12)


@pytest.mark.serial   # a check of the numbers; 2 ranks: the volumes and the coupled run below
def test_small_inflation_of_a_curved_mesh_is_its_linearised_one():
    """Problem 2 at 0.02 and 0.04 kPa on the curved mesh (Taylor-Hood): the nonlinear volume
    change tends to the linear one on the same mesh with an error first order in p, as on the
    straight mesh (tests/test_lv_mechanics.py): the tangent of the curved discrete problem."""
    from test_lv_mechanics import linear_volume_change
    case = lvb.make_case(lvb.PROBLEM_2, 6.0, comm=COMM, order=2)
    compliance = linear_volume_change(case, 1.0)
    ratios = []
    for load in (0.02, 0.04):
        res = lvb.solve(lvb.PROBLEM_2.scaled(load / lvb.PROBLEM_2.pressure), case=case,
                        load_steps=1)
        assert res.order == 2 and res.min_det_F > 0
        ratios.append((res.volume - res.volume0) / (compliance * load))
    dev = np.array(ratios) - 1.0
    assert 1e-4 < abs(dev[0]) < 0.05, ratios
    assert dev[1] / dev[0] == pytest.approx(2.0, abs=0.05), ratios


def test_a_curved_msh_file_builds_with_its_electrical_mesh(tmp_shared):
    path = tmp_shared / "lv_curved.msh"
    write_msh(LVEllipsoid(mesh_size=6.0, order=2), path, comm=COMM)
    base = ["geometry.kind=file", f"geometry.path={path}", "geometry.unit=mm",
            'stimuli=[{lower=[-0.2, -0.2, -2.0], upper=[0.2, 0.2, -1.6]}]']
    tissue = build.build_tissue(load_config(None, base + ["geometry.order=2"]))
    assert geometry_order(tissue.mechanics.mesh) == 2
    assert geometry_order(tissue.electrics.mesh) == 1
    assert {"BASE", "ENDO", "EPI"} <= set(tissue.mechanics.markers)
    cells = [g.mesh.topology.index_map(3).size_global for g in (tissue.mechanics,
                                                                 tissue.electrics)]
    assert cells[1] == 8 * cells[0]
    with pytest.raises(ConfigError, match="its cells are of order 2, but geometry.order = 1"):
        build.build_tissue(load_config(None, base))


@pytest.mark.parametrize("overrides, message", [
    (["geometry.order=3"], "geometry.order = 3: must be one of [1, 2]"),
    (["geometry.order=2", "mechanics.element=p1"], "needs a displacement of degree >= 2"),
    (["geometry.kind=box", "geometry.order=2"], "the box has flat sides"),
    (["geometry.kind=file", "geometry.path=lv.xdmf", "geometry.order=2",
      'stimuli=[{lower=[0.0, 0.0, 0.0], upper=[0.1, 0.1, 0.1]}]'], "must be a gmsh .msh"),
])
def test_bad_curved_config_is_one_message(overrides, message):
    with pytest.raises(ConfigError) as e:
        load_config(None, LV + overrides)
    assert message in str(e.value)


def test_bad_curved_calls_are_refused():
    with pytest.raises(ValueError, match="order must be 1 .* or 2"):
        LVEllipsoid(order=3)
    with pytest.raises(ValueError, match="displacement degree must be >= the geometry degree"):
        lvb.make_case(lvb.PROBLEM_2, 6.0, degree=1, order=2)
    curved = lv_ellipsoid(LVEllipsoid(mesh_size=6.0, order=2), comm=COMM)
    with pytest.raises(ValueError, match="first-order"):    # dolfinx would abort the process
        refine_uniformly(curved, 1)
    from emsolver.mechanics.solver import MechanicsSolver
    from emsolver_forms.materials import CardiacMaterial
    with pytest.raises(ValueError, match="lower degree than a curved mesh"):
        MechanicsSolver(curved.mesh, CardiacMaterial(), fibre=(1.0, 0.0, 0.0), degree=1)
    with pytest.raises(ValueError, match="refinement must be an integer >= 1"):
        lv_ellipsoid_meshes(LVEllipsoid(mesh_size=6.0, order=2), comm=COMM, refinement=0)


@pytest.mark.serial
def test_order_3_exits_2_before_compute(tmp_path):
    from test_ventricle_config import emsolver, one_message
    r = emsolver("run", "--set", "geometry.kind=lv_ellipsoid", "--set", "geometry.order=3",
                 "--output", str(tmp_path / "out"))
    one_message(r, "geometry.order = 3: must be one of [1, 2]")


def _short_run(*overrides):
    return load_config(None, LV + [
        "geometry.order=2", "case.t_end=0.2", "case.dt=0.1", "cell.prepace_beats=0",
        "output.plots=false", "output.vtx_interval=0", "output.snapshots=[]",
        'mechanics.loads=[{where="ENDO", value=0.5}]', *overrides])


@pytest.mark.parametrize("kind", ["lv_rule", "ldrb"])
def test_fibres_on_a_curved_mesh_are_orthonormal_frames(kind):
    """lv_rule (at the quadrature points of each mesh) and LDRB (fenicsx-ldrb's Laplace
    problems on the curved mesh, P1 fields there, interpolated to the electrical mesh) give
    orthonormal frames at the quadrature points of both meshes."""
    from emsolver.fibres.ldrb import ldrb_available
    if kind == "ldrb" and not ldrb_available():
        pytest.skip("fenicsx-ldrb is not installed")
    tissue = build.build_tissue(_short_run(f"fibres.kind={kind}"))
    assert geometry_order(tissue.mechanics.mesh) == 2
    for ms in (tissue.fibres_m, tissue.fibres_e):
        f, s = (g.x.array.reshape(-1, 3) for g in (ms.f0, ms.s0))
        np.testing.assert_allclose(np.linalg.norm(f, axis=1), 1.0, atol=1e-12)
        np.testing.assert_allclose(np.sum(f * s, axis=1), 0.0, atol=1e-12)


def test_a_short_coupled_run_on_a_curved_mesh(tmp_shared):
    """Two coupled steps: ventricular coordinates, the endocardial stimulus, the transfers,
    the cavity volume and the circulation on the curved mesh (the beat: RESULTS.md)."""
    from emsolver.app.run import run_case
    cfg = _short_run("fibres.kind=lv_rule")
    assert run_case(cfg, tmp_shared, progress=False)["status"] == "finished"


def test_an_inverted_curved_cell_is_a_config_error():
    """A P2 tetrahedron whose edge node is pushed through the opposite face folds (det J < 0
    inside): check_not_inverted names the mesh. The ellipsoid's own meshes pass (above)."""
    import basix.ufl
    from dolfinx import mesh as dmesh

    from emsolver.geometry.curved import check_not_inverted
    x = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1],       # basix P2 node order:
                  [0, 0.5, 0.5], [0.5, 0, 0.5], [0.5, 0.5, 0],      # vertices, then edges
                  [0, 0, 0.5], [0, 0.5, 0], [0.5, 0, 0]], dtype=float)
    element = basix.ufl.element("Lagrange", "tetrahedron", 2, shape=(3,))
    cells = np.arange(10, dtype=np.int64).reshape(1, 10)
    good = dmesh.create_mesh(MPI.COMM_SELF, cells, x, element)
    check_not_inverted(good, "good")
    x[9] = [1.2, 0.4, 0.4]        # the node of edge (0, 1) far beyond the face (1, 2, 3)
    bad = dmesh.create_mesh(MPI.COMM_SELF, cells, x, element)
    with pytest.raises(ConfigError, match="bad: a cell of the order-2 mesh is inverted"):
        check_not_inverted(bad, "bad")
