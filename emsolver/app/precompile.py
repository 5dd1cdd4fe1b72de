"""Compile emsolver's numba kernels and the default case's forms once, in parallel, before
anything runs (scripts/provision calls it after making the venv; the Dockerfile through it).

    python -m emsolver.app.precompile              # what is stale for this source and CPU
    python -m emsolver.app.precompile --force      # everything again
    python -m emsolver.app.precompile --check      # exit 1 if something is stale, compile nothing

Why: on a new machine the first run compiled the TT06 and Land kernels inside itself, ~57 of
its ~79 CPU seconds (benchmarks/RESULTS.md, "New machine"), one kernel after the other on one
core. Here each kernel is one task, the tasks run in `--jobs` processes (default: the usable
cores), longest first, and each warms its kernel through the public API on two points:
numba then files it under kernel_cache.py's content-keyed folder, checking types and CPU.
The forms task runs two steps of the default case (the demo's, on a 2 x 2 mechanics mesh: the
forms do not depend on the mesh size), which compiles its FFCx forms into the dolfinx cache
(jit.py's CPU-tagged folder for the time-stepped ones). The test suite's other form variants
compile where first used, spread over the serial pass's two workers.

Each task has a key: its kernel module's source digest (kernel_cache.source_digest, numba's
own key) or, for the forms task, forms/ and jit.py; with the numba / dolfinx versions and
the CPU (kernel_cache.cpu_tag). A task with a stamp file named after its key is skipped, so a
current cache costs one process start and no numba or dolfinx import. Stamps live in the cache they
describe: removing a cache (kernel_cache --clear, ~/.cache/fenics) makes its tasks stale.
EMSOLVER_PRECOMPILE=0 skips it in scripts/provision.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import fcntl
import hashlib
import importlib.metadata
import json
import multiprocessing
import os
import pathlib
import sys
import time

from emsolver import kernel_cache

__all__ = ["TASKS", "Task", "main", "run", "stale_tasks", "task_key"]

_PACKAGE = pathlib.Path(__file__).resolve().parents[1]    # emsolver/: Task.sources are relative to it


# --- the tasks: each compiles its kernels by calling them (in a worker process) ---------------
def tt06_pace() -> None:
    """TT06.pace (pre-pacing, single-cell studies) and the lookup-table builders."""
    import numpy as np

    from emsolver.ionic.tt06 import TT06
    TT06(2, cell_type=np.array([0, 1], dtype=np.int8)).pace(0.02, 2, record_every=1)


def tt06_godunov() -> None:
    """TT06.step_godunov (the Godunov/Strang splittings, the cell driver)."""
    from emsolver.ionic.tt06 import TT06
    TT06(2, lut=False).step_godunov(0.02)


def tt06_step() -> None:
    """TT06.step and ionic_current (the tissue's IMEX step)."""
    import numpy as np

    from emsolver.ionic.tt06 import TT06
    cell, v, out = TT06(2, lut=False), np.full(2, -85.0), np.empty(2)
    cell.step(v, 0.02, out)
    cell.ionic_current(v, out)


def torord() -> None:
    """ToR-ORd fkatp through the generated path: its kernels (step, pace), from the module
    shipped in emsolver/ionic/data/torord/generated/ (or generated, ~15 s, if that is stale)."""
    import numpy as np

    from emsolver.ionic.torord import ToRORd
    cell, v, out = ToRORd(2), np.full(2, -88.0), np.empty(2)
    cell.step(v, 0.02, out)
    cell.ionic_current(v, out)
    cell.pace(0.02, 2)


def active_models() -> None:
    """Land 2012 and Land 2017: step, tension, passive tension."""
    import numpy as np

    from emsolver.active import make_active_model
    for name in ("land2012", "land2017"):
        model, out = make_active_model(name, 2), np.empty(2)
        model.step(0.1, np.full(2, 1e-4), np.ones(2), np.zeros(2))
        model.tension(np.ones(2), out)
        if hasattr(model, "passive_tension"):
            model.passive_tension(np.ones(2), out)


def ldrb_kernels() -> None:
    """fenicsx-ldrb's kernels (it compiles them at import; fibres/ldrb.py caches them)."""
    from emsolver.fibres.ldrb import import_ldrb, ldrb_available
    if ldrb_available():
        import_ldrb()


def default_case_forms() -> None:
    """The default case's forms (the README's `make demo`): two steps of it on a 2 x 2
    mechanics mesh through run_case, outputs included (some forms are built at the first
    step or output)."""
    import tempfile

    from mpi4py import MPI

    from emsolver.app.loading import load_config
    from emsolver.app.run import run_case
    cfg = load_config(None, ["tissue.mech_cells=[2, 2]", "cell.prepace_beats=0",
                             "case.t_end=0.2", "output.plots=false"])
    with tempfile.TemporaryDirectory(prefix="emsolver-precompile-") as out:
        run_case(cfg, out, MPI.COMM_SELF, progress=False)


@dataclasses.dataclass(frozen=True)
class Task:
    name: str
    run: object                  # a module-level function (runs in a spawned process)
    cost: float                  # CPU seconds measured cold (benchmarks/RESULTS.md): longest first
    sources: tuple[str, ...]     # files (relative to emsolver/) whose digest keys the task
    cache: str                   # "numba" or "forms": where its stamp lives
    after: tuple[str, ...] = ()  # tasks whose kernels it calls (else it would compile them too)


TASKS = (
    Task("tt06.pace", tt06_pace, 31.0, ("ionic/tt06.py",), "numba"),
    Task("tt06.godunov", tt06_godunov, 29.0, ("ionic/tt06.py",), "numba"),
    Task("tt06.step", tt06_step, 14.0, ("ionic/tt06.py",), "numba"),
    Task("active", active_models, 3.0, ("active/land.py", "active/land2017.py"), "numba"),
    Task("torord", torord, 14.5, ("ionic/generated.py", "ionic/torord.py"), "numba"),
    Task("ldrb", ldrb_kernels, 5.5, ("fibres/ldrb.py",), "numba"),
    Task("forms.default_case", default_case_forms, 3.0, ("jit.py", "../forms"), "forms",
         after=("tt06.step", "active")),
)


# --- keys and stamps ---------------------------------------------------------------------------
def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "none"


def _forms_cache_dir() -> pathlib.Path:
    """dolfinx's JIT cache folder (dolfinx.jit's default: XDG_CACHE_HOME or ~/.cache, fenics),
    found without importing dolfinx."""
    xdg = os.environ.get("XDG_CACHE_HOME") or str(pathlib.Path.home() / ".cache")
    return pathlib.Path(xdg) / "fenics"


def _stamp(task: Task) -> pathlib.Path:
    """The task's stamp for its current key. The key is in the name, so checkouts of other
    sources sharing the cache keep their own stamps instead of overwriting one another's."""
    root = kernel_cache.CACHE_ROOT if task.cache == "numba" else _forms_cache_dir()
    return root / f"precompiled-{task.name}-{task_key(task)}.key"


def task_key(task: Task) -> str:
    """What the task's compiled products depend on: its sources (a folder: every .py in it),
    the compilers' versions and the CPU."""
    h = hashlib.sha256()
    for rel in task.sources:
        path = (_PACKAGE / rel).resolve()
        files = sorted(path.rglob("*.py")) if path.is_dir() else [path] if path.is_file() else []
        for f in files:
            h.update(f.name.encode())
            h.update(kernel_cache.source_digest(str(f)).encode())
    dists = ("numba", "llvmlite") if task.cache == "numba" else ("fenics-dolfinx", "fenics-ffcx",
                                                                  "fenics-basix", "fenics-ufl")
    for d in dists:
        h.update(f"{d}={_version(d)}".encode())
    h.update(f"{sys.version_info[:2]} {kernel_cache.cpu_tag()}".encode())
    return h.hexdigest()[:20]


def stale_tasks(tasks=TASKS) -> list[Task]:
    """The tasks without a stamp for their current key."""
    return [t for t in tasks if not _stamp(t).is_file()]


def _run_task(fn) -> tuple[float, float]:
    """In a worker: run one task's function; returns (wall s, CPU s of this process)."""
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def run(tasks: list[Task], jobs: int, log=print) -> dict[str, tuple[float, float]]:
    """Run `tasks` in `jobs` spawned processes, longest first, a task only once the tasks it
    names in `after` are done (if they are in the list); stamps each one that succeeds.
    Returns {name: (wall s, CPU s)}; raises RuntimeError naming the tasks that failed."""
    pending = sorted(tasks, key=lambda t: -t.cost)
    names = {t.name for t in pending}
    done, failed, times = set(), [], {}
    ctx = multiprocessing.get_context("spawn")     # no inherited MPI or numba state
    with cf.ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=ctx) as pool:
        running = {}
        while pending or running:
            for t in list(pending):
                if len(running) >= jobs:
                    break
                if all(a in done or a not in names for a in t.after):
                    running[pool.submit(_run_task, t.run)] = t
                    pending.remove(t)
            finished, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                t = running.pop(fut)
                try:
                    wall, cpu = fut.result()
                except Exception as e:       # report all failures, then raise
                    failed.append(f"{t.name}: {type(e).__name__}: {e}")
                    names.discard(t.name)    # its dependants may still run (and compile it)
                    continue
                stamp = _stamp(t)
                stamp.parent.mkdir(parents=True, exist_ok=True)
                stamp.write_text(task_key(t) + "\n")
                done.add(t.name)
                times[t.name] = (wall, cpu)
                log(f"[precompile] {t.name}: {wall:.1f} s ({cpu:.1f} s CPU)")
    if failed:
        raise RuntimeError("precompile failed: " + "; ".join(failed))
    return times


