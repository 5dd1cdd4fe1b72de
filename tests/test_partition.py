"""The reproducible cell partition (emsolver/geometry/partition.py): the same mesh gives the
same partition in every build (SCOTCH's did not, between runs), balanced and connected."""
import numpy as np
from mpi4py import MPI
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from emsolver.geometry.lv_ellipsoid import LVEllipsoid, lv_ellipsoid
from emsolver.geometry.partition import band_partition


def _grid_graph(nx, ny):
    """The 4-neighbour graph of an nx x ny grid, nodes numbered in a scrambled order."""
    rng = np.random.default_rng(1)
    label = rng.permutation(nx * ny)
    rows, cols = [], []
    for i in range(nx):
        for j in range(ny):
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                if 0 <= i + di < nx and 0 <= j + dj < ny:
                    rows.append(label[i * ny + j])
                    cols.append(label[(i + di) * ny + j + dj])
    g = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(nx * ny,) * 2)
    return g.indptr, g.indices, g


def test_band_partition_is_deterministic_balanced_and_connected():
    offsets, links, g = _grid_graph(30, 20)
    parts = band_partition(offsets, links, 4)
    assert np.array_equal(parts, band_partition(offsets, links, 4))
    assert np.bincount(parts).tolist() == [150] * 4
    for p in range(4):
        idx = np.flatnonzero(parts == p)
        assert connected_components(g[idx][:, idx], directed=False)[0] == 1


def test_an_lv_mesh_is_partitioned_the_same_in_every_build():
    comm = MPI.COMM_WORLD

    def layout():
        g = lv_ellipsoid(LVEllipsoid(mesh_size=5.0), unit="cm", comm=comm)
        x = g.mesh.geometry.x
        return g.mesh.topology.index_map(3).size_local, x.copy()

    (n1, x1), (n2, x2) = layout(), layout()
    assert n1 == n2 and np.array_equal(x1, x2)
    assert comm.allreduce(n1) == comm.allreduce(n2)
