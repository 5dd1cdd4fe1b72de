"""Quasi-static cardiac mechanics, div(F S) = 0, on dolfinx 0.9 with a PETSc SNES Newton solver.

The physics (kinematics, laws, weak form) lives in the mesh-free `forms` package; this module
builds the finite-element problem once and re-solves it every time step:

    solver = MechanicsSolver(mesh, CardiacMaterial(), fibre=(1, 0), sheet=(0, 1),
                             bcs=[Roller("left", 0), Roller("bottom", 1)],
                             active_tension=Ta)          # Ta (kPa): a Function, or u -> UFL
    info = solver.solve(t=t, step=n)                      # previous u is the initial guess
    lam = solver.stretch()                                # UFL expression of the fibre stretch

Boundary parts are named sides of the mesh's bounding box -- left/right (x min/max),
bottom/top (y in 2D, z in 3D), front/back (y in 3D) -- or a marker callable x -> bool array
as for dolfinx.mesh.locate_entities_boundary, or an array of facet indices (a tagged geometry's
`facet_tags.find(tag)`). Besides the Dirichlet specs (Fixed, Roller, PinnedPoint), `bcs` takes
Robin springs (Spring, with an optional dashpot) on such parts. Units: lengths as the mesh (cm in emsolver,
mm in the Land benchmark), stresses kPa.

When Newton fails, the load (T_A and pressures) is continued adaptively from the last converged
values: a failed sub-step is retried from the last converged one at half the size, an easy one
doubles the next; a sub-step below 2^-max_halvings of the load raises `MechanicsDivergence`
(naming the load fraction reached).

With `keep_unfolded=True` every Newton step is shortened (halved) until det F > 0 at all the
forms' quadrature points of the trial state (`unfolding_step_length`, a PETSc line-search
pre-check): the laws see C = F^T F only and cannot tell a folded element from an unfolded one,
so a full step that folds elements near the LV's base rim or apex lets Newton converge to a
folded equilibrium or not at all (emsolver/mechanics/lv_benchmark.py, GitHub issue 16).

With `inertia=Inertia(...)` (emsolver/mechanics/elastodynamics.py) each solve is one generalized-alpha
time step (forms/dynamics.py): the unknown is u_{n+1}; stresses, loads (T_A and pressures, at
last accepted + (1 - alpha_f) x the ramp) and dashpots act at n+1-alpha_f, the inertia at
n+1-alpha_m; the Taylor-Hood constraint J = 1 and a cavity volume (of `displacement_in_forms`,
u_{n+1}) hold at the end of the step, their multipliers entering with their end-of-step value.
`accept_loads` then advances `solver.velocity` and `solver.acceleration`. `viscosity=
Viscosity(eta)` adds the viscous stress eta E_dot (forms/viscosity.py).

The public pieces of one Newton solve (`unknown`, `displacement_in_forms`,
`assemble_residual`, `assemble_jacobian`, `pressure_load_form`, `zero_constrained_rows`, the
load ramp `begin_loads`/`set_load_fraction`/`restart_loads`/`accept_loads`, `hold_pressure`)
let another Newton scheme drive the same forms: the cavity-volume constrained solve of
emsolver/circulation/constrained.py borders this system with the cavity pressure.

With `reuse_jacobian` (the coupled solver's default) the Jacobian and its LU factors are kept
across iterations and time steps (modified Newton), since the deformation changes little in
one step: an iteration then costs one residual and one back-substitution. The Jacobian is
rebuilt when a solve with the kept one needs more than `stale_max_it` iterations (the solve
then continues from where it stopped with a fresh one, kept in turn; if that is slow too, with
full Newton), and before the next step when a solve needed more than `stale_max_it // 2`.
Convergence is tested on the residual as always, so the
answer is the same to the Newton tolerances.

With `CardiacMaterial(compressibility=Incompressible())` the problem is the mixed u-p one
(forms/mechanics.py): Taylor-Hood, vector Q_k displacement and scalar Q_(k-1) pressure
(degree = k >= 2), one monolithic saddle-point system solved by the same SNES with MUMPS LU.
Boundary conditions act on the displacement sub-space. `solver.u` stays a displacement
Function (a collapsed copy of the mixed unknown, refreshed at every Newton iterate and read
back before each solve, so it may be set as in the penalty case) and `solver.p` is the
pressure (kPa).
"""
import itertools
import weakref
from dataclasses import dataclass
from typing import Callable, Optional, Sequence, Union

import basix.ufl
import dolfinx.fem.petsc
import numpy as np
import ufl
from dolfinx import fem, geometry
from dolfinx import mesh as dmesh
from mpi4py import MPI
from petsc4py import PETSc

from emsolver import jit
from emsolver.mechanics.elastodynamics import GeneralizedAlphaState, Inertia, Viscosity
from emsolver.mechanics.linear_solver import LinearSolver, configure_iterative
from emsolver_forms import kinematics
from emsolver_forms import mechanics as weak
from emsolver_forms import viscosity as viscous
from emsolver_forms.materials import CardiacMaterial

Where = Union[str, Callable[[np.ndarray], np.ndarray], np.ndarray]

# Direct solver: robust and fast up to ~1e5 unknowns. Newton takes full steps ("basic" line
# search): in nearly incompressible bending (Land beam) the first full step raises the
# residual norm 10-1000x before quadratic convergence sets in, and residual-norm
# backtracking ("bt", "l2", "cp") then stalls with tiny steps (measured on the beam: bt fails,
# l2/cp need 5x more iterations than basic). Divergence is caught by the load sub-stepping
# instead, so the divergence tolerance is effectively off. Tolerances: the residual is a nodal force
# (kPa * length^2); rtol 1e-10 reaches round-off within 1-2 extra quadratic steps, atol
# guards the already-converged case and sits above the round-off floor (~1e-12 on the
# Land beam, where K = 1e3 kPa).
DIRECT = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "basic",
    "snes_divergence_tolerance": 1e12,  # effectively off (-1 reads as PETSC_DEFAULT = 1e4)
    "snes_rtol": 1e-10,
    "snes_atol": 1e-10,
    "snes_stol": 0.0,
    "snes_max_it": 25,
    "ksp_type": "preonly",
    "pc_type": "lu",
    "pc_factor_mat_solver_type": "mumps",
}