def _usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def log(msg: str) -> None:
    """Progress on stderr: stdout is scripts/provision's answer (the mode)."""
    print(msg, file=sys.stderr, flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m emsolver.app.precompile",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=_usable_cores(),
                    help="worker processes (default: the usable cores)")
    ap.add_argument("--force", action="store_true", help="run every task, stale or not")
    ap.add_argument("--check", action="store_true",
                    help="only say which tasks are stale (exit 1 if any)")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs must be >= 1, got {args.jobs}")
    if args.check:
        todo = stale_tasks()
        print("stale: " + (", ".join(t.name for t in todo) or "none"))
        return 1 if todo else 0
    if not args.force and not stale_tasks():
        return 0
    # One precompile at a time per cache (checkouts and shells provisioning together): the
    # others wait, then find the stamps current.
    kernel_cache.CACHE_ROOT.mkdir(parents=True, exist_ok=True)
    with open(kernel_cache.CACHE_ROOT / ".precompile.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        todo = list(TASKS) if args.force else stale_tasks()
        if todo:
            try:
                _compile(todo, args.jobs)
            except RuntimeError as e:     # the tasks' errors, one line each
                log(f"[precompile] {e}")
                return 1
    return 0


def _compile(todo: list[Task], jobs: int) -> None:
    log(f"[precompile] {len(todo)} task(s) on {jobs} process(es): "
        f"{', '.join(t.name for t in todo)}")
    w = time.perf_counter()
    times = run(todo, jobs, log)
    log(f"[precompile] done in {time.perf_counter() - w:.1f} s "
        f"({sum(c for _, c in times.values()):.1f} s CPU in the tasks)")


if __name__ == "__main__":
    sys.exit(main())
