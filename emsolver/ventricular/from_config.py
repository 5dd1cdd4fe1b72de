"""The ventricular coordinates, regions and stimuli of a run configuration."""
from __future__ import annotations

from emsolver.config import VENTRICULAR_REGION_SHAPES, RunConfig

from emsolver.geometry.kinds import geometry_of

from .coordinates import VentricularCoordinates
from .stimuli import EndocardialLayer, Sites

__all__ = ["needs_coordinates", "ventricular_coordinates", "stimulus_region", "fast_layer"]


def needs_coordinates(cfg: RunConfig) -> bool:
    """Whether a region or stimulus of cfg is placed in ventricular coordinates."""
    return (any(r.shape in VENTRICULAR_REGION_SHAPES for r in cfg.regions) or
            any(s.shape == "endocardium" for s in cfg.stimuli) or
            (cfg.electrics.model == "reaction_eikonal"
             and cfg.electrics.eikonal.fast_layer_t_max > 0))


def ventricular_coordinates(cfg: RunConfig, geometry) -> VentricularCoordinates:
    """The coordinates of cfg's geometry kind on `geometry` (the electrical one): analytic on
    the ellipsoid, the Laplace transmural solve on a mesh file (GeometryKind)."""
    return geometry_of(cfg).ventricular_coordinates(geometry)


def stimulus_region(s, coordinates: VentricularCoordinates | None):
    """The region of a ventricular StimulusConfig (shape endocardium or sites)."""
    if s.shape == "endocardium":
        return EndocardialLayer(coordinates, s.t_max, tuple(s.longitudinal))
    return Sites(tuple(tuple(p) for p in s.sites), s.radius)


def fast_layer(cfg: RunConfig, coordinates: VentricularCoordinates) -> EndocardialLayer:
    """The reaction-eikonal's fast endocardial layer t <= electrics.eikonal.fast_layer_t_max."""
    return EndocardialLayer(coordinates, cfg.electrics.eikonal.fast_layer_t_max)
