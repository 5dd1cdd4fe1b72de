"""A cell partitioner that gives the same partition in every run on the same number of ranks.

dolfinx's default graph partitioner (PT-SCOTCH) is not reproducible from one run to the next:
the same gmsh mesh (identical coordinates) came out 184/191 or 187/188 cells per rank on 2 ranks,
so the refined electrical mesh, numbered per partition, differed between a run and its restart
and the checkpoint could not be read (tests/test_ventricle_restart.py failed about 1 run in 3 on
2 ranks). Here the dual graph is gathered on rank 0, ordered by reverse Cuthill-McKee from a
fixed start (scipy; deterministic) and cut into equal contiguous pieces, which are connected
bands of the mesh; the destinations are scattered back. The meshes emsolver builds come from
gmsh on rank 0, so the graph is there already; the cost is O(cells) once at start-up.
"""
from __future__ import annotations

import numpy as np
from mpi4py import MPI

import dolfinx.graph
from dolfinx import mesh as dmesh

__all__ = ["reproducible_cell_partitioner", "band_partition"]


def band_partition(offsets: np.ndarray, links: np.ndarray, nparts: int) -> np.ndarray:
    """The part of each node of a graph (CSR offsets/links): nodes in reverse Cuthill-McKee
    order cut into `nparts` pieces of equal size (within one node)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    n = len(offsets) - 1
    graph = csr_matrix((np.ones(len(links)), links, offsets), shape=(n, n))
    order = reverse_cuthill_mckee(graph, symmetric_mode=True)
    parts = np.empty(n, dtype=np.int32)
    parts[order] = (np.arange(n) * nparts) // max(n, 1)
    return parts


def _graph_partitioner(comm, nparts, graph, ghosting):
    if ghosting:
        raise ValueError("reproducible_cell_partitioner: ghosted meshes are not supported")
    offsets, links = np.asarray(graph.offsets), np.asarray(graph.array)
    gathered = comm.gather((offsets, links), root=0)
    pieces = None
    if comm.rank == 0:
        counts = [len(o) - 1 for o, _ in gathered]
        all_links = np.concatenate([lk for _, lk in gathered]).astype(np.int64)
        all_offsets = np.zeros(sum(counts) + 1, dtype=np.int64)
        all_offsets[1:] = np.cumsum(np.concatenate([np.diff(o) for o, _ in gathered]))
        parts = band_partition(all_offsets, all_links, nparts)
        starts = np.concatenate([[0], np.cumsum(counts)])
        pieces = [parts[starts[r]:starts[r + 1]] for r in range(comm.size)]
    mine = comm.scatter(pieces, root=0)
    return dolfinx.graph.adjacencylist(np.ascontiguousarray(mine, dtype=np.int32),
                                       np.arange(len(mine) + 1, dtype=np.int32))


def reproducible_cell_partitioner():
    """A cell partitioner for gmshio.model_to_mesh / dolfinx.mesh.create_mesh (module
    docstring); unghosted meshes, as emsolver's."""
    return dmesh.create_cell_partitioner(_graph_partitioner, dmesh.GhostMode.none)
