"""Stimulus protocols: applied current I_app [uA/cm^3] in boxes or balls (emsolver.geometry.shapes), or
on a ventricle in its endocardial layer or at sites (emsolver.ventricular.stimuli), over time
windows.

A protocol is a list of `Stimulus`. Each region is turned once into a DOF-wise indicator (1 at the
DOFs inside, 0 elsewhere) of the electrical space, so evaluating I_app(t) each step is a handful of
vector operations: I_app = sum_k amplitude_k * indicator_k over the stimuli active at t.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from emsolver.geometry.shapes import Ball, Box, Shape

__all__ = ["Ball", "Box", "Stimulus", "StimulusProtocol", "in_window"]

# Time windows are half-open [start, start + duration): t^n = n dt accumulates rounding, so the
# window edges are shifted by this much [ms] to count exactly duration/dt steps.
_TIME_TOL = 1e-9


def in_window(s, duration: float, period: float | None = None):
    """Whether s [ms] after a window's start lies in [0, duration), the window repeated every
    `period` ms when given: a bool for a number, a bool array for an array (s = -inf: never)."""
    s = np.asarray(s, dtype=float)
    with np.errstate(invalid="ignore"):          # -inf - (-inf) in the unused branch
        if period is not None:
            s = np.where(s >= -_TIME_TOL, s - period * np.floor((s + _TIME_TOL) / period), s)
        inside = (s >= -_TIME_TOL) & (s < duration - _TIME_TOL)
    return bool(inside) if inside.ndim == 0 else inside


@dataclass(frozen=True)
class Stimulus:
    """I_app = amplitude [uA/cm^3] in `region` for t in [start, start + duration) [ms], repeated
    every `period` ms when given."""
    region: Shape                # or a ventricular region (see __post_init__)
    start: float
    duration: float
    amplitude: float
    period: float | None = None

    def __post_init__(self):
        # a Box or Ball, or any region with their `dim` and `contains(points)` (e.g. the
        # endocardial layer and sites of emsolver.ventricular.stimuli)
        if not (hasattr(self.region, "contains") and hasattr(self.region, "dim")):
            raise ValueError("Stimulus region must be a Box, Ball or another region with dim and "
                             f"contains(points), got {type(self.region).__name__}")
        if self.duration <= 0:
            raise ValueError(f"Stimulus duration must be positive, got {self.duration} ms")
        if self.start < 0:
            raise ValueError(f"Stimulus start must be >= 0, got {self.start} ms")
        if self.period is not None and self.period <= self.duration:
            raise ValueError(f"Stimulus period {self.period} ms must exceed its duration "
                             f"{self.duration} ms")

    def active(self, t: float) -> bool:
        return in_window(t - self.start, self.duration, self.period)


class StimulusProtocol:
    """The DOF-wise evaluation of a list of stimuli at given DOF coordinates (N, 3)."""

    def __init__(self, stimuli: Sequence[Stimulus], dof_coordinates: np.ndarray, gdim: int):
        self.stimuli = tuple(stimuli)
        for s in self.stimuli:
            if not isinstance(s, Stimulus):
                raise ValueError(f"expected Stimulus objects, got {type(s).__name__}")
            if s.region.dim != gdim:
                raise ValueError(f"stimulus region {s.region} is {s.region.dim}-D on a {gdim}-D mesh")
        self._indicators = [s.region.contains(dof_coordinates).astype(np.float64)
                            for s in self.stimuli]

    def evaluate(self, t: float, out: np.ndarray) -> None:
        """Write I_app(t) at every DOF into out [uA/cm^3]."""
        out[:] = 0.0
        for s, ind in zip(self.stimuli, self._indicators):
            if s.active(t):
                out += s.amplitude * ind

    def num_dofs_inside(self) -> list[int]:
        """Local number of DOFs in each region (to check a region is resolved by the mesh)."""
        return [int(ind.sum()) for ind in self._indicators]