# Newton globalisations, as SNES options over DIRECT's (MechanicsSolver petsc_options;
# mechanics.globalisation in the config). "basic": full steps (above). "cp": PETSc's critical-
# point line search, which for a residual that is the gradient of an energy minimises that
# energy along the Newton direction (the secant on R . y = 0): 2-3 fewer iterations on Land's
# LV problems 2 and 3, 5x more on its beam, hence not the default. SNES newtontr (trust
# region, PETSc's default radius) failed both LV problems at the first load step and is not
# offered. benchmarks/RESULTS.md (Land 2015 problem 2 below 2 mm) has the table.
GLOBALISATIONS = {
    "basic": {},
    "cp": {"snes_linesearch_type": "cp"},
}

# On one rank a small compressible system is factored by PETSc's own LU instead of MUMPS:
# MUMPS' fixed cost per call dominates there (the paper's 242-DOF tissue, 1 rank: 0.3-0.7 ms per
# MatSolve and ~2 ms per factorisation against microseconds; the mechanics phase of the default
# run 1.2 -> 0.9 ms per step, benchmarks/bench_run_cost.py). Same LU up to round-off, so the
# same Newton iterates to the SNES tolerance. Not for saddle points (PETSc's LU does not pivot)
# nor large 3-D systems (its fill grows faster than MUMPS'). 0 turns it off.
SERIAL_LU_MAX_UNKNOWNS = 5000

# A load sub-step that converged in at most this many Newton iterations doubles the next one
# (adaptive continuation in MechanicsSolver.solve)
EASY_ITERATIONS = 5

_SNES_PREFIXES = itertools.count()


def _forget_options(keys):
    """Remove a dead solver's options from PETSc's global database."""
    db = PETSc.Options()
    for key in keys:
        db.delValue(key)

# --------------------------------------------------------------------------------------------
# Boundary condition and load specifications
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Fixed:
    """All displacement components prescribed (default zero: clamped) on a boundary part."""

    where: Where
    value: Optional[Sequence[float]] = None


@dataclass(frozen=True)
class Roller:
    """One displacement component prescribed (default zero: sliding) on a boundary part."""

    where: Where
    component: int
    value: float = 0.0


@dataclass(frozen=True)
class PinnedPoint:
    """Displacement components (default: all) fixed at the mesh vertex at `point`."""

    point: Sequence[float]
    components: Optional[Sequence[int]] = None


@dataclass(frozen=True)
class Pressure:
    """Follower pressure (kPa, positive pushes into the body) on a boundary part.

    The solver holds the value in a dolfinx Constant, `solver.pressures[i]`, that callers
    may change between solves."""

    where: Where
    value: float = 0.0


@dataclass(frozen=True)
class Spring:
    """A Robin spring on a boundary part (forms.boundary.robin_spring): the traction
    -k u - eta (u - u_prev)/dt on all components ("full") or along the reference normal only
    ("normal"). k: stiffness (kPa per length unit of the mesh, kPa/cm in emsolver); dashpot:
    eta (kPa ms/cm), on the velocity over dt (ms, the time between two solves; needed with a
    dashpot), u_prev the last converged displacement (also during load sub-steps). E.g. the
    pericardium on EPI (normal) and the tissue above the base on BASE (full). With inertia the
    dashpot acts on the integrator's velocity v_{n+1-alpha_f} instead (dt is then unused).
    current: the spring along the current normal on the current area (fenicsx-pulse's
    default; forms.boundary.robin_spring), not the benchmark's reference one."""

    where: Where
    stiffness: float
    direction: str = "full"
    dashpot: float = 0.0
    dt: Optional[float] = None
    current: bool = False

    def __post_init__(self):
        if self.direction not in ("full", "normal"):
            raise ValueError(f"Spring: direction must be 'full' or 'normal', got {self.direction!r}")
        if self.stiffness < 0 or self.dashpot < 0:
            raise ValueError("Spring: stiffness and dashpot must be >= 0")
        if self.dashpot > 0 and not (self.dt is not None and self.dt > 0):
            raise ValueError("Spring: a dashpot needs the time step dt > 0 between solves")


class MechanicsDivergence(RuntimeError):
    """Newton failed, also with load sub-stepping."""


@dataclass(frozen=True)
class SolveInfo:
    iterations: int            # Newton iterations, summed over sub-steps
    reason: int                # PETSc SNESConvergedReason of the last solve
    reason_name: str
    substeps: int              # 1 when the full load converged at once
    residuals: tuple           # residual norms of the last Newton solve
    jacobian_builds: int = 0   # Jacobians assembled (and so factorised) in this solve
    krylov_iterations: int = 0  # Krylov iterations of the linear solves (iterative solver)


def _reason_name(reason):
    names = {v: k for k, v in vars(PETSc.SNES.ConvergedReason).items() if isinstance(v, int)}
    return names.get(reason, str(reason))


# --------------------------------------------------------------------------------------------
# Boundary parts
# --------------------------------------------------------------------------------------------
def _bounding_box(mesh):
    x = mesh.geometry.x[:, : mesh.geometry.dim]
    lo_local = x.min(axis=0) if len(x) else np.full(x.shape[1], np.inf)
    hi_local = x.max(axis=0) if len(x) else np.full(x.shape[1], -np.inf)
    lo, hi = np.empty_like(lo_local), np.empty_like(hi_local)
    mesh.comm.Allreduce(lo_local, lo, op=MPI.MIN)
    mesh.comm.Allreduce(hi_local, hi, op=MPI.MAX)
    return lo, hi


def _side_axes(gdim):
    if gdim == 2:
        return {"left": (0, 0), "right": (0, 1), "bottom": (1, 0), "top": (1, 1)}
    return {"left": (0, 0), "right": (0, 1), "front": (1, 0), "back": (1, 1),
            "bottom": (2, 0), "top": (2, 1)}


def boundary_marker(mesh, where: Where):
    """A marker callable for `where` (a box side name or a callable)."""
    if callable(where):
        return where
    sides = _side_axes(mesh.geometry.dim)
    if where not in sides:
        raise ValueError(f"unknown boundary part {where!r}; use one of {sorted(sides)} "
                         "or a marker callable")
    axis, end = sides[where]
    lo, hi = _bounding_box(mesh)
    value = (lo, hi)[end][axis]
    tol = 1e-8 * float(np.max(hi - lo))  # round-off of the coordinates, relative to size
    return lambda x: np.abs(x[axis] - value) < tol


