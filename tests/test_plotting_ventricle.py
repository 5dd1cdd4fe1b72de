"""Surface maps and the deformed-ventricle picture of 3-D runs (emsolver/outputs/plotting_ventricle.py)
from the run-folder npz files, on a small tetrahedral box written by the same functions a run
uses (plotting.save_snapshot, iohelpers.write_dof_npz)."""
import numpy as np
import pytest
from dolfinx import fem, mesh
from mpi4py import MPI

from emsolver.outputs.iohelpers import write_dof_npz
from emsolver.outputs.plotting import save_snapshot
from emsolver.outputs.plotting_ventricle import plot_deformed_ventricle, plot_surface_maps


@pytest.fixture(scope="module")
def run_files(tmp_path_factory):
    comm = MPI.COMM_WORLD
    folder = tmp_path_factory.mktemp("surf") if comm.rank == 0 else None
    folder = comm.bcast(str(folder) if folder else None)
    msh = mesh.create_box(comm, [[0, 0, 0], [1, 0.5, 0.5]], [6, 3, 3], mesh.CellType.tetrahedron)
    V = fem.functionspace(msh, ("Lagrange", 1))
    W = fem.functionspace(msh, ("Lagrange", 1, (3,)))
    v, u = fem.Function(V), fem.Function(W)
    v.interpolate(lambda x: -85 + 120 * (x[0] < 0.5))
    u.interpolate(lambda x: np.vstack([0.1 * x[0], 0 * x[1], -0.05 * x[2]]))
    save_snapshot(f"{folder}/mesh.npz", V, v)
    save_snapshot(f"{folder}/t0010.00.npz", V, v, u, t=10.0)
    n = V.dofmap.index_map.size_local
    x = V.tabulate_dof_coordinates()[:n]
    at = 20 * x[:, 0]
    write_dof_npz(f"{folder}/maps.npz", V, comm, at=at, rt=at + 250, apd=np.full(n, 250.0))
    return folder


@pytest.mark.serial   # rank 0 draws from files; the fixture writes them on 2 ranks (tests below)
def test_surface_maps_and_deformed_picture(run_files):
    if MPI.COMM_WORLD.rank != 0:
        return
    from pathlib import Path
    folder = Path(run_files)
    maps = plot_surface_maps(folder / "mesh.npz", folder / "maps.npz", folder / "maps.png")
    snap = plot_deformed_ventricle([folder / "t0010.00.npz"], folder / "def.png", warp=2.0)
    import matplotlib.image
    for png in (maps, snap):
        rgb = matplotlib.image.imread(png)[..., :3].reshape(-1, 3)
        # drawn: a colour map's many shades, not a blank window
        assert len(np.unique(np.round(rgb * 255), axis=0)) > 100


def test_maps_on_other_nodes_are_refused(run_files, tmp_path):
    if MPI.COMM_WORLD.rank != 0:
        return
    np.savez(tmp_path / "other.npz", x=np.zeros((3, 3)), at=np.zeros(3))
    with pytest.raises(ValueError, match="not on the same nodes"):
        plot_surface_maps(f"{run_files}/mesh.npz", tmp_path / "other.npz", tmp_path / "x.png")


def test_each_map_row_shows_its_own_field(run_files):
    """The rows share one surface; each must draw its own field, not the last one added. AT
    (20 x: 0..20 ms) spans the colour map, so its row has the map's blue end; APD is 250
    everywhere, which drawn with AT's limits would be all dark red."""
    if MPI.COMM_WORLD.rank != 0:
        return
    from pathlib import Path

    import matplotlib.image
    folder = Path(run_files)
    png = plot_surface_maps(folder / "mesh.npz", folder / "maps.npz", folder / "rows.png",
                            keys=("at", "apd"))
    rgb = matplotlib.image.imread(png)[..., :3]
    top = rgb[: int(0.35 * rgb.shape[0])].reshape(-1, 3)   # the AT row above its colour bar
    jet_blue = (top[:, 2] > 0.6) & (top[:, 0] < 0.3) & (top[:, 1] < 0.5)
    assert jet_blue.sum() > 100
