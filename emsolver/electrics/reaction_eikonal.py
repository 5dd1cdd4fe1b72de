"""Reaction-eikonal electrics without diffusion (Neic et al. 2017, J Comput Phys 346:191: the
"R-E-" variant): every node's cell model runs alone and is stimulated at its activation time.

The activation times T come from the eikonal (emsolver/electrics/eikonal.py) once, before the
run; at each step the cell model advances by its own Godunov step (v included) under a stimulus
array: -amplitude [uA/uF] at the nodes with T <= t < T + duration, 0 elsewhere (the sign of the
CellML i_Stim: negative depolarises). So the upstroke, the AP, Ca_i and the tension are the cell
model's, only their timing is the eikonal's, and a human-size mesh of 5-10 mm carries the
activation sequence the monodomain needs sub-millimetre cells for. With no diffusion, the AP
shape does not feel its neighbours (no electrotonic smoothing of repolarisation: Neic 2017's
R-E+ adds it back; not done here).

`ReactionEikonal` has the electrics interface CoupledSolver and the outputs read (V, v, iion,
cell_model, telemetry, ode_step/pde_step/step, the state protocol, conductivity() for the
pseudo-ECG, set_deformation as a no-op: no deformation feedback enters without diffusion).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from dolfinx import fem

from emsolver.electrics.stimulus import in_window
from emsolver.telemetry import Telemetry
from emsolver_forms.monodomain import conductivity_tensor

__all__ = ["ActivationStimulus", "ReactionEikonal"]


@dataclass(frozen=True)
class ActivationStimulus:
    """The cell stimulus at each node's activation time: `amplitude` [uA/uF, > 0, depolarising]
    for `duration` [ms], repeated every `period` ms when given (the same activation sequence
    every beat)."""
    amplitude: float = 52.0
    duration: float = 1.0
    period: float | None = None

    def __post_init__(self):
        if not (self.amplitude > 0 and self.duration > 0):
            raise ValueError("activation stimulus: amplitude and duration must be positive, got "
                             f"{self.amplitude} uA/uF, {self.duration} ms")
        if self.period is not None and not self.period > self.duration:
            raise ValueError(f"activation stimulus: period {self.period} ms must exceed the "
                             f"duration {self.duration} ms")

    def current(self, t: float, activation: np.ndarray, out: np.ndarray) -> None:
        """i_Stim(t) [uA/uF] at every node into out (a node with T = inf is never stimulated)."""
        # the windows [T, T + duration) of the tissue's stimuli (T = inf: t - T = -inf, never)
        out[:] = np.where(in_window(t - activation, self.duration, self.period),
                          -self.amplitude, 0.0)


class ReactionEikonal:
    """R-E- electrics on the scalar P1 space V.

    cell_model: the cell model at V's owned DOFs (its states[0] is v); activation: T [ms] at
    the owned DOFs (np.inf: never activated); stimulus: ActivationStimulus; sigma_l, sigma_t
    [mS/cm] and fibre: the conductivity the pseudo-ECG integrates v against (not used in the
    time stepping); telemetry: timed as "monodomain.ode" (the only work) so run summaries
    compare; counted as "monodomain.steps".
    """

    def __init__(self, V: fem.FunctionSpace, cell_model, activation: np.ndarray,
                 stimulus: ActivationStimulus = ActivationStimulus(), *, sigma_l: float = 1.2,
                 sigma_t: float = 0.256, fibre=(1.0, 0.0, 0.0),
                 telemetry: Telemetry | None = None):
        self.V, self.cell_model, self.stimulus = V, cell_model, stimulus
        self.telemetry = Telemetry() if telemetry is None else telemetry
        self._n_owned = V.dofmap.index_map.size_local
        if cell_model.num_points != self._n_owned:
            raise ValueError(f"cell model has {cell_model.num_points} points but V has "
                             f"{self._n_owned} owned DOFs on this rank")
        activation = np.asarray(activation, dtype=float)
        if activation.shape != (self._n_owned,) or np.isnan(activation).any():
            raise ValueError(f"activation times must be {self._n_owned} numbers (inf: never)")
        self.activation_time = activation.copy()
        self._sigma = (float(sigma_l), float(sigma_t))
        mesh = V.mesh
        if isinstance(fibre, (fem.Constant, fem.Function)):
            self._fibre = fibre
        else:
            self._fibre = fem.Constant(mesh, np.asarray(fibre, dtype=float))
        self.v = fem.Function(V, name="v")
        self.iion = fem.Function(V, name="I_ion")      # stays 0: the cell step moves v itself
        self._istim = np.zeros(self._n_owned)
        self.set_potential_from_cell_model()

    # -- what the coupled solver and the outputs read ------------------------------------------
    deformation_space = None

    def state(self) -> dict[str, object]:
        return {"v": self.v}

    def invalidate(self) -> None:
        """Nothing is derived from the state."""

    def reset_history(self) -> None:
        """No history is kept."""

    def set_potential_from_cell_model(self) -> None:
        self.v.x.array[: self._n_owned] = self.cell_model.states[0]
        self.v.x.scatter_forward()

    def set_deformation(self, u, u_prev, dt: float) -> None:
        """No diffusion, so no deformation enters (the feedback of S2-S4 is the monodomain's)."""

    def conductivity(self):
        return conductivity_tensor(*self._sigma, self._fibre)

    @property
    def timings(self) -> dict:
        tel = self.telemetry
        return {"ode": tel.seconds.get("monodomain.ode", 0.0),
                "steps": int(tel.counts.get("monodomain.steps", 0))}

    # -- time stepping -------------------------------------------------------------------------
    def ode_step(self, t: float, dt: float) -> None:
        """The cell model from t to t + dt (v included) under the stimulus at t."""
        if not dt > 0:
            raise ValueError(f"time step must be positive, got {dt}")
        n = self._n_owned
        with self.telemetry.phase("monodomain.ode"):
            self.stimulus.current(t, self.activation_time, self._istim)
            self.cell_model.step_godunov(dt, self._istim)
            self.v.x.array[:n] = self.cell_model.states[0]
            self.v.x.scatter_forward()

    def pde_step(self, t: float, dt: float) -> None:
        """No diffusion: v^{n+1} is the cell step's."""
        self.telemetry.count("monodomain.steps")

    def step(self, t: float, dt: float) -> None:
        self.ode_step(t, dt)
        self.pde_step(t, dt)
