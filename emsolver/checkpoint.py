"""Checkpoint/restart of a CoupledSolver: the whole state needed to continue a run as if it had
never stopped, written on N ranks and readable on M ranks.

Layout of a checkpoint folder (`path`):
    electrics.bp       (ADIOS2, adios4dolfinx) the electrical mesh in input order and, on it:
                       v; the cell-model and active-model states, lambda, dlambda/dt, the cell
                       model's stretch and the activation-map accumulators as blocked Q1
                       Functions (one block entry per state); u_e, u_e_prev, T_A and the
                       monodomain solver's copies of the deformation (when present)
    mechanics.bp       (only with mechanics) the mechanics mesh in input order; u, the implicit
                       Land tension's quadrature Functions Q1, Q2 and u_n, the load ramp's last
                       accepted tension
    checkpoint.json    t, n, sizes, state names, the tissue config, the caller's `extra`; written
                       last, its presence marks the folder complete

Rank independence: every Function is written with `write_function_on_input_mesh`, i.e. against
the mesh's *input* (original) cell numbering, and read back with `read_function` into the fresh
solver's own mesh, whose `original_cell_index` refers to the same input numbering
(`create_rectangle`/`create_box` generate the cells in one fixed order whatever the number of
ranks). That holds for quadrature spaces too (adios4dolfinx 0.9 maps them through the cell-wise
dofmap; the tests check the quadrature points land on the same physical points). Per-DOF numpy
arrays live over the owned DOFs of `solver.Ve` in DOF order, so they travel as blocked Q1
Functions, whose DOF numbering is that of Ve (checked). Each field carries its name and the time
stamp t. A `geometry` Function (the node coordinates) in each file lets `load_checkpoint` check
that the checkpoint's mesh is the solver's mesh.

History: what solvers keep from earlier steps without it being state (the cell model's cache,
the mechanics' kept Jacobian and Newton predictor) is dropped after each save
(`CoupledSolver.reset_history`), so a restart repeats the uninterrupted run bit for bit.

Crash safety: the checkpoint is written into a temporary folder beside `path` and renamed onto
`path` only once complete (checkpoint.json written last, atomically). The previous checkpoint is
moved aside to `.<name>.old` just before and removed just after; should a crash fall in between,
`load_checkpoint` and the next `save_checkpoint` fall back to it.
"""
from __future__ import annotations

import glob
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from dolfinx import fem
from mpi4py import MPI

from . import __version__
from .config import to_dict
from .iohelpers import _json_default, atomic_write_json, fsync_path

META = "checkpoint.json"
ELECTRICS = "electrics.bp"
MECHANICS = "mechanics.bp"
FORMAT = "emsolver-checkpoint"
VERSION = 1
DOF_FIELDS = ("lambda", "dlambda_dt", "cell_stretch")   # components of the "dof_fields" block
MAP_FIELDS = ("at", "rt", "v_rest")                     # components of the "maps" block
GEOMETRY_RTOL = 1e-10   # node coordinates agree to round-off (tabulation differs per partition)


# ------------------------------------------------------------------------------- helpers
def _on_root(comm: MPI.Comm, fn, *args):
    """Run fn on rank 0 and broadcast its result. An exception there is raised on every rank
    (rank 0: the original; others: the same built-in type with the same message), so that no
    rank is left waiting in a later collective call."""
    result, error, exc = None, None, None
    if comm.rank == 0:
        try:
            result = fn(*args)
        except Exception as e:  # noqa: BLE001 -- re-raised on every rank below
            exc, error = e, (type(e), str(e))
    result, error = comm.bcast((result, error) if comm.rank == 0 else None, root=0)
    if error is not None:
        if exc is not None:
            raise exc
        kind, msg = error
        if kind not in (ValueError, OSError, KeyError, TypeError, RuntimeError):
            msg, kind = f"on rank 0: {kind.__name__}: {msg}", RuntimeError
        raise kind(msg)
    return result


def _jsonable(obj):
    """obj after a JSON round trip (tuples -> lists), as stored in checkpoint.json."""
    return json.loads(json.dumps(obj))