def boundary_facets(mesh, where: Where):
    """Local indices of the exterior facets on `where` (a side name, a marker callable, or the
    facet indices themselves, e.g. `facet_tags.find(tag)` of a tagged geometry); ValueError if
    empty on all ranks."""
    fdim = mesh.topology.dim - 1
    mesh.topology.create_connectivity(fdim, mesh.topology.dim)
    if isinstance(where, np.ndarray):
        facets = np.asarray(where, dtype=np.int32)
    else:
        facets = dmesh.locate_entities_boundary(mesh, fdim, boundary_marker(mesh, where))
    if mesh.comm.allreduce(len(facets), MPI.SUM) == 0:
        raise ValueError(f"boundary part {where!r} contains no facet of the mesh")
    return facets


def boundary_measure(mesh, where: Where, metadata=None):
    """ufl ds restricted to the boundary part `where` (e.g. to integrate reactions)."""
    facets = np.sort(boundary_facets(mesh, where))
    tags = dmesh.meshtags(mesh, mesh.topology.dim - 1, facets,
                          np.ones_like(facets, dtype=np.int32))
    return ufl.Measure("ds", domain=mesh, subdomain_data=tags, metadata=metadata)(1)


def evaluate_at(function, point):
    """Value of `function` at a physical point, identical on all ranks."""
    mesh = function.function_space.mesh
    p = np.zeros((1, 3))
    p[0, : len(point)] = point
    tree = geometry.bb_tree(mesh, mesh.topology.dim)
    cells = geometry.compute_colliding_cells(mesh, geometry.compute_collisions_points(tree, p), p)
    shape = function.ufl_shape or (1,)
    value = np.zeros(int(np.prod(shape)))
    found = 0.0
    if len(cells.links(0)) > 0:
        value = function.eval(p, cells.links(0)[:1]).reshape(-1)
        found = 1.0
    # a point on a partition boundary is found by several ranks: average their (equal) values
    count = mesh.comm.allreduce(found, MPI.SUM)
    if count == 0:
        raise ValueError(f"point {tuple(point)} lies outside the mesh")
    return mesh.comm.allreduce(found * value, MPI.SUM) / count


