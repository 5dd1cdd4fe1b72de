"""Ventricles from the config (issue 16, items 1-4 and 8): the [geometry] and [fibres] sections
reach the builder; every bad input -- a missing or unreadable mesh file, an absent marker, a
fibre file on another mesh, a probe outside the ventricle, a pressure table not increasing in
time -- ends with one message naming it (exit 2) before any step; the cavity volume and the
pressure are written each mechanics step."""
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO
from mpi4py import MPI

from emsolver.app import build
from emsolver.app.loading import load_config
from emsolver.errors import ConfigError
from emsolver.geometry.kinds import geometry_of
from emsolver.geometry.lv_ellipsoid import LVEllipsoid

COARSE = ["geometry.kind=lv_ellipsoid", "geometry.mesh_size=5.0"]   # 5 mm: a few hundred cells


def emsolver(*args):
    return subprocess.run([sys.executable, "-m", "emsolver", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=120)


def one_message(r, text):
    assert r.returncode == 2, r.stderr
    assert text in r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_box_stays_the_default_and_every_demo_case_loads():
    cfg = load_config(None)
    assert cfg.geometry.kind == "box" and cfg.fibres.kind == "constant" and geometry_of(cfg).dim == 2
    for case in sorted((REPO / "demos" / "cases").glob("*.toml")):
        load_config(case)


def test_lv_defaults_are_land_2015():
    cfg = load_config(None, ["geometry.kind=lv_ellipsoid"])
    g = cfg.geometry
    assert (g.r_short_endo, g.r_long_endo, g.r_short_epi, g.r_long_epi, g.z_base) == \
        (7.0, 17.0, 10.0, 20.0, 5.0)
    assert geometry_of(cfg).dim == 3 and cfg.tissue.refinement == 1
    assert [(bc.type, bc.where) for bc in cfg.mechanics.bcs] == [("fixed", "BASE")]
    assert geometry_of(cfg).bounds() == ((-1.0, -1.0, -2.0), (1.0, 1.0, 0.5))      # cm


@pytest.mark.parametrize("overrides, message", [
    (['probes=[{name="P", x=[0.0, 0.0, 1.0]}]'], "probes[0] (P): point (0.0, 0.0, 1.0) lies "
                                                  "outside the tissue (bounding box"),
    (['regions=[{shape="ball", center=[2.0, 0.0, 0.0], radius=0.1, Ko=8.0}]'], "regions[0]"),
    (['mechanics.bcs=[{type="fixed", where="TOP"}]'], "no such boundary marker (the geometry "
                                                      "has BASE, ENDO, EPI)"),
    (['mechanics.loads=[{where="ENDO", curve="table", table=[[0.0, 0.0], [5.0, 1.0], '
      '[5.0, 2.0]]}]'], "mechanics.loads[0].table: times must increase strictly"),
    (['mechanics.bcs=[{type="robin", where="EPI"}]'], "robin spring needs stiffness"),
    (["fibres.kind=slab"], "needs a 3-D box"),
    (["geometry.kind=file", "geometry.path=no/such/mesh.xdmf",
      'stimuli=[{lower=[0.0, 0.0, 0.0], upper=[0.1, 0.1, 0.1]}]'], "geometry.path = "
                                                                  "'no/such/mesh.xdmf': no such"),
    (["fibres.kind=file", "fibres.path=no/such/fibres.bp"], "fibres.path"),
])
def test_bad_ventricle_config_is_one_message(overrides, message):
    with pytest.raises(ConfigError) as e:
        load_config(None, COARSE + overrides)
    assert message in str(e.value)


def test_lv_rule_on_a_box_is_refused():
    with pytest.raises(ConfigError, match="needs a ventricle"):
        load_config(None, ["fibres.kind=lv_rule"])


def _write_lv_files(folder, mesh_size):
    """An LV mesh with markers (XDMF) and its lv_rule fibres (a fibre checkpoint, P1)."""
    from dolfinx.io import XDMFFile

    from emsolver.fibres.fibre_file import write_microstructure
    from emsolver.fibres.rule_based import lv_rule
    from emsolver.geometry.lv_ellipsoid import lv_ellipsoid
    comm = MPI.COMM_WORLD
    shape = LVEllipsoid(mesh_size=mesh_size)
    geo = lv_ellipsoid(shape, comm=comm)
    geo.mesh.name = "mesh"           # the grid name read_mesh_file looks for
    geo.mesh.topology.create_connectivity(2, 3)
    with XDMFFile(comm, str(folder / "lv.xdmf"), "w") as f:
        f.write_mesh(geo.mesh)
        f.write_meshtags(geo.facet_tags, geo.mesh.geometry)
    write_microstructure(folder / "fibres.bp", geo.mesh, lv_rule(geo, ellipsoid=shape))
    return geo


def test_a_mesh_file_with_fibres_builds_and_bad_ones_are_named(tmp_shared):
    comm = MPI.COMM_WORLD
    _write_lv_files(tmp_shared, 5.0)
    other = tmp_shared / "other"
    if comm.rank == 0:
        other.mkdir()
    comm.barrier()
    _write_lv_files(other, 6.0)
    base = ["geometry.kind=file", f"geometry.path={tmp_shared / 'lv.xdmf'}", "geometry.unit=cm",
            'geometry.markers=[{name="BASE", value=1}, {name="ENDO", value=2}, '
            '{name="EPI", value=3}]', 'stimuli=[{lower=[-0.2, -0.2, -2.0], upper=[0.2, 0.2, -1.6]}]',
            "fibres.kind=file", f"fibres.path={tmp_shared / 'fibres.bp'}"]
    tissue = build.build_tissue(load_config(None, base))
    assert tissue.mechanics.markers == {"BASE": 1, "ENDO": 2, "EPI": 3}
    f0 = tissue.fibres_e.f0.x.array.reshape(-1, 3)          # on the refined mesh
    np.testing.assert_allclose(np.linalg.norm(f0, axis=1), 1.0, atol=1e-12)
    cells = [g.mesh.topology.index_map(3).size_global for g in (tissue.mechanics,
                                                                 tissue.electrics)]
    assert cells[1] == 8 * cells[0]
    # a fibre file written on another mesh, a marker value absent from the file
    with pytest.raises(ConfigError, match="its mesh is not this mesh"):
        build.build_tissue(load_config(None, base + [f"fibres.path={other / 'fibres.bp'}"]))
    with pytest.raises(ConfigError, match="marker 'ENDO' = 7 is not a facet tag value"):
        build.build_tissue(load_config(None, base + [
            'geometry.markers=[{name="BASE", value=1}, {name="ENDO", value=7}, '
            '{name="EPI", value=3}]']))


@pytest.mark.serial
def test_unreadable_mesh_file_exits_2_before_compute(tmp_path):
    bad = tmp_path / "lv.msh"
    bad.write_text("this is not a gmsh file\n")
    r = emsolver("run", "--set", "geometry.kind=file", "--set", f"geometry.path={bad}",
                 "--set", 'stimuli=[{lower=[0.0, 0.0, 0.0], upper=[0.1, 0.1, 0.1]}]',
                 "--output", str(tmp_path / "out"))
    one_message(r, f"mesh file {bad}: cannot read it as a gmsh mesh")
    r = emsolver("run", "--set", "geometry.kind=lv_ellipsoid",
                 "--set", 'probes=[{name="P", x=[0.0, 0.0, 3.0]}]')
    one_message(r, "probes[0] (P)")


@pytest.mark.serial   # LV runs writing pv.csv on 2 ranks: test_circulation, test_ventricle_restart
def test_pressure_and_volume_every_mechanics_step(tmp_shared):
    """A passive LV with Land's fibre rule inflated by a table (mechanics every 2 steps, i.e.
    solved for t = 0.1, 0.3, ...): pv.csv holds p(t) interpolated from the table and V rising
    from the undeformed cavity. That one is the faceted (inscribed) cavity, below the analytic
    truncated ellipsoid by O(h^2): 9.5 % at this 5 mm mesh (3.2 % at 3 mm)."""
    from emsolver.app.run import run_case
    from emsolver.outputs.iohelpers import read_csv
    cfg = load_config(None, COARSE + [
        "fibres.kind=lv_rule", "case.t_end=1.0", "case.dt=0.1", "case.mechanics_every=2", "cell.prepace_beats=0",
        "output.plots=false", "output.vtx_interval=0", "output.snapshots=[]",
        'mechanics.loads=[{where="ENDO", curve="table", table=[[0.0, 0.0], [0.6, 1.2], '
        '[2.0, 1.2]]}]'])
    run_case(cfg, tmp_shared, progress=False)
    if MPI.COMM_WORLD.rank != 0:
        return
    pv = read_csv(tmp_shared / "pv.csv")
    np.testing.assert_allclose(pv["t"], [0.0, 0.1, 0.3, 0.5, 0.7, 0.9], atol=1e-12)
    np.testing.assert_allclose(pv["p_kPa"], [0.0, 0.2, 0.6, 1.0, 1.2, 1.2], atol=1e-12)
    exact = LVEllipsoid().cavity_volume() * 1e-3                        # mm^3 -> mL
    assert 0.88 * exact < pv["V_mL"][0] < exact
    assert np.all(np.diff(pv["V_mL"][:5]) > 0)                          # inflates with p
    assert pv["V_mL"][5] == pytest.approx(pv["V_mL"][4], rel=1e-8)    # quasi-static: p held


def test_marker_bcs_from_the_config():
    """[[mechanics.bcs]] on LV markers: a roller along the flat base's normal is the z
    component; a curved part has no single normal (refused); a robin spring with a dashpot
    acts over the time between mechanics solves."""
    from emsolver.mechanics.solver import Roller, Spring
    cfg = load_config(None, COARSE + [
        "case.dt=0.05", "case.mechanics_every=2",
        'mechanics.bcs=[{type="roller", where="BASE", normal=true}, '
        '{type="robin", where="EPI", normal=true, stiffness=5.0, dashpot=0.5}]'])
    tissue = build.build_tissue(cfg)
    roller, spring = build.build_boundary_conditions(cfg, tissue.mechanics)
    assert isinstance(roller, Roller) and roller.component == 2
    assert isinstance(spring, Spring) and spring.direction == "normal"
    assert (spring.stiffness, spring.dashpot, spring.dt) == (5.0, 0.5, pytest.approx(0.1))
    np.testing.assert_array_equal(spring.where, tissue.mechanics.facet_tags.find(3))
    curved = load_config(None, COARSE + ['mechanics.bcs=[{type="roller", where="EPI", '
                                         'normal=true}]'])
    with pytest.raises(ConfigError, match="roller normal on 'EPI': the part is curved"):
        build.build_boundary_conditions(curved, tissue.mechanics)


@pytest.mark.serial   # quadrature fibres are cell-local; LDRB on 2 ranks: test_fibres, test_curved_*
def test_ldrb_fibres_run_at_the_quadrature_points(tmp_shared):
    """LDRB's P1 fields are taken to the forms' quadrature points, orthonormal there: on this
    one-cell-thick wall their P1 interpolant is far from unit length, and Newton failed at the
    first step before."""
    from emsolver.app.run import run_case
    from emsolver.fibres.ldrb import ldrb_available
    if not ldrb_available():
        pytest.skip("fenicsx-ldrb is not installed")
    cfg = load_config(None, COARSE + [
        "fibres.kind=ldrb", "case.t_end=0.2", "case.dt=0.1", "cell.prepace_beats=0",
        "output.plots=false", "output.vtx_interval=0", "output.snapshots=[]",
        'mechanics.loads=[{where="ENDO", value=0.5}]'])
    tissue = build.build_tissue(cfg)
    for ms in (tissue.fibres_m, tissue.fibres_e):
        f, s = (g.x.array.reshape(-1, 3) for g in (ms.f0, ms.s0))
        assert ms.f0.function_space.ufl_element().sub_elements[0].family_name == "quadrature"
        np.testing.assert_allclose(np.linalg.norm(f, axis=1), 1.0, atol=1e-12)
        np.testing.assert_allclose(np.sum(f * s, axis=1), 0.0, atol=1e-12)
    assert run_case(cfg, tmp_shared, progress=False)["status"] == "finished"