def _blocked_space(V: fem.FunctionSpace, bs: int) -> fem.FunctionSpace:
    """Q1 with `bs` components on V's mesh; its DOF k holds entries [k*bs, (k+1)*bs)."""
    W = fem.functionspace(V.mesh, ("Lagrange", 1, (bs,)))
    same = (np.array_equal(W.dofmap.list, V.dofmap.list)
            and W.dofmap.index_map.size_local == V.dofmap.index_map.size_local)
    if not V.mesh.comm.allreduce(bool(same), op=MPI.LAND):
        raise RuntimeError("checkpoint: a blocked Q1 space does not share the scalar space's "
                           "DOF numbering; per-DOF arrays cannot be stored this way")
    return W


def _pack(V, arrays) -> fem.Function:
    """Rows of `arrays` ((bs, n_owned) or a list of n_owned arrays) into a blocked Function."""
    rows = np.atleast_2d(np.asarray(arrays, dtype=float))
    bs, n = rows.shape
    f = fem.Function(_blocked_space(V, bs))
    f.x.array[: n * bs] = rows.T.reshape(-1)
    f.x.scatter_forward()
    return f


def _unpack(f: fem.Function, n: int) -> np.ndarray:
    bs = f.function_space.dofmap.index_map_bs
    return f.x.array[: n * bs].reshape(n, bs).T


def _geometry(V: fem.FunctionSpace) -> fem.Function:
    """The node coordinates as a vector Q1 Function on V's mesh (V scalar or vector Q1)."""
    mesh = V.mesh
    gdim = mesh.geometry.dim
    X = fem.Function(fem.functionspace(mesh, ("Lagrange", 1, (gdim,))))
    X.interpolate(lambda x: x[:gdim])
    return X


def _diameter(mesh) -> float:
    x = mesh.geometry.x
    lo_local = x.min(axis=0) if len(x) else np.full(3, np.inf)
    hi_local = x.max(axis=0) if len(x) else np.full(3, -np.inf)
    lo, hi = np.empty_like(lo_local), np.empty_like(hi_local)
    mesh.comm.Allreduce(lo_local, lo, op=MPI.MIN)
    mesh.comm.Allreduce(hi_local, hi, op=MPI.MAX)
    return float(np.linalg.norm(hi - lo))


def _fsync_tree(folder: Path) -> None:
    for root, _, files in os.walk(folder):
        for name in files:
            fsync_path(os.path.join(root, name))


def _old(path: Path) -> Path:
    return path.parent / f".{path.name}.old"


def _complete(folder: Path) -> bool:
    return (folder / META).is_file()


# --------------------------------------------------------------------------- the fields
def _electrics_fields(solver, maps, for_reading: bool):
    """[(name, Function, restore)] on the electrical mesh. For writing the Functions hold the
    state; for reading they are the targets, and restore() moves the data into the solver."""
    n, Ve = solver.n_owned, solver.Ve
    el = solver.electrics
    out = [("v", el.v, None)]

    def blocked(name, rows, setter):
        f = fem.Function(_blocked_space(Ve, len(rows))) if for_reading else _pack(Ve, rows)
        out.append((name, f, (lambda: setter(_unpack(f, n))) if for_reading else None))

    def set_cell(a):
        solver.cell.states[:] = a

    def set_active(a):
        solver.active.states[:] = a

    def set_dof(a):
        solver.lam[:], solver.dlam[:], solver.cell.stretch[:] = a

    blocked("cell_states", solver.cell.states, set_cell)
    blocked("active_states", solver.active.states, set_active)
    blocked("dof_fields", [solver.lam, solver.dlam, solver.cell.stretch], set_dof)
    if maps is not None:
        def set_maps(a):
            maps.at[:], maps.rt[:], maps.v_rest[:] = a
            maps.rt_threshold = maps.repol_fraction * maps.v_rest
        blocked("maps", [maps.at, maps.rt, maps.v_rest], set_maps)
    if solver.mechanics is not None:
        out += [("T_A", solver.Ta_e, None), ("u_e", solver.u_e, None),
                ("u_e_prev", solver.u_e_prev, None)]
    if el.feedback.deforming:   # the monodomain solver's own copies of u^{n+1}, u^n
        out += [("electrics_u", el._u, None), ("electrics_u_prev", el._u_prev, None)]
    return out


def _mechanics_fields(solver):
    m = solver.mechanics
    out = [("u", m.u)]
    if getattr(solver, "implicit", None) is not None:
        imp = solver.implicit
        out += [("Q1", imp.q[0]), ("Q2", imp.q[1]), ("u_n", imp.u_n)]
    if m.active_tension is not None or getattr(solver, "implicit", None) is not None:
        # the load ramp's last accepted T_A (a Q1 Function for an explicit T_A, quadrature
        # values for the implicit one): it enters the residual as Ta_last + s (T_A - Ta_last),
        # which at s = 1 equals T_A only to round-off
        out.append(("Ta_last", m._Ta_last))
    return out


