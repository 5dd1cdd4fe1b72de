"""The coupled electro-mechanical solver: the splitting loop of the seed paper, section 4.

One time step t^n -> t^{n+1}:
  (1a) cell ODEs (TT06 + I_KATP [+ I_sac]) to n+1 with v^n; Land active tension from Ca_i^{n+1},
       lambda^n and dlambda/dt^n, at the electrical DOFs;
  (1b) T_A -> mechanics mesh; Newton (SNES) for u^{n+1}; u -> electrical mesh; lambda^{n+1},
       dlambda/dt = (lambda^{n+1} - lambda^n)/dt at the electrical DOFs;
  (2)  monodomain (KSP) -> v^{n+1}, with F^{n+1} in the conductivity (S2+) and the convective
       term (S4); I_sac (S3+) acts through the cell model's stretch field.
The electrical mesh is the mechanics mesh uniformly refined by `tissue.refinement`.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import ufl
from dolfinx import fem, la, mesh as dmesh
from mpi4py import MPI

from forms.kinematics import deformation_gradient, fibre_stretch
from forms.materials import (ActiveFibreStress, CardiacMaterial, Guccione, OrthotropicExponential,
                             VolumetricPenalty)

from . import jit
from .active import make_active_model
from .active_stress import ImplicitLandTension
from .config import RunConfig
from .ionic.tt06 import STATE_NAMES, TT06, TT06Parameters
from .mechanics import Fixed, MechanicsSolver, PinnedPoint, Roller
from .monodomain import Feedback, MonodomainParameters, MonodomainSolver, SolverOptions
from .regions import parameter_fields
from .stimulus import Box, Stimulus
from .telemetry import Telemetry
from .transfer import Transfer

CAI = STATE_NAMES.index("Ca_i")


class SimulationDiverged(RuntimeError):
    """A NaN/Inf or a solver failure; the message says when and where."""


def build_mesh(comm: MPI.Comm, size, cells) -> dmesh.Mesh:
    if len(size) == 2:
        return dmesh.create_rectangle(comm, [np.zeros(2), np.asarray(size, float)], list(cells),
                                      dmesh.CellType.quadrilateral)
    return dmesh.create_box(comm, [np.zeros(3), np.asarray(size, float)], list(cells),
                            dmesh.CellType.hexahedron)


def build_material(cfg: RunConfig) -> CardiacMaterial:
    p = cfg.mechanics.passive
    if p.law == "orthotropic":
        passive = OrthotropicExponential(c=p.c, b_l=p.b_l, b_t=p.b_t, b_lt=p.b_lt)
    else:  # the same constants read as a Guccione set (b_l = b_f etc.)
        passive = Guccione(C=p.c, b_f=p.b_l, b_t=p.b_t, b_fs=p.b_lt)
    return CardiacMaterial(passive=passive, compressibility=VolumetricPenalty(K=p.K),
                           active=ActiveFibreStress())


def _bc_spec(bc):
    if bc.type == "fixed":
        return Fixed(bc.where)
    if bc.type == "roller":
        return Roller(bc.where, component=bc.component)
    return PinnedPoint(tuple(float(s) for s in bc.where.split(",")))


def sheet_direction(fibre: np.ndarray) -> np.ndarray:
    """A unit vector normal to the fibre: in 2-D the fibre turned by 90 degrees; in 3-D the
    component of e_y (or e_x for fibres along y) orthogonal to the fibre."""
    if len(fibre) == 2:
        return np.array([-fibre[1], fibre[0]])
    e = np.array([0.0, 1.0, 0.0]) if abs(fibre[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    s = e - fibre * (e @ fibre)
    return s / np.linalg.norm(s)


def cell_parameters(cfg: RunConfig) -> TT06Parameters:
    overrides = {k: getattr(cfg.cell, k) for k in ("G_sac", "G_Ko", "v_R")
                 if getattr(cfg.cell, k) is not None}
    return TT06Parameters(**overrides)


def _share_cores_between_ranks() -> None:
    """numba's threads x MPI ranks must not exceed the cores (2 ranks on 2 cores: 1 thread)."""
    import os

    import numba
    size = MPI.COMM_WORLD.size
    if size > 1:
        numba.set_num_threads(max(1, min(numba.get_num_threads(), (os.cpu_count() or 1) // size)))


class CoupledSolver:
    """The paper's model on one tissue. `step()` advances one dt; `t` and `n` count time."""

    def __init__(self, cfg: RunConfig, comm: MPI.Comm = MPI.COMM_WORLD):
        self.cfg, self.comm = cfg, comm
        _share_cores_between_ranks()
        self.telemetry = Telemetry()
        conductivity_fb, self.sac, convection_fb = cfg.feedback
        dim, r = cfg.dim, cfg.tissue.refinement
        fibre = np.asarray(cfg.tissue.fibre, float)
        fibre /= np.linalg.norm(fibre)

        # Meshes and spaces: electrical = mechanics refined r times (Q1 both).
        self.mesh_m = build_mesh(comm, cfg.tissue.size, cfg.tissue.mech_cells)
        self.mesh_e = build_mesh(comm, cfg.tissue.size, [n * r for n in cfg.tissue.mech_cells])
        self.Ve = fem.functionspace(self.mesh_e, ("Lagrange", 1))
        self.Ve_vec = fem.functionspace(self.mesh_e, ("Lagrange", 1, (dim,)))
        self.Vm = fem.functionspace(self.mesh_m, ("Lagrange", 1))
        self.n_owned = self.Ve.dofmap.index_map.size_local
        x_owned = self.Ve.tabulate_dof_coordinates()[: self.n_owned]

        # Cell and active models at the owned electrical DOFs, with the ischemic fields.
        self.fields = parameter_fields(cfg.cell, cfg.regions, x_owned)
        self.cell = TT06(self.n_owned, params=cell_parameters(cfg),
                         cell_type=self.fields["cell_type"], Ko=self.fields["Ko"],
                         f_atp=self.fields["f_atp"], sac=self.sac, stim_in_Ki=False)
        active_kw = {}
        if cfg.active.model == "land2012" and cfg.active.preset == "carp":
            from .active import LandParameters
            active_kw = dataclasses.asdict(LandParameters.carp())
        if cfg.active.model == "land2012" and not cfg.active.velocity_dependence:
            active_kw |= {"A1": 0.0, "A2": 0.0}   # g(Q) = 1: see ActiveConfig
        if cfg.active.T_ref is not None:
            active_kw["T_ref"] = cfg.active.T_ref
        self.active = make_active_model(cfg.active.model, self.n_owned, **active_kw)
        self.lam = np.ones(self.n_owned)
        self.dlam = np.zeros(self.n_owned)

        # Electrics.
        e = cfg.electrics
        stimuli = [Stimulus(Box(s.lower, s.upper), s.start, s.duration, s.amplitude, s.period)
                   for s in cfg.stimuli]
        self.electrics = MonodomainSolver(
            self.Ve,
            MonodomainParameters(chi=e.chi, cm=e.Cm, sigma_l=e.sigma_l, sigma_t=e.sigma_t,
                                 lumped=e.lumped_mass),
            self.cell, fibre, stimuli,
            # The stretch for I_sac is set here (lumped projection), not by the solver.
            feedback=Feedback(pullback=conductivity_fb, sac=False, convection=convection_fb),
            options=SolverOptions(preconditioner=e.preconditioner, rtol=e.ksp_rtol,
                                  pc_rebuild_every=e.pc_rebuild_every))

        # Mechanics (one-way in S1, as the paper).
        self.mechanics = None
        if cfg.mechanics.enabled:
            m = cfg.mechanics
            self.Ta_e = fem.Function(self.Ve, name="T_A")   # output; the stress uses below
            # Land 2012: the velocity-dependent tension is solved with the mechanics (see
            # active_stress.py); XB^{n+1} is what the cell-level kernel hands over.
            self.implicit = None
            if cfg.active.model == "land2012":
                self.implicit = ImplicitLandTension(self.mesh_m, self.active.params, fibre,
                                                    cfg.case.mechanics_every * cfg.case.dt)
                self._xb_e = fem.Function(self.Ve)
                self._mech_target, active_tension = self.implicit.xb, self.implicit
            else:  # Land 2017: T_A handed over explicitly
                self.Ta_m = fem.Function(self.Vm, name="T_A")
                self._mech_target, active_tension = self.Ta_m, self.Ta_m
            self.mechanics = MechanicsSolver(
                self.mesh_m, build_material(cfg), fibre=fibre, sheet=sheet_direction(fibre),
                bcs=[_bc_spec(bc) for bc in m.bcs], active_tension=active_tension,
                petsc_options={"snes_rtol": m.snes_rtol, "snes_atol": m.snes_atol,
                               "snes_max_it": m.snes_max_it},
                max_halvings=m.max_retries, reuse_jacobian=m.reuse_jacobian,
                extrapolate=m.extrapolate)
            # Displacements on the monodomain's own space: set_deformation then copies.
            if self.electrics.deformation_space is not None:
                self.Ve_vec = self.electrics.deformation_space
            self.u_e = fem.Function(self.Ve_vec, name="displacement")
            self.u_e_prev = fem.Function(self.Ve_vec)
            self._to_mech = Transfer(self.Vm, self.Ve)
            self._to_elec = Transfer(self.Ve_vec, self.mechanics.V)
            self._feedback = conductivity_fb or convection_fb
            # lambda at DOFs by a lumped L2 projection (a DOF-wise weighted mean of the cell
            # values): deterministic, hence identical on any number of ranks.
            phi = ufl.TestFunction(self.Ve)
            a0 = fem.Constant(self.mesh_e, fibre)
            F = deformation_gradient(self.u_e)
            # Degree 2 as in the other forms: UFL's estimate for sqrt(a0.C a0) is much higher
            # and made this projection the most expensive phase in 3-D (1.5 s a step at 155k DOFs).
            dx2 = ufl.dx(metadata={"quadrature_degree": 2})
            self._lam_form = jit.form(fibre_stretch(F, a0) * phi * dx2)
            mass = fem.assemble_vector(fem.form(phi * dx2))
            mass.scatter_reverse(la.InsertMode.add)
            self._lumped_mass = mass.array[: self.n_owned].copy()
            self._lam_vec = fem.Function(self.Ve).x
        self.t, self.n = 0.0, 0

    # ------------------------------------------------------------------------------ a step
    def step(self) -> None:
        cfg, dt, tel = self.cfg, self.cfg.case.dt, self.telemetry
        t = self.t
        with tel.phase("ode"):
            self.electrics.ode_step(t, dt)                                    # (1a)
            self.active.step(dt, self.cell.states[CAI], self.lam, self.dlam)
        if self.mechanics is not None and self.n % cfg.case.mechanics_every == 0:
            k = cfg.case.mechanics_every
            with tel.phase("transfer"):
                self._hand_over_tension()
            with tel.phase("mechanics"):                                      # (1b)
                info = self.mechanics.solve(t=t + dt, step=self.n + 1)
                tel.count("newton_its", getattr(info, "iterations", 0))
                if self.implicit is not None:
                    self.implicit.accept(self.mechanics.u)
            with tel.phase("transfer"):
                self.u_e_prev.x.array[:] = self.u_e.x.array
                self._to_elec(self.mechanics.u, self.u_e)
                lam_new = self._stretch_at_dofs()
                self.dlam[:] = (lam_new - self.lam) / (k * dt)
                self.lam[:] = lam_new
                self.cell.stretch[:] = lam_new
                if self._feedback:
                    self.electrics.set_deformation(self.u_e, self.u_e_prev, k * dt)
        with tel.phase("pde"):
            self.electrics.pde_step(t, dt)                                    # (2)
        self.n += 1
        self.t = self.n * dt  # no drift from repeated additions

    def _hand_over_tension(self) -> None:
        """Active tension at the electrical DOFs (output) and XB or T_A to the mechanics."""
        n = self.n_owned
        self.active.tension(self.lam, self.Ta_e.x.array[:n])
        self.Ta_e.x.scatter_forward()
        if self.implicit is not None:
            self._xb_e.x.array[:n] = self.active.states[self.active.state_names.index("XB")]
            self._xb_e.x.scatter_forward()
            self._to_mech(self._xb_e, self._mech_target)
        else:
            self._to_mech(self.Ta_e, self._mech_target)

    def _stretch_at_dofs(self) -> np.ndarray:
        x = self._lam_vec
        x.array[:] = 0.0
        fem.assemble_vector(x.array, self._lam_form)
        x.scatter_reverse(la.InsertMode.add)
        return x.array[: self.n_owned] / self._lumped_mass

    # ------------------------------------------------------------- last good state (memory)
    def _state_arrays(self) -> list[np.ndarray]:
        """Every array a step changes (the same set a checkpoint stores)."""
        arrays = [self.electrics.v.x.array, self.cell.states, self.active.states, self.lam,
                  self.dlam, self.cell.stretch]
        if self.mechanics is not None:
            arrays += [self.mechanics.u.x.array, self.u_e.x.array, self.u_e_prev.x.array]
            if self.electrics.feedback.deforming:
                arrays += [self.electrics._u.x.array, self.electrics._u_prev.x.array]
            if self.implicit is not None:
                arrays += [q.x.array for q in self.implicit.q] + [self.implicit.u_n.x.array]
        return arrays

    def remember(self) -> None:
        """Keep a copy of the current state (cheap: a few arrays per DOF)."""
        saved = getattr(self, "_saved", None)
        arrays = self._state_arrays()
        if saved is None:
            self._saved = [[a.copy() for a in arrays], self.t, self.n]
        else:
            for dst, a in zip(saved[0], arrays):
                np.copyto(dst, a)
            saved[1:] = [self.t, self.n]

    def rewind(self) -> None:
        """Back to the state of the last `remember()` (after a failed step)."""
        copies, self.t, self.n = self._saved
        for a, c in zip(self._state_arrays(), copies):
            np.copyto(a, c)
        self.electrics._matrix_stale = True
        self.reset_history()

    def reset_history(self) -> None:
        """Forget the solvers' history (the cell model's cache, the kept Jacobian and the
        Newton predictor), so that the steps that follow depend on the state alone: the run
        calls this at every checkpoint, so a restart repeats the uninterrupted run exactly."""
        reset = getattr(self.cell, "reset_cache", None)
        if reset is not None:
            reset()
        if self.mechanics is not None:
            self.mechanics.reset_history()

    # --------------------------------------------------------------------------- checks
    def check_finite(self) -> None:
        """Raise SimulationDiverged naming the field, time and a location of a NaN/Inf."""
        fields = {"v": self.electrics.v.x.array[: self.n_owned]}
        for i, name in enumerate(STATE_NAMES):
            fields[f"cell.{name}"] = self.cell.states[i]
        for i, name in enumerate(self.active.state_names):
            fields[f"active.{name}"] = self.active.states[i]
        if self.mechanics is not None:
            fields["lambda"] = self.lam
        bad = None
        for name, arr in fields.items():
            ok = np.isfinite(arr)
            if not ok.all():
                i = int(np.argmin(ok))
                x = self.Ve.tabulate_dof_coordinates()[i]
                bad = f"{name} is {arr[i]} at x = ({', '.join(f'{c:.4g}' for c in x[:self.cfg.dim])})"
                break
        bads = self.comm.allgather(bad)
        first = next((b for b in bads if b is not None), None)
        if first is not None:
            raise SimulationDiverged(f"non-finite value at t = {self.t:.4g} ms (step {self.n}): {first}")



