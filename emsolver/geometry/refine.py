"""The electrical mesh of a simplex geometry: the mechanics mesh uniformly refined.

Each refinement splits every edge at its midpoint (dolfinx.mesh.refine, Plaza's algorithm), so
a tetrahedron becomes 8 and the edge length halves: `times` refinements give h / 2**times.
New vertices are not moved onto curved CAD surfaces, so the fine mesh fills exactly the same
faceted domain as the coarse one -- which is what the mesh-to-mesh transfers need (every fine
node lies in a coarse cell, and a coarse P1 field is a fine P1 field).

Facet markers are carried over with the parent-cell / parent-facet maps that refine returns
(dolfinx.mesh.transfer_meshtag). Those maps index the parent's local cells, so the refined
cells stay on the rank of their parent (partitioner=None): no redistribution, and no ghost
cells on the fine mesh (dolfinx 0.9 does not make them in that mode).
"""
from __future__ import annotations

from dolfinx import mesh as dmesh

from . import Geometry

__all__ = ["refine_uniformly"]


def refine_uniformly(geometry: Geometry, times: int) -> Geometry:
    """`geometry` with its mesh refined `times` times (simplices only), markers kept."""
    if isinstance(times, bool) or not isinstance(times, int) or times < 0:
        raise ValueError(f"refinement must be an integer >= 0, got {times!r}")
    msh, tags = geometry.mesh, geometry.facet_tags
    cell = msh.topology.cell_type
    if times > 0 and cell not in (dmesh.CellType.triangle, dmesh.CellType.tetrahedron):
        raise ValueError(f"uniform refinement by dolfinx.mesh.refine needs simplices; this mesh "
                         f"has {cell.name} cells (refine a box by its cell counts instead)")
    if times > 0 and msh.geometry.cmap.degree != 1:
        # dolfinx 0.9's refine takes first-order geometry only (a P2 mesh aborts the process)
        raise ValueError(f"dolfinx.mesh.refine needs a first-order (straight) mesh; this one "
                         f"has order-{msh.geometry.cmap.degree} cells (a curved mesh is refined "
                         f"by gmsh: emsolver.geometry.curved.refined_by_gmsh)")
    tdim = msh.topology.dim
    for _ in range(times):
        msh.topology.create_entities(1)
        if tags is None:
            msh, _, _ = dmesh.refine(msh, partitioner=None)
            continue
        # transfer_facet_meshtag needs the parent's facet -> cell connectivity
        msh.topology.create_connectivity(tdim - 1, tdim)
        fine, parent_cell, parent_facet = dmesh.refine(
            msh, partitioner=None, option=dmesh.RefinementOption.parent_cell_and_facet)
        fine.topology.create_entities(tdim - 1)
        fine.topology.create_connectivity(tdim - 1, tdim)
        tags = dmesh.transfer_meshtag(tags, fine, parent_cell, parent_facet)
        tags.name = geometry.facet_tags.name
        msh = fine
    return Geometry(mesh=msh, facet_tags=tags, markers=dict(geometry.markers), unit=geometry.unit)