def _field_names(solver, maps) -> dict:
    """{file: [field names]} that a checkpoint of this solver holds (as _write_fields writes)."""
    e = ["geometry", "v", "cell_states", "active_states", "dof_fields"]
    e += ["maps"] if maps is not None else []
    e += ["T_A", "u_e", "u_e_prev"] if solver.mechanics is not None else []
    e += ["electrics_u", "electrics_u_prev"] if solver.electrics.feedback.deforming else []
    names = {ELECTRICS: e}
    if solver.mechanics is not None:
        names[MECHANICS] = ["geometry"] + [f[0] for f in _mechanics_fields(solver)]
    return names


def _describe(solver, maps) -> dict:
    """What a checkpoint of this solver contains and must match (JSON-able, rank-independent)."""
    cfg = solver.cfg
    d = {"tissue": _jsonable(to_dict(cfg.tissue)),
         # t = n dt in CoupledSolver.step, and dlambda/dt, Q and the deformation rate use
         # mechanics_every * dt: a restart must keep both.
         "case": {"dt": float(cfg.case.dt), "mechanics_every": int(cfg.case.mechanics_every)},
         "cell": {"model": cfg.cell.model, "num_states": int(len(solver.cell.states)),
                  "state_names": list(getattr(solver.cell, "state_names", []))},
         "active": {"model": cfg.active.model, "num_states": int(len(solver.active.states)),
                    "state_names": list(solver.active.state_names)},
         "electrics": {"dofs": int(solver.Ve.dofmap.index_map.size_global),
                       "cells": int(solver.mesh_e.topology.index_map(
                           solver.mesh_e.topology.dim).size_global),
                       "deforming": bool(solver.electrics.feedback.deforming)},
         "mechanics": None}
    if solver.mechanics is not None:
        tdim = solver.mesh_m.topology.dim
        d["mechanics"] = {
            "dofs": int(solver.mechanics.V.dofmap.index_map.size_global),
            "cells": int(solver.mesh_m.topology.index_map(tdim).size_global),
            "implicit": getattr(solver, "implicit", None) is not None,
            "explicit_tension": solver.mechanics.active_tension is not None,
            "pressures": len(solver.mechanics._p_last)}
    return d


def _differences(stored: dict, here: dict, prefix: str = "") -> list[str]:
    """'key: checkpoint X, solver Y' for every leaf that differs."""
    if isinstance(stored, dict) and isinstance(here, dict):
        out = []
        for k in sorted(set(stored) | set(here)):
            key = f"{prefix}.{k}" if prefix else str(k)
            if k not in stored:
                out.append(f"{key}: not in checkpoint, solver {here[k]!r}")
            elif k not in here:
                out.append(f"{key}: checkpoint {stored[k]!r}, not in solver")
            else:
                out += _differences(stored[k], here[k], key)
        return out
    if stored != here:
        return [f"{prefix}: checkpoint {stored!r}, solver {here!r}"]
    return []


