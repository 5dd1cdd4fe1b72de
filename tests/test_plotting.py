"""Snapshots (gathered, rank-independent, exact for a bilinear field) and the figures.

Figures are checked to be non-empty PNGs with more than one colour; their look was inspected by
eye when they were written (see the lead's report)."""
import numpy as np
import pytest
from dolfinx import fem, mesh
from mpi4py import MPI

from emsolver.outputs import plotting
from emsolver.outputs.iohelpers import CsvAppender, write_dof_npz
from emsolver.outputs.maps import ActivationMaps


def bilinear(x):
    return -85.0 + 60.0 * x[0] + 40.0 * x[1] * x[0]


def u_exact(x):
    return np.vstack([0.05 * x[0] * x[1], -0.03 * x[1] + 0.01 * x[0] * x[1]])


def _png_ok(path):
    import matplotlib.image as mpimg
    assert path.exists() and path.stat().st_size > 5000
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 200
    assert np.unique(img.reshape(-1, img.shape[2])[:, :3], axis=0).shape[0] > 50


def test_save_snapshot(tmp_shared, comm):
    """v on the electrical mesh, u on a coarser mechanics mesh (bilinear, so its transfer to the
    fine Q1 mesh is exact): node values must equal the analytic fields. Stored coordinates are
    rounded to 1e-12 cm and |grad v| <= 100 mV/cm, so v agrees to 1e-10 mV, u to 1e-12 cm."""
    fine = mesh.create_unit_square(comm, 12, 8, mesh.CellType.quadrilateral)
    coarse = mesh.create_unit_square(comm, 3, 2, mesh.CellType.quadrilateral)
    V = fem.functionspace(fine, ("Lagrange", 1))
    v = fem.Function(V)
    v.interpolate(bilinear)
    u = fem.Function(fem.functionspace(coarse, ("Lagrange", 1, (2,))))
    u.interpolate(u_exact)
    path = plotting.save_snapshot(tmp_shared / "snap.npz", V, v, u, t=12.5)
    comm.barrier()
    s = np.load(path)
    X = s["x"]
    assert X.shape == (13 * 9, 3) and s["cells"].shape == (12 * 8, 4)
    np.testing.assert_allclose(s["v"], bilinear(X.T), rtol=0, atol=1e-10)
    np.testing.assert_allclose(s["u"][:, :2], u_exact(X.T).T, rtol=0, atol=1e-12)
    assert float(s["t"]) == 12.5
    # VTK order goes round each quad: |shoelace area| = h_x h_y (a crossed 'bow-tie' order,
    # i.e. dolfinx's tensor order left as is, would give 0). The sign is the mesh's orientation.
    P = X[s["cells"]][:, :, :2]
    area = 0.5 * np.sum(P[:, :, 0] * np.roll(P[:, :, 1], -1, 1)
                        - np.roll(P[:, :, 0], -1, 1) * P[:, :, 1], axis=1)
    np.testing.assert_allclose(np.abs(area), 1 / 96, rtol=1e-10)
    if comm.rank == 0:
        snaps = [path]
        u2 = s["u"] * 3.0
        np.savez(tmp_shared / "snap2.npz", x=X, v=s["v"][::-1], u=u2, cells=s["cells"], t=40.0)
        snaps.append(tmp_shared / "snap2.npz")
        out = plotting.plot_deformed_snapshots(snaps, tmp_shared / "deformed.png", warp=2.0)
        _png_ok(out)


def test_save_snapshot_3d(tmp_shared, comm):
    """Hexahedra: u on the same mesh; VTK hex order checked through VTK's own cell volumes."""
    msh = mesh.create_box(comm, [[0, 0, 0], [1, 0.5, 0.25]], [4, 2, 2], mesh.CellType.hexahedron)
    V = fem.functionspace(msh, ("Lagrange", 1))
    v = fem.Function(V)
    v.interpolate(lambda x: -85.0 + 50.0 * x[0] * x[1] * x[2])
    u = fem.Function(fem.functionspace(msh, ("Lagrange", 1, (3,))))
    u.interpolate(lambda x: np.vstack([0.01 * x[1], 0.0 * x[0], -0.02 * x[0] * x[2]]))
    path = plotting.save_snapshot(tmp_shared / "snap3.npz", V, v, u)
    comm.barrier()
    s = np.load(path)
    X = s["x"]
    np.testing.assert_allclose(s["v"], -85.0 + 50.0 * X[:, 0] * X[:, 1] * X[:, 2], atol=1e-10)
    np.testing.assert_allclose(s["u"][:, 2], -0.02 * X[:, 0] * X[:, 2], atol=1e-12)
    if comm.rank == 0:
        import pyvista as pv
        grid = pv.UnstructuredGrid({pv.CellType.HEXAHEDRON: s["cells"]}, X)
        vol = grid.compute_cell_sizes(length=False, area=False)["Volume"]
        np.testing.assert_allclose(np.abs(vol), 0.25 * 0.25 * 0.125, rtol=1e-10)


