"""Activation times from the anisotropic eikonal equation (forms/eikonal.py), on P1, with SNES.

The eikonal part of the reaction-eikonal model (Neic et al. 2017, J Comput Phys 346:191): the
time T(x) [ms] at which the wavefront reaches x, travelling at c_f along the fibre and c_t across
it [cm/ms] (optionally faster in an endocardial layer: the Purkinje stand-in), from sources held
at their start times. A front ~1 mm wide needs sub-millimetre cells in the monodomain; T is
smooth (piecewise linear in distance), so a human-size mesh of 5-10 mm carries it.

    solver = ActivationTimeSolver(V, fibre, c_fibre, c_cross, sources)
    T = solver.solve()          # a P1 Function, T at every DOF [ms]

The viscous form is solved by Newton (PETSc SNES; GMRES + BoomerAMG) in a continuation of its viscosity
eps = s alpha h / c_max, s = 2^k, ..., 2, 1 (forms/eikonal.py), each level from the last.
Parallel: the same assembled system on any partition, so the same T to the solver tolerance.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from emsolver import jit
from emsolver_forms.eikonal import eikonal_residual, speed_tensor, viscosity

__all__ = ["ActivationTimeSolver", "EikonalSource", "EikonalDiverged"]

_ids = itertools.count()


class EikonalDiverged(RuntimeError):
    """Newton did not converge at a level of the viscosity continuation."""


@dataclass(frozen=True)
class EikonalSource:
    """A source: the DOFs whose coordinates `region.contains` are activated at `start` [ms]
    (an emsolver.geometry.shapes Box/Ball or an emsolver.ventricular.stimuli region)."""
    region: object
    start: float = 0.0

    def __post_init__(self):
        if not self.start >= 0:
            raise ValueError(f"eikonal source start must be >= 0, got {self.start} ms")


class ActivationTimeSolver:
    """The viscous anisotropic eikonal on the scalar P1 space V.

    fibre: the fibre direction (tuple, Constant or vector Function; need not be unit);
    c_fibre, c_cross: speeds [cm/ms] along and across the fibre: numbers, or arrays at V's
    DOFs (all local DOFs, ghosts included) where they vary (a fast endocardial layer);
    sources: EikonalSource list (at least one DOF inside, over all ranks);
    alpha: the viscosity's scale (eps = alpha h / c_max at the last level; 0.5: element Peclet
    number 1); levels: the continuation's number of levels (s = 2^(levels-1), ..., 1);
    rtol: Newton's relative residual tolerance at every level.
    """

    def __init__(self, V: fem.FunctionSpace, fibre, c_fibre, c_cross,
                 sources: Sequence[EikonalSource], *, alpha: float = 0.5, levels: int = 5,
                 rtol: float = 1e-9):
        element = V.ufl_element()
        if element.reference_value_shape != () or element.embedded_superdegree != 1:
            raise ValueError("ActivationTimeSolver needs a scalar degree-1 Lagrange space")
        if not alpha > 0 or levels < 1:
            raise ValueError(f"alpha must be > 0 and levels >= 1, got {alpha}, {levels}")
        mesh = V.mesh
        self.V, self.alpha, self.levels, self.rtol = V, float(alpha), int(levels), float(rtol)
        n_local = V.dofmap.index_map.size_local + V.dofmap.index_map.num_ghosts
        # Speeds as P1 Functions always: one compiled form for uniform and layered tissue.
        self.c_fibre, self.c_cross = fem.Function(V, name="c_fibre"), fem.Function(V, name="c_cross")
        for fn, c, name in ((self.c_fibre, c_fibre, "c_fibre"), (self.c_cross, c_cross, "c_cross")):
            values = np.broadcast_to(np.asarray(c, dtype=float), (n_local,))
            if not (np.isfinite(values).all() and (values > 0).all()):
                raise ValueError(f"eikonal: {name} must be positive and finite everywhere")
            fn.x.array[:] = values
        if isinstance(fibre, (fem.Constant, fem.Function)):
            f = fibre
        else:
            f = fem.Constant(mesh, np.asarray(fibre, dtype=PETSc.ScalarType))
        self.T = fem.Function(V, name="activation_time")

        # The sources: Dirichlet DOFs at the earliest start of the sources containing them.
        x = V.tabulate_dof_coordinates()
        t0 = np.full(n_local, np.inf)
        for s in sources:
            inside = np.asarray(s.region.contains(x), dtype=bool)
            t0[inside] = np.minimum(t0[inside], s.start)
        dofs = np.flatnonzero(np.isfinite(t0)).astype(np.int32)
        n_owned = V.dofmap.index_map.size_local
        total = mesh.comm.allreduce(int(np.count_nonzero(dofs < n_owned)))
        if total == 0:
            raise ValueError("eikonal: no DOF lies in any source region (a region smaller than "
                             "the mesh spacing, or outside the tissue)")
        self.num_source_dofs = total
        g = fem.Function(V)
        g.x.array[dofs] = t0[dofs]
        self._bcs = [fem.dirichletbc(g, dofs)]

        self._scale = fem.Constant(mesh, PETSc.ScalarType(1.0))
        c_max = ufl.max_value(self.c_fibre, self.c_cross)
        phi = ufl.TestFunction(V)
        R = eikonal_residual(self.T, phi, speed_tensor(self.c_fibre, self.c_cross, f),
                             viscosity(mesh, self._scale, c_max))
        self._F = jit.form(R)
        self._J = jit.form(ufl.derivative(R, self.T, ufl.TrialFunction(V)))
        self._A = fem_petsc.create_matrix(self._J)
        self._b = fem_petsc.create_vector(self._F)
        self._x = self.T.x.petsc_vec.duplicate()
        self._snes = self._create_snes(mesh.comm)
        self.iterations: list[int] = []     # Newton iterations per level of the last solve

    def _create_snes(self, comm) -> PETSc.SNES:
        snes = PETSc.SNES().create(comm)
        prefix = f"emsolver_eikonal_{next(_ids)}_"
        snes.setOptionsPrefix(prefix)
        # GMRES + BoomerAMG: the system is non-symmetric (the square root's linearisation is an
        # advection, at element Peclet <= 1); LU (MUMPS) cost 0.8 s a factorisation at 16k DOFs
        # (24^3 box), 4x the whole solve with AMG. Backtracking: the first levels start far off.
        opts = {"snes_type": "newtonls", "snes_linesearch_type": "bt",
                "snes_rtol": self.rtol, "snes_atol": 1e-14, "snes_stol": 0.0,
                "snes_max_it": 50, "ksp_type": "gmres", "ksp_rtol": 1e-10,
                "ksp_gmres_restart": 100, "pc_type": "hypre", "pc_hypre_type": "boomeramg"}
        db = PETSc.Options()
        for k, val in opts.items():
            db[prefix + k] = val
        snes.setFunction(self._residual, self._b)
        snes.setJacobian(self._jacobian, self._A)
        snes.setFromOptions()
        for k in opts:
            del db[prefix + k]
        return snes

    def _set_T(self, x):
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        x.copy(self.T.x.petsc_vec)
        self.T.x.scatter_forward()

    def _residual(self, snes, x, b):
        self._set_T(x)
        with b.localForm() as b_local:
            b_local.set(0.0)
        fem_petsc.assemble_vector(b, self._F)
        fem_petsc.apply_lifting(b, [self._J], bcs=[self._bcs], x0=[x], alpha=-1.0)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        fem_petsc.set_bc(b, self._bcs, x, -1.0)

    def _jacobian(self, snes, x, A, P):
        self._set_T(x)
        A.zeroEntries()
        fem_petsc.assemble_matrix(A, self._J, bcs=self._bcs)
        A.assemble()

    def solve(self) -> fem.Function:
        """T [ms] at every DOF (self.T, also returned). Raises EikonalDiverged naming the level."""
        self.T.x.array[:] = 0.0
        self.T.x.petsc_vec.copy(self._x)
        self.iterations = []
        for k in reversed(range(self.levels)):
            self._scale.value = self.alpha * 2.0 ** k
            self._snes.solve(None, self._x)
            reason = self._snes.getConvergedReason()
            if reason <= 0:
                raise EikonalDiverged(f"eikonal Newton did not converge at viscosity level "
                                      f"s = {2 ** k} (SNES reason {reason})")
            self.iterations.append(self._snes.getIterationNumber())
        self._set_T(self._x)
        return self.T