# --------------------------------------------------------------------------------- save
def save_checkpoint(path, solver, maps=None, extra: dict | None = None) -> Path:
    """Collective. Write the full state of `solver` (a CoupledSolver) and, if given, of the
    ActivationMaps `maps` to the folder `path`, replacing an earlier checkpoint there only once
    the new one is complete. `extra` (JSON-able; e.g. the config text, probe positions) is stored
    with t and n and handed back by load_checkpoint. Returns path."""
    import adios4dolfinx as a4

    path = Path(path)
    comm = solver.comm
    if maps is not None and not comm.allreduce(maps.num_points == solver.n_owned, op=MPI.LAND):
        raise ValueError(f"save_checkpoint: the maps have {maps.num_points} points, the solver "
                         f"{solver.n_owned} owned electrical DOFs on rank {comm.rank}")
    el = solver.electrics
    meta = {"format": FORMAT, "version": VERSION, "t": float(solver.t), "n": int(solver.n),
            "ranks": comm.size, "emsolver": __version__,
            "written": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
            "config": _jsonable(to_dict(solver.cfg)),
            "describe": _describe(solver, maps),
            "electrics_dt_u": float(el._dt_u.value) if el.feedback.deforming else None,
            "p_last": ([float(p.value) for p in solver.mechanics._p_last]
                       if solver.mechanics is not None else []),
            "maps": None if maps is None else {"at_threshold": maps.at_threshold,
                                               "repol_fraction": maps.repol_fraction},
            "blocks": {"cell_states": list(getattr(solver.cell, "state_names", [])),
                       "active_states": list(solver.active.state_names),
                       "dof_fields": list(DOF_FIELDS), "maps": list(MAP_FIELDS)},
            "fields": _field_names(solver, maps),
            "extra": {} if extra is None else extra}

    def prepare():
        try:
            json.dumps(meta, default=_json_default)   # as atomic_write_json will
        except (TypeError, ValueError) as e:
            raise ValueError(f"save_checkpoint: `extra` is not JSON-serialisable: {e}") from None
        if path.exists() and not path.is_dir():
            raise ValueError(f"save_checkpoint: {path} exists and is not a folder")
        if path.is_dir() and not _complete(path) and any(path.iterdir()):
            raise ValueError(f"save_checkpoint: {path} is a non-empty folder without {META}; "
                             f"not a checkpoint, refusing to replace it")
        if not path.exists() and _complete(_old(path)):   # a crash between the two renames
            os.rename(_old(path), path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.tmp-")
        os.chmod(tmp, 0o755)   # mkdtemp makes it private; a checkpoint is an ordinary folder
        return tmp

    tmp = Path(_on_root(comm, prepare))
    try:
        _write_fields(a4, tmp, solver, maps)
        comm.barrier()

        def finish():
            _fsync_tree(tmp)
            atomic_write_json(tmp / META, meta)
            old = _old(path)
            if old.exists():
                shutil.rmtree(old)
            if path.exists():
                os.rename(path, old)
            os.rename(tmp, path)
            fsync_path(path.parent)
            shutil.rmtree(old, ignore_errors=True)
            for stale in glob.glob(str(path.parent / f".{path.name}.tmp-*")):
                shutil.rmtree(stale, ignore_errors=True)   # from earlier interrupted saves
        _on_root(comm, finish)
    except BaseException:
        if comm.rank == 0 and tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    # The solvers' history (cached cell factors, kept Jacobian, Newton predictor) is not state:
    # dropping it here makes the run go on exactly as a restart from this checkpoint will.
    reset = getattr(solver, "reset_history", None)
    if reset is not None:
        reset()
    return path


def _write_fields(a4, folder: Path, solver, maps) -> None:
    t = float(solver.t)
    written = {}
    parts = [(ELECTRICS, solver.mesh_e, solver.Ve,
              [(n, f) for n, f, _ in _electrics_fields(solver, maps, for_reading=False)])]
    if solver.mechanics is not None:
        parts.append((MECHANICS, solver.mesh_m, solver.mechanics.V, _mechanics_fields(solver)))
    for fname, mesh, V, fields in parts:
        f = folder / fname
        a4.write_mesh_input_order(f, mesh)
        for name, func in [("geometry", _geometry(V))] + fields:
            a4.write_function_on_input_mesh(f, func, time=t, name=name)
            written.setdefault(fname, []).append(name)
    if written != _field_names(solver, maps):   # keeps the load-time check truthful
        raise RuntimeError(f"checkpoint: wrote {written}, expected {_field_names(solver, maps)}")


# --------------------------------------------------------------------------------- load
def read_checkpoint_meta(path, comm: MPI.Comm = MPI.COMM_WORLD) -> dict:
    """Collective: the checkpoint.json of the checkpoint at `path` (or of the one kept aside
    during an interrupted replacement). ValueError if there is none."""
    path = Path(path)

    def read():
        for folder in (path, _old(path)):
            if _complete(folder):
                try:
                    meta = json.loads((folder / META).read_text(encoding="utf-8"))
                except (OSError, json.JSONDecodeError) as e:
                    raise ValueError(f"load_checkpoint: cannot read {folder / META}: {e}") from None
                if meta.get("format") != FORMAT:
                    raise ValueError(f"load_checkpoint: {folder / META} is not an emsolver "
                                     f"checkpoint")
                if meta.get("version") != VERSION:
                    raise ValueError(f"load_checkpoint: {folder} has checkpoint format version "
                                     f"{meta.get('version')}, this emsolver reads {VERSION}")
                meta["folder"] = str(folder)
                return meta
        if path.is_dir():
            raise ValueError(f"load_checkpoint: {path} holds no {META} (an incomplete or no "
                             f"checkpoint)")
        raise ValueError(f"load_checkpoint: no checkpoint at {path}")
    return _on_root(comm, read)


def load_checkpoint(path, solver, maps=None) -> dict:
    """Collective. Restore the state saved by save_checkpoint into `solver` (a CoupledSolver built
    from the run's config, on any number of ranks) and `maps` (an ActivationMaps over the
    solver's owned electrical DOFs) in place; t and n included. Returns the `extra` dict saved
    with it (numpy arrays in it come back as lists).

    Must match, else one ValueError naming every difference, raised before the solver is
    touched: the tissue section of the config, case.dt and case.mechanics_every, the cell and
    active models and their numbers of states, mechanics on/off and its kind of active tension,
    the global mesh sizes, the node coordinates, the files and fields. May differ (a restart can
    change the protocol): t_end, stimuli, regions, scenario switches that add no state,
    conductivities, solver tolerances, outputs.
    """
    import adios4dolfinx as a4

    comm = solver.comm
    meta = read_checkpoint_meta(path, comm)
    folder = Path(meta["folder"])
    diffs = _differences(meta["describe"], _jsonable(_describe(solver, maps)))
    if maps is not None:
        if meta["maps"] is None:
            diffs.append("maps: not in checkpoint, but maps were given to restore")
        elif not comm.allreduce(maps.num_points == solver.n_owned, op=MPI.LAND):
            diffs.append("maps: their number of points is not the solver's owned DOF count")
    if diffs:
        raise ValueError(f"load_checkpoint: {folder} does not match this solver: "
                         + "; ".join(diffs))
    stored = meta.get("fields", {})
    for fname, names in _field_names(solver, maps).items():
        lacking = [n for n in names if n not in stored.get(fname, [])]
        if lacking:
            raise ValueError(f"load_checkpoint: {folder / fname} lacks the field(s) "
                             f"{', '.join(lacking)} that this solver needs")
    files = [ELECTRICS] + ([MECHANICS] if solver.mechanics is not None else [])
    missing = _on_root(comm, lambda: [f for f in files if not (folder / f).exists()])
    if missing:
        raise ValueError(f"load_checkpoint: {folder} lacks {', '.join(missing)}")
    t = float(meta["t"])

    def read(fname, func, name):
        try:
            a4.read_function(folder / fname, func, time=t, name=name)
        except KeyError as e:
            raise ValueError(f"load_checkpoint: {folder / fname}: field {name!r} at t = {t} "
                             f"missing ({e})") from None

    # The meshes must be the same (to round-off: coordinates are tabulated per partition).
    checks = [(ELECTRICS, solver.Ve)]
    if solver.mechanics is not None:
        checks.append((MECHANICS, solver.mechanics.V))
    for fname, V in checks:
        X = _geometry(V)
        ref = X.x.array.copy()
        read(fname, X, "geometry")
        err = comm.allreduce(float(np.max(np.abs(X.x.array - ref), initial=0.0)), op=MPI.MAX)
        if not err <= GEOMETRY_RTOL * _diameter(V.mesh):
            raise ValueError(f"load_checkpoint: the mesh in {folder / fname} differs from the "
                             f"solver's (node coordinates differ by up to {err:.3g} cm)")

    # Everything fits: read into the solver.
    for name, func, restore in _electrics_fields(solver, maps, for_reading=True):
        read(ELECTRICS, func, name)
        if restore is not None:
            restore()
    if maps is not None:
        maps.at_threshold = float(meta["maps"]["at_threshold"])
        maps.repol_fraction = float(meta["maps"]["repol_fraction"])
        maps.rt_threshold = maps.repol_fraction * maps.v_rest
    el = solver.electrics
    if el.feedback.deforming:
        el._dt_u.value = meta["electrics_dt_u"]
        el._matrix_stale = True   # the matrix depends on the restored deformation
    if solver.mechanics is not None:
        for name, func in _mechanics_fields(solver):
            read(MECHANICS, func, name)
        for p, value in zip(solver.mechanics._p_last, meta["p_last"]):
            p.value = value
    solver.t, solver.n = t, int(meta["n"])
    return meta["extra"]