# --------------------------------------------------------------------------------------------
# The solver
# --------------------------------------------------------------------------------------------
class MechanicsSolver:
    """Newton (PETSc SNES) solver for the quasi-static finite-elasticity problem.

    fibre, sheet: the reference fibre and sheet directions as UFL-usable values on `mesh` (a
    Constant or a vector Function, e.g. a Microstructure's f0 and s0, unit length), or plain
    vectors (normalised into Constants)."""

    def __init__(self, mesh, material: CardiacMaterial, fibre, sheet=None, bcs=(), loads=(),
                 active_tension=None, petsc_options=None, degree=1, quadrature_degree=None,
                 max_halvings=3, reuse_jacobian=False, stale_max_it=6, extrapolate=False,
                 keep_unfolded=False, linear_solver: LinearSolver | None = None,
                 inertia: Inertia | None = None, viscosity: Viscosity | None = None):
        self._check_arguments(mesh, material, degree, max_halvings, stale_max_it)
        self._check_rates(inertia, viscosity)
        self.inertia, self.viscosity = inertia, viscosity
        # the default stays the direct solve of the callers that name none
        self.linear_solver = linear_solver if linear_solver is not None else \
            LinearSolver(kind="direct")
        self.mesh = mesh
        self.material = material
        self.max_halvings = max_halvings
        self.reuse_jacobian = bool(reuse_jacobian)
        self.extrapolate = bool(extrapolate)
        self.stale_max_it = stale_max_it
        self.jacobian_builds = 0
        self.krylov_iterations = 0     # linear iterations of all solves (1 a solve if direct)
        u_form, p_form = self._make_spaces(degree)
        self.a0 = self._direction(fibre, "fibre")
        self.t0 = None if sheet is None else self._direction(sheet, "sheet")
        q = quadrature_degree if quadrature_degree is not None else 2 * degree
        # Load ramp: effective load = last converged + s (target - last converged).
        self._s = fem.Constant(mesh, PETSc.ScalarType(1.0))
        # with inertia the loads act at n+1-alpha_f: last + (1 - alpha_f) s (target - last)
        self._s_loads = self._s if inertia is None else \
            (1.0 - inertia.scheme.alpha_f) * self._s
        self._Ta_expr = self._make_active_tension(active_tension, u_form, q)
        self.springs = [spec for spec in bcs if isinstance(spec, Spring)]
        pressures = self._make_pressures(loads, q)
        self.bcs = [bc for spec in bcs if not isinstance(spec, Spring)
                    for bc in self._dirichlet(spec)]
        self._make_forms(u_form, p_form, pressures, q)
        self._make_algebra(petsc_options)
        self.keep_unfolded = bool(keep_unfolded)
        self._det_F = None
        if self.keep_unfolded:
            self._det_F = self._make_det_F(u_form, q)
            self.snes.setLineSearchPreCheck(self._unfolding_precheck)

    # -- construction, in order ------------------------------------------------------------------
    @staticmethod
    def _check_rates(inertia, viscosity):
        if inertia is not None and not isinstance(inertia, Inertia):
            raise ValueError(f"inertia must be an Inertia, got {type(inertia).__name__}")
        if viscosity is not None:
            if not isinstance(viscosity, Viscosity):
                raise ValueError(f"viscosity must be a Viscosity, got {type(viscosity).__name__}")
            if inertia is None and viscosity.dt is None:
                raise ValueError("a quasi-static Viscosity needs dt (ms) for its strain rate "
                                 "(E(u) - E(u_prev))/dt")

    @staticmethod
    def _check_arguments(mesh, material, degree, max_halvings, stale_max_it):
        if not isinstance(material, CardiacMaterial):
            raise ValueError(f"material must be a CardiacMaterial, got {type(material).__name__}")
        if not (isinstance(degree, int) and degree >= 1):
            raise ValueError(f"degree must be an integer >= 1, got {degree!r}")
        if not (isinstance(max_halvings, int) and max_halvings >= 0):
            raise ValueError(f"max_halvings must be an integer >= 0, got {max_halvings!r}")
        if not (isinstance(stale_max_it, int) and stale_max_it >= 1):
            raise ValueError(f"stale_max_it must be an integer >= 1, got {stale_max_it!r}")
        if material.needs_pressure:
            # Q_k - Q_(k-1) is inf-sup stable for k >= 2; Q1 - Q0 is not (pressure modes)
            if degree < 2:
                raise ValueError("Incompressible needs degree >= 2 (Taylor-Hood Q_k-Q_(k-1)), "
                                 f"got degree={degree}")
        if degree < mesh.geometry.cmap.degree:
            raise ValueError(f"degree {degree} < the mesh's geometry degree "
                             f"{mesh.geometry.cmap.degree}: a displacement of lower degree than "
                             "a curved mesh cannot move it rigidly")
        if mesh.topology.dim != mesh.geometry.dim:
            raise ValueError("MechanicsSolver needs a mesh whose topological and geometric "
                             f"dimensions agree, got {mesh.topology.dim} and {mesh.geometry.dim}")

    def _make_spaces(self, degree):
        """The unknown: vector Q_k displacement, or (u, p) Taylor-Hood when incompressible.
        Returns the displacement and pressure as the forms see them (p None if not mixed)."""
        mesh, gdim = self.mesh, self.mesh.geometry.dim
        self._mixed = self.material.needs_pressure
        if self._mixed:
            cell = mesh.basix_cell()
            self.W = fem.functionspace(mesh, basix.ufl.mixed_element([
                basix.ufl.element("Lagrange", cell, degree, shape=(gdim,)),
                basix.ufl.element("Lagrange", cell, degree - 1)]))
            self._w = fem.Function(self.W)          # the unknown (u, p) Newton solves for
            self.V, u_map = self.W.sub(0).collapse()
            self.Q, p_map = self.W.sub(1).collapse()
            self._u_map, self._p_map = np.asarray(u_map), np.asarray(p_map)
            self.u = fem.Function(self.V, name="displacement")
            self.p = fem.Function(self.Q, name="pressure")
            self._Vu = self.W.sub(0)                # where displacement BCs act
            return ufl.split(self._w)
        self.V = fem.functionspace(mesh, ("Lagrange", degree, (gdim,)))
        self.u = fem.Function(self.V, name="displacement")
        self.W, self.Q, self.p = None, None, None
        self._Vu = self.V
        self._w = self.u
        return self.u, None

    def _make_active_tension(self, active_tension, u_form, q):
        """The ramped T_A the stress uses: zero, a Function on this mesh, or T_A(u) (UFL)."""
        mesh = self.mesh
        self._Ta_interp = None
        self._Ta_last = None      # the last accepted T_A (state), where there is one
        if active_tension is None:
            self.active_tension = None
            return fem.Constant(mesh, PETSc.ScalarType(0.0))
        if callable(active_tension) and not isinstance(active_tension, fem.Function):
            # T_A(u) as a UFL expression of the displacement (e.g. Land's velocity-dependent
            # tension solved implicitly with the mechanics); Newton sees dT_A/du. The last
            # converged T_A is kept at the residual's quadrature points, where the ramp acts.
            self.active_tension = None
            Ta_target = active_tension(u_form)
            if not (isinstance(Ta_target, ufl.core.expr.Expr) and Ta_target.ufl_shape == ()):
                raise ValueError("a callable active_tension must return a scalar UFL expression")
            Vq = fem.functionspace(mesh, basix.ufl.quadrature_element(
                mesh.basix_cell(), value_shape=(), degree=q))
            self._Ta_last = fem.Function(Vq)  # the unloaded reference state has T_A = 0
            self._Ta_interp = jit.expression(Ta_target, Vq.element.interpolation_points())
            return self._Ta_last + self._s_loads * (Ta_target - self._Ta_last)
        V_ta = active_tension.function_space
        if V_ta.mesh is not mesh or active_tension.ufl_shape != ():
            raise ValueError("active_tension must be a scalar dolfinx Function on the "
                             "mechanics mesh")
        self.active_tension = active_tension
        self._Ta_last = fem.Function(V_ta)  # the unloaded reference state has T_A = 0
        return self._Ta_last + self._s_loads * (active_tension - self._Ta_last)

    def _make_pressures(self, loads, q):
        """Follower pressures, each on its own facet tag: [(ramped p, ds(tag))]. The springs'
        parts get the tags after them (self._spring_ds): dolfinx 0.9 takes one facet tagging
        per form, so loaded and sprung parts must not share facets."""
        mesh = self.mesh
        tag_facets = []
        self.pressures, self._p_last = [], []
        for k, load in enumerate(loads):
            if not isinstance(load, Pressure):
                raise ValueError(f"loads must be Pressure specs, got {type(load).__name__}")
            self.pressures.append(fem.Constant(mesh, PETSc.ScalarType(load.value)))
            self._p_last.append(fem.Constant(mesh, PETSc.ScalarType(0.0)))
            tag_facets.append((k + 1, boundary_facets(mesh, load.where)))
        n_p = len(tag_facets)
        for k, spec in enumerate(self.springs):
            tag_facets.append((n_p + k + 1, boundary_facets(mesh, spec.where)))
        self._spring_ds, self._pressure_ds = [], []
        if not tag_facets:
            return []
        facets = np.concatenate([f for _, f in tag_facets])
        values = np.concatenate([np.full(len(f), k, dtype=np.int32) for k, f in tag_facets])
        if len(np.unique(facets)) != len(facets):
            raise ValueError("boundary parts of pressures and springs overlap (share facets); "
                             "give each facet one load or spring")
        order = np.argsort(facets)
        tags = dmesh.meshtags(mesh, mesh.topology.dim - 1, facets[order], values[order])
        ds = ufl.Measure("ds", domain=mesh, subdomain_data=tags,
                         metadata={"quadrature_degree": q})
        self._spring_ds = [ds(n_p + k + 1) for k in range(len(self.springs))]
        self._pressure_ds = [ds(k + 1) for k in range(n_p)]
        return [(p_last + self._s_loads * (p - p_last), ds(k + 1))
                for k, (p, p_last) in enumerate(zip(self.pressures, self._p_last))]

    def _make_forms(self, u_form, p_form, pressures, q):
        """Residual and consistent Jacobian (forms/mechanics.py; with inertia or viscosity
        their terms, forms/dynamics.py, forms/viscosity.py), compiled."""
        dx = ufl.Measure("dx", domain=self.mesh, metadata={"quadrature_degree": q})
        material, Ta = self.material, self._Ta_expr
        if self._mixed:
            v, q_test = ufl.TestFunctions(self.W)
        else:
            v, u_form = ufl.TestFunction(self.V), self.u
        # the last converged unknown, read by the dashpots, the viscous rate and the
        # integrator (set before each solve)
        self._u_last = fem.Function(self._w.function_space)
        u_prev = ufl.split(self._u_last)[0] if self._mixed else self._u_last
        u_mom, velocity, rate_terms = self._rate_terms(u_form, u_prev, v, dx)
        if self._mixed:
            # J = 1 at the end of the step u_{n+1}, the momentum at u_mom (module docstring)
            self.residual_form = weak.incompressible_residual(
                u_mom, p_form, v, q_test, material, self.a0, self.t0, Ta, pressures, dx,
                constrained_u=u_form)
        else:
            self.residual_form = weak.residual(u_mom, v, material, self.a0, self.t0, Ta,
                                               pressures, dx)
        if rate_terms is not None:
            self.residual_form += rate_terms
        springs = self._spring_terms(u_mom, v, u_prev, velocity)
        if springs is not None:
            self.residual_form += springs
        self._u_form, self._v_u, self._u_mom = u_form, v, u_mom
        self.jacobian_form = weak.jacobian(self.residual_form, self._w,
                                           ufl.TrialFunction(self._w.function_space))
        self._F = jit.form(self.residual_form)
        self._J = jit.form(self.jacobian_form)

    def _rate_terms(self, u, u_prev, v, dx):
        """(the displacement of the momentum terms, the velocity of the dashpots or None, the
        inertia and viscous terms or None): u and None quasi-statically, the generalized-alpha
        u_{n+1-alpha_f} and v_{n+1-alpha_f} with inertia."""
        self._integrator = None
        u_mom, velocity, terms = u, None, None
        if self.inertia is not None:
            self._integrator = GeneralizedAlphaState(self.V, self.inertia, u, u_prev)
            u_mom, velocity = self._integrator.step.u_f, self._integrator.step.v_f
            terms = self._integrator.inertia_term(v, dx)
        if self.viscosity is not None:
            eta = fem.Constant(self.mesh, PETSc.ScalarType(self.viscosity.eta))
            F = kinematics.deformation_gradient(u_mom)
            if velocity is not None:
                E_dot = viscous.strain_rate(F, velocity)
            else:   # dt a Constant, as the dashpots': one compiled form for any step
                dt = fem.Constant(self.mesh, PETSc.ScalarType(self.viscosity.dt))
                E_dot = viscous.backward_strain_rate(u, u_prev, dt)
            term = viscous.viscous_residual(eta, F, E_dot, v, dx)
            terms = term if terms is None else terms + term
        return u_mom, velocity, terms

    def _spring_terms(self, u, v, u_prev, velocity=None):
        """The Robin springs' residual terms (forms.boundary.robin_spring), each on its own
        facet tag; None without springs. velocity: the dashpots' (the integrator's), else
        (u - u_prev)/dt."""
        from emsolver_forms.boundary import robin_spring

        mesh = self.mesh
        if not self.springs:
            return None
        out = 0
        for k, spec in enumerate(self.springs):
            k_c = fem.Constant(mesh, PETSc.ScalarType(spec.stiffness))
            eta = dt = None
            if spec.dashpot > 0:
                eta = fem.Constant(mesh, PETSc.ScalarType(spec.dashpot))
                if velocity is None:
                    dt = fem.Constant(mesh, PETSc.ScalarType(spec.dt))
            out += robin_spring(k_c, u, v, self._spring_ds[k], direction=spec.direction, eta=eta,
                                u_prev=u_prev, dt=dt, velocity=velocity, current=spec.current)
        return out

    def _make_algebra(self, petsc_options):
        """Vectors, the matrix, the Newton history and the SNES."""
        self._b = dolfinx.fem.petsc.create_vector(self._F)
        self._A = dolfinx.fem.petsc.create_matrix(self._J)
        self._x = self._b.duplicate()
        self._x0 = self._b.duplicate()
        # states of the unknown (u, or (u, p) when mixed); _u_last (the last converged one)
        # is made with the forms, which read it (the dashpots)
        self._u_hist = fem.Function(self._w.function_space)  # converged one solve before
        self._u_sub = fem.Function(self._w.function_space)   # the last converged sub-step
        self._hist_valid = False
        self.snes = self._create_snes(petsc_options)

    # ----------------------------------------------------------------------------------------
    def _direction(self, d, name):
        if isinstance(d, (fem.Function, fem.Constant)):
            if d.ufl_shape != (self.mesh.geometry.dim,):
                raise ValueError(f"{name} must have shape ({self.mesh.geometry.dim},), got "
                                 f"{d.ufl_shape}")
            return d  # the caller provides a unit field
        d = np.asarray(d, dtype=float)
        if d.shape != (self.mesh.geometry.dim,) or not np.linalg.norm(d) > 0:
            raise ValueError(f"{name} must be a non-zero vector of length "
                             f"{self.mesh.geometry.dim}, got {d.tolist()}")
        return fem.Constant(self.mesh, PETSc.ScalarType(d / np.linalg.norm(d)))

    def _dirichlet(self, spec):
        fdim = self.mesh.topology.dim - 1
        gdim = self.mesh.geometry.dim
        if isinstance(spec, Fixed):
            value = np.zeros(gdim) if spec.value is None else np.asarray(spec.value, float)
            if value.shape != (gdim,):
                raise ValueError(f"Fixed value must have length {gdim}, got {spec.value}")
            return [self._bc(self._Vu, fdim, boundary_facets(self.mesh, spec.where),
                             value.astype(PETSc.ScalarType))]
        if isinstance(spec, Roller):
            self._check_component(spec.component)
            return [self._bc(self._Vu.sub(spec.component), fdim,
                             boundary_facets(self.mesh, spec.where), PETSc.ScalarType(spec.value))]
        if isinstance(spec, PinnedPoint):
            point = np.asarray(spec.point, float)
            if point.shape != (gdim,):
                raise ValueError(f"PinnedPoint needs {gdim} coordinates, got {spec.point}")
            lo, hi = _bounding_box(self.mesh)
            tol = 1e-8 * float(np.max(hi - lo))
            vertices = dmesh.locate_entities(
                self.mesh, 0, lambda x: np.linalg.norm(x[:gdim].T - point, axis=1) < tol)
            if self.mesh.comm.allreduce(len(vertices), MPI.SUM) == 0:
                raise ValueError(f"PinnedPoint {tuple(point)} is not a vertex of the mesh")
            comps = range(gdim) if spec.components is None else spec.components
            bcs = []
            for c in comps:
                self._check_component(c)
                bcs.append(self._bc(self._Vu.sub(c), 0, vertices, PETSc.ScalarType(0.0)))
            return bcs
        raise ValueError(f"unknown boundary condition spec {spec!r}")

    def _bc(self, V, dim, entities, value):
        """Constant Dirichlet value on the dofs of (sub-)space V on the entities."""
        if not self._mixed:
            return fem.dirichletbc(value, fem.locate_dofs_topological(V, dim, entities), V)
        # a sub-space of the mixed space: dolfinx wants the value as a Function on the
        # collapsed sub-space, and the dofs in both numberings
        Vc, _ = V.collapse()
        g = fem.Function(Vc)
        g.x.array.reshape(-1, Vc.dofmap.index_map_bs)[:] = value
        dofs = fem.locate_dofs_topological((V, Vc), dim, entities)
        return fem.dirichletbc(g, dofs, V)

    def _check_component(self, c):
        if not (isinstance(c, int) and 0 <= c < self.mesh.geometry.dim):
            raise ValueError(f"component must be 0..{self.mesh.geometry.dim - 1}, got {c!r}")

    def _create_snes(self, petsc_options):
        """The SNES with the options of the linear solver (emsolver/mechanics/linear_solver.py), the
        caller's petsc_options last; then what an iterative solve needs besides options."""
        n = self._A.getSize()[0]
        options = dict(DIRECT)
        kind = self.linear_solver.resolved(n, self._mixed)
        if (kind == "direct" and self.mesh.comm.size == 1 and not self._mixed
                and n <= SERIAL_LU_MAX_UNKNOWNS):
            options["pc_factor_mat_solver_type"] = "petsc"    # see SERIAL_LU_MAX_UNKNOWNS
        options.update(self.linear_solver.petsc_options(n, self._mixed))
        options.update(petsc_options or {})
        if options.get("pc_type") != "lu":  # an iterative solve: no factorisation package
            options.pop("pc_factor_mat_solver_type", None)
        pc_type = options.get("pc_type")
        if self._mixed and pc_type not in ("lu", "fieldsplit"):
            # AMG alone does not handle the zero pressure block
            raise ValueError("Incompressible needs a direct solve (pc_type lu) or the Schur "
                             f"fieldsplit of an iterative one, got pc_type={pc_type!r}")
        snes = PETSc.SNES().create(self.mesh.comm)
        # A prefix never reused in this process: the options stay in PETSc's database until
        # the solver dies (fieldsplit's sub-solvers read theirs at their first set-up), and a
        # prefix made from id(self) let a later solver at a recycled address inherit them.
        prefix = f"emsolver_mechanics_{next(_SNES_PREFIXES)}_"
        snes.setOptionsPrefix(prefix)
        opts = PETSc.Options()
        for key, value in options.items():
            opts[prefix + key] = "" if value is None else value
        weakref.finalize(self, _forget_options, [prefix + key for key in options])
        snes.setFunction(self._assemble_residual, self._b)
        snes.setJacobian(self._assemble_jacobian, self._A)
        snes.setFromOptions()
        self._max_it = snes.getTolerances()[3]
        self._rebuild = True
        self._jac_mode, self._built_this_solve = "every", False
        snes.setConvergenceHistory(reset=True)
        self._split = None    # what an iterative solve keeps alive (index sets, modes)
        if pc_type == "fieldsplit":
            self._split = configure_iterative(snes.getKSP(), self._A, self.W, self._u_map,
                                              self._p_map, self.schur_modulus)
        elif pc_type in ("gamg", "hypre"):
            self._split = configure_iterative(snes.getKSP(), self._A, self.V)
        return snes

    @property
    def schur_modulus(self) -> float:
        """The modulus (kPa) that scales the Schur preconditioner -M_p / mu: the law's shear modulus,
        plus the augmentation kappa of Incompressible, whose kappa (div u)(div v) in the tangent
        is a grad-div term, so S ~ -M_p / (mu + kappa) (the augmented-Lagrangian
        preconditioner of Benzi & Olshanskii 2006, SIAM J Sci Comput 28:2095, section 3;
        benchmarks/RESULTS.md, 2026-12-22, measures the iterations either way)."""
        kappa = getattr(self.material.compressibility, "kappa", 0.0)
        return self.material.passive.shear_modulus + kappa

    @property
    def linear_solver_kind(self) -> str:
        """"direct" or "iterative": how this solver's linear systems are solved."""
        return "direct" if self.snes.getKSP().getPC().getType() in ("lu", "cholesky") \
            else "iterative"

    # ----------------------------------------------------------------------------------------
    def _set_u(self, x):
        # ghosts of x are read by apply_lifting (x0), so update them too
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        x.copy(self._w.x.petsc_vec)
        self._w.x.scatter_forward()
        self._split_out()

    def _split_out(self):
        """Mixed: copy (u, p) of the unknown into solver.u and solver.p (ghosts included:
        the collapse maps cover owned and ghost dofs alike)."""
        if self._mixed:
            self.u.x.array[:] = self._w.x.array[self._u_map]
            self.p.x.array[:] = self._w.x.array[self._p_map]

    def _join_in(self):
        """Mixed: the unknown from solver.u and solver.p (which callers may have set)."""
        if self._mixed:
            self._w.x.array[self._u_map] = self.u.x.array
            self._w.x.array[self._p_map] = self.p.x.array

    def _assemble_residual(self, snes, x, b):
        self._set_u(x)
        with b.localForm() as b_local:
            b_local.set(0.0)
        dolfinx.fem.petsc.assemble_vector(b, self._F)
        dolfinx.fem.petsc.apply_lifting(b, [self._J], bcs=[self.bcs], x0=[x], alpha=-1.0)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        dolfinx.fem.petsc.set_bc(b, self.bcs, x, -1.0)

    def _assemble_jacobian(self, snes, x, A, P):
        # "keep": leave A (and so its LU factors: the PC sees an unchanged matrix) as it is;
        # "first": build it at the first iteration of this solve, then keep it
        if self._jac_mode == "keep" or (self._jac_mode == "first" and self._built_this_solve):
            return
        self._built_this_solve = True
        self._set_u(x)
        A.zeroEntries()
        dolfinx.fem.petsc.assemble_matrix(A, self._J, bcs=self.bcs)
        A.assemble()
        self.jacobian_builds += 1

    def _snes_solve(self, mode, max_it):
        # mode (see _assemble_jacobian): "every" iteration (Newton), "first", or "keep"
        self._jac_mode, self._built_this_solve = mode, False
        self.snes.setTolerances(max_it=max_it)
        # (a PETSc error is not caught here: raised on one rank only, catching it would let
        # that rank run ahead of the others, which then wait in a collective for ever)
        self.snes.solve(None, self._x)
        self.krylov_iterations += self.snes.getLinearSolveIterations()
        return self.snes.getConvergedReason(), self.snes.getIterationNumber()

    def _newton(self):
        self._w.x.petsc_vec.copy(self._x)
        max_it = self._max_it
        if not self.reuse_jacobian:
            reason, its = self._snes_solve("every", max_it)
            self._set_u(self._x)
            return reason, its
        # Modified Newton, in stages, each allowed stale_max_it iterations: the kept Jacobian
        # (if there is one and no rebuild was asked for), then one built at the first iterate
        # and kept, then full Newton for what is left. A stage that diverged (not merely
        # slow) hands its successor the initial guess, not its iterate. Without the last
        # stage a first solve from the unloaded state converged only linearly with the
        # first Jacobian and diverged on a thin LV wall (0.5 kPa, LDRB fibres, P2).
        self._x.copy(self._x0)
        stages = ("first", "every")
        if self.jacobian_builds > 0 and not self._rebuild:
            stages = ("keep",) + stages
        its, reason = 0, PETSc.SNES.ConvergedReason.DIVERGED_MAX_IT
        for k, mode in enumerate(stages):
            last = k == len(stages) - 1
            budget = max_it - its if last else min(self.stale_max_it, max_it - its)
            if budget <= 0:
                break
            if its and reason != PETSc.SNES.ConvergedReason.DIVERGED_MAX_IT:
                self._x0.copy(self._x)              # went astray: restart from the guess
            reason, more = self._snes_solve(mode, budget)
            its += more
            if reason > 0:
                break
        self._rebuild = its > self.stale_max_it // 2
        self._set_u(self._x)
        return reason, its

    def solve(self, t=None, step=None) -> SolveInfo:
        """Solve for u at the current loads, from the current u.

        t, step: only used to name the failure in `MechanicsDivergence`."""
        self.begin_loads()
        w = self._w   # the unknown: u itself, or (u, p) when mixed
        iterations, builds, krylov = 0, self.jacobian_builds, self.krylov_iterations
        w.x.array[:] = self._u_last.x.array
        if self.extrapolate and self._hist_valid:
            # linear predictor u^n + (u^n - u^{n-1}): its residual is second order in the
            # step, so Newton starts ~100x closer than from u^n
            w.x.array[:] += self._u_last.x.array - self._u_hist.x.array
        # Adaptive continuation in the load fraction s (0 -> 1): a failed sub-step is retried
        # from the last converged one at half the size, down to 2^-max_halvings; a sub-step
        # that took at most EASY_ITERATIONS Newton iterations doubles the next one.
        done, ds, substeps = 0.0, 1.0, 0
        smallest = 2.0 ** -self.max_halvings
        while True:
            trial = 1.0 if done + ds >= 1.0 - 1e-12 else done + ds
            self._s.value = trial
            reason, its = self._newton()
            iterations += its
            if reason > 0:
                substeps += 1
                done = trial
                if done == 1.0:
                    self.accept_loads()
                    fnorms, _ = self.snes.getConvergenceHistory()
                    return SolveInfo(iterations, reason, _reason_name(reason), substeps,
                                     tuple(float(f) for f in fnorms),
                                     self.jacobian_builds - builds,
                                     self.krylov_iterations - krylov)
                self._u_sub.x.array[:] = w.x.array
                if its <= EASY_ITERATIONS:
                    ds *= 2.0
                continue
            ds *= 0.5
            if ds < smallest * (1.0 - 1e-12):
                break
            w.x.array[:] = (self._u_sub if done > 0.0 else self._u_last).x.array
        self.restart_loads()
        self._s.value = 1.0
        raise MechanicsDivergence(
            f"mechanics Newton diverged ({_reason_name(reason)}) at t={t}, step={step}, "
            f"at load fraction {done:.6g} with sub-steps down to {smallest:.3g} of the load")

    # -- public pieces of a Newton solve (used by circulation/constrained.py) ------------------
    @property
    def unknown(self) -> fem.Function:
        """The Function Newton solves for: u, or the mixed (u, p) when incompressible."""
        return self._w

    @property
    def displacement_in_forms(self):
        """The displacement as the forms see it: u, or ufl.split(unknown)[0] when mixed (so a
        derivative with respect to `unknown` sees it)."""
        return self._u_form

    def assemble_residual(self, x: PETSc.Vec, b: PETSc.Vec) -> None:
        """b = R(x) at the current loads, the Dirichlet rows holding x - g (SNES's convention:
        the Newton update is x - K^-1 b). Sets the unknown (and u, p) to x."""
        self._assemble_residual(None, x, b)

    def assemble_jacobian(self, x: PETSc.Vec, A: PETSc.Mat | None = None) -> PETSc.Mat:
        """K = dR/dx at x (Dirichlet rows identity), in the matrix the SNES's KSP factors or
        in A (from `create_matrix`)."""
        self._jac_mode = "every"
        A = self._A if A is None else A
        self._assemble_jacobian(None, x, A, A)
        return A

    def create_matrix(self) -> PETSc.Mat:
        """A matrix of K's layout and sparsity, apart from the SNES's."""
        return self._A.duplicate()

    def create_vector(self) -> PETSc.Vec:
        """A vector of the unknown's layout (ghosted)."""
        return self._b.duplicate()

    def pressure_load_form(self, k: int = 0):
        """The compiled form of dR/dp_k: the follower-pressure term of load k at unit pressure,
        int J F^-T N . v dA over its part (forms.boundary.follower_pressure), unramped."""
        from emsolver_forms.boundary import follower_pressure
        if not 0 <= k < len(self._pressure_ds):
            raise ValueError(f"pressure_load_form: no load {k} (the solver has "
                             f"{len(self._pressure_ds)})")
        # on the configuration the residual's pressures act on (u_{n+1-alpha_f} with inertia)
        return jit.form(follower_pressure(1.0, self._u_mom, self._v_u, self._pressure_ds[k]))

    def zero_constrained_rows(self, vec: PETSc.Vec) -> None:
        """Zero the entries of `vec` at the Dirichlet dofs (owned; ghosts are not updated)."""
        dolfinx.fem.petsc.set_bc(vec, self.bcs, vec, 0.0)

    def begin_loads(self) -> None:
        """Start a solve: take solver.u (and p) as the unknown and remember it as the last
        converged state (the ramp's and the dashpots' starting point)."""
        self._join_in()
        self._u_last.x.array[:] = self._w.x.array

    def restart_loads(self) -> None:
        """Back to the state `begin_loads` remembered (after a failed try)."""
        self._w.x.array[:] = self._u_last.x.array
        self._split_out()

    def set_load_fraction(self, s: float) -> None:
        """The load ramp: effective T_A and pressures = last accepted + s (target - last)."""
        self._s.value = float(s)

    def accept_loads(self) -> None:
        """The current state and loads become the last converged ones (end of a solve)."""
        self._accept_loads()
        if self._integrator is not None:       # v_{n+1}, a_{n+1} from u_{n+1} and u_n
            if self._mixed:
                u_next, u_n = self._w.x.array[self._u_map], self._u_last.x.array[self._u_map]
            else:
                u_next, u_n = self._w.x.array, self._u_last.x.array
            self._integrator.advance(u_next, u_n)
        self._u_hist.x.array[:] = self._u_last.x.array
        self._hist_valid = True

    def hold_pressure(self, k: int, value: float) -> None:
        """Set load k's pressure to `value` outside the ramp (its last accepted value too), for
        a solve in which the pressure is an unknown rather than a load."""
        self.pressures[k].value = value
        self._p_last[k].value = value

    def unfolding_step_length(self, x: PETSc.Vec, y: PETSc.Vec, max_halvings: int = 30) -> float:
        """The largest alpha in 1, 1/2, 1/4, ... with det F > 0 at every quadrature point of
        x - alpha y (the Newton update), over all ranks (module docstring)."""
        if self._det_F is None:
            raise RuntimeError("unfolding_step_length needs MechanicsSolver(keep_unfolded=True)")
        alpha = 1.0
        for _ in range(max_halvings):
            if self._smallest_det_F(x, y, alpha) > 0.0:
                break
            alpha *= 0.5
        return alpha

    def _make_det_F(self, u_form, q):
        """det F of a trial unknown at the forms' quadrature points (for keep_unfolded)."""
        mesh = self.mesh
        trial = fem.Function(self._w.function_space)
        u = ufl.split(trial)[0] if self._mixed else trial
        Vq = fem.functionspace(mesh, basix.ufl.quadrature_element(
            mesh.basix_cell(), value_shape=(), degree=q))
        det_F = fem.Function(Vq)
        expr = jit.expression(ufl.det(kinematics.deformation_gradient(u)),
                              Vq.element.interpolation_points())
        return trial, det_F, expr

    def _smallest_det_F(self, x, y, alpha):
        trial, det_F, expr = self._det_F
        x.copy(trial.x.petsc_vec)
        trial.x.petsc_vec.axpy(-alpha, y)      # PETSc's Newton update is x - lambda y
        trial.x.scatter_forward()
        det_F.interpolate(expr)
        local = det_F.x.array.min() if det_F.x.array.size else np.inf
        return self.mesh.comm.allreduce(float(local), MPI.MIN)

    def _unfolding_precheck(self, x, y):
        alpha = self.unfolding_step_length(x, y)
        if alpha < 1.0:
            y.scale(alpha)

    # -- the state protocol (emsolver/state.py) ------------------------------------------------
    def state(self) -> dict[str, object]:
        """u (and p when mixed), the load ramp's last accepted T_A where there is a tension
        (a Q1 Function for an explicit T_A, quadrature values for T_A(u): it enters the
        residual as Ta_last + s (T_A - Ta_last), which at s = 1 equals T_A only to round-off)
        and the last accepted pressures (0-d arrays, one per load)."""
        out = {"u": self.u}
        if self._mixed:
            out["p"] = self.p
        if self._Ta_last is not None:
            out["Ta_last"] = self._Ta_last
        for k, p_last in enumerate(self._p_last):
            out[f"p_last{k}"] = p_last.value
        if self._integrator is not None:
            out["velocity"] = self.velocity
            out["acceleration"] = self.acceleration
        return out

    def invalidate(self) -> None:
        """Nothing derived from the state is kept (the kept Jacobian is history)."""

    def reset_history(self) -> None:
        """Forget what earlier solves left behind (the kept Jacobian, the predictor's history),
        so that what follows depends on the current state only: a run restarted from a
        checkpoint then repeats the uninterrupted run bit for bit."""
        self._rebuild = True
        self._hist_valid = False

    def _accept_loads(self):
        self._s.value = 1.0
        if self._Ta_interp is not None:
            self._Ta_last.interpolate(self._Ta_interp)
        elif self.active_tension is not None:
            self._Ta_last.x.array[:] = self.active_tension.x.array
        for p, p_last in zip(self.pressures, self._p_last):
            p_last.value = p.value

    @property
    def velocity(self) -> fem.Function | None:
        """v_n, the generalized-alpha velocity of the last accepted step (None without
        inertia); may be set, e.g. to an initial velocity."""
        return None if self._integrator is None else self._integrator.velocity

    @property
    def acceleration(self) -> fem.Function | None:
        """a_n (None without inertia); 0 initially, consistent with a start at rest in
        equilibrium; set it to M^-1 (f - R(u_0)) for another start."""
        return None if self._integrator is None else self._integrator.acceleration

    # ----------------------------------------------------------------------------------------
    def deformation_gradient(self):
        return kinematics.deformation_gradient(self.u)

    def stretch(self):
        """UFL expression of the fibre stretch lambda = sqrt(a0 . C a0)."""
        return kinematics.fibre_stretch(self.deformation_gradient(), self.a0)

    def first_piola(self):
        """UFL expression of P = F S at the current u (and p) and loads."""
        # self.p is None unless mixed, and first_piola takes p=None for the penalty laws
        return self.material.first_piola(self.deformation_gradient(), self.a0, self.t0,
                                         self._Ta_expr, self.p)

    def displacement_at(self, point):
        """u at a physical point, the same array on every rank."""
        return evaluate_at(self.u, point)