def _fake_run(path, scale):
    t = np.linspace(0.0, 400.0, 101)
    cols = ["t"] + [f"{p}.{f}" for p in ("M1", "M2") for f, _ in plotting.TRACE_FIELDS]
    with CsvAppender(path, cols, MPI.COMM_SELF) as app:
        for tk in t:
            ap = -85 + 110 * np.exp(-((tk - 150) / (120 * scale)) ** 8) * (tk > 10)
            row = [tk]
            for shift in (0.0, 15.0):
                s = tk - shift
                lam = 1 - 0.03 * scale * np.sin(np.pi * np.clip(s, 0, 400) / 400)
                row += [ap, 1e-4 + 5e-4 * np.exp(-((s - 80) / 60) ** 2),
                        30 * scale * np.exp(-((s - 150) / 80) ** 2), lam,
                        -0.03 * scale * np.pi / 400 * np.cos(np.pi * np.clip(s, 0, 400) / 400)]
            app.append(row)


@pytest.mark.serial
def test_probe_and_ecg_figures(tmp_path):
    paths = [tmp_path / f"run{k}.csv" for k in range(3)]
    for p, sc in zip(paths, (1.0, 0.9, 0.8)):
        _fake_run(p, sc)
    out = plotting.plot_probe_traces(paths, ["S2", "S3", "S4"], tmp_path / "traces.png",
                                     title="test traces")
    _png_ok(out)
    with CsvAppender(tmp_path / "ecg.csv", ["t", "above", "side"], MPI.COMM_SELF) as app:
        for tk in np.linspace(0, 400, 201):
            app.append([tk, np.exp(-((tk - 30) / 8) ** 2) - 0.3 * np.exp(-((tk - 300) / 40) ** 2),
                        0.5 * np.sin(tk / 40)])
    _png_ok(plotting.plot_ecg([tmp_path / "ecg.csv"], ["S3"], tmp_path / "ecg.png"))
    with pytest.raises(ValueError, match="labels"):
        plotting.plot_probe_traces(paths, ["a"], tmp_path / "bad.png")


@pytest.mark.serial   # rank 0 draws from files; the maps' writing on 2 ranks: test_maps
def test_map_figures(tmp_shared, comm):
    msh = mesh.create_unit_square(comm, 20, 20, mesh.CellType.quadrilateral)
    V = fem.functionspace(msh, ("Lagrange", 1))
    n = V.dofmap.index_map.size_local
    x = V.tabulate_dof_coordinates()[:n]
    m = ActivationMaps(n, -85.0)
    # A circular wave from the corner (0, 0), 0.05 cm/ms; APD shortened in the ischemic square.
    r = np.hypot(x[:, 0], x[:, 1])
    isch = (np.abs(x[:, 0] - 0.2) < 0.06) & (np.abs(x[:, 1] - 0.2) < 0.06)
    m.at[:] = r / 0.05
    m.rt[:] = m.at + np.where(isch, 220.0, 280.0) + 10 * x[:, 1]
    m.rt[x[:, 0] > 0.95] = np.nan                   # not repolarised there: blank
    path = m.write(tmp_shared / "maps.npz", V)
    ko = write_dof_npz(tmp_shared / "ko.npz", V, ko=np.where(isch, 20.0, 5.4))
    comm.barrier()
    if comm.rank == 0:
        _png_ok(plotting.plot_activation_maps(path, tmp_shared / "maps.png", title="S3"))
        d = np.load(ko)
        _png_ok(plotting.plot_field_map(d["x"], d["ko"], tmp_shared / "ko.png",
                                        title=r"$[K^+]_o$", label="mM", cmap="magma"))
