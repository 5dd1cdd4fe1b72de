"""The eikonal's activation times (emsolver/electrics/eikonal.py): against the analytic time of
a source in a box under refinement, and on the human LV case under refinement.

    scripts/run python benchmarks/bench_reaction_eikonal.py                 # both parts
    scripts/run python benchmarks/bench_reaction_eikonal.py --only box --n 8 16 32 48
    scripts/run python benchmarks/bench_reaction_eikonal.py --only lv --refinements 1 2
    scripts/run python benchmarks/bench_reaction_eikonal.py --only lv --set electrics.eikonal.fast_layer_cv=0.2

box: the unit cube [0, 1]^3 cm, tetrahedra, a source ball |x|_M <= 0.25 cm about the corner
x = 0 in the metric of the speeds (tests/test_eikonal.py's problem), where the first arrival is
T = (|x|_M - R0) / c_f exactly. Per mesh: rms and max error, the observed order of the rms
error between successive meshes, Newton iterations per continuation level, wall time.

lv: demos/cases/human_lv_beat_eikonal.toml's activation (Durrer's three sites, the 3 m/s fast
endocardial layer, the monodomain's converged CVs) on its electrical mesh with
tissue.refinement = 1, 2, ...: the total activation time (latest node) and its 50th and 95th
percentiles, against Durrer et al. 1970's 60-100 ms.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np
from dolfinx import fem
from mpi4py import MPI

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))

from emsolver.app.build import (build_activation_times, build_tissue,  # noqa: E402
                                build_ventricular_coordinates)
from emsolver.app.loading import load_config  # noqa: E402
from test_eikonal import R0, rms, solve_corner_source  # noqa: E402  (the test's problem)

CASE = pathlib.Path(__file__).resolve().parents[1] / "demos/cases/human_lv_beat_eikonal.toml"
COMM = MPI.COMM_WORLD


def say(*a):
    if COMM.rank == 0:
        print(*a, flush=True)


def box_row(n, c_f, c_t):
    t0 = time.perf_counter()
    x, T, exact, solver = solve_corner_source(COMM, n, c_f, c_t, with_solver=True)
    wall = COMM.allreduce(time.perf_counter() - t0, op=MPI.MAX)
    e = T - exact
    return {"n": n, "dofs": solver.V.dofmap.index_map.size_global, "rms": rms(COMM, e),
            "max": COMM.allreduce(float(np.abs(e).max()), op=MPI.MAX),
            "T_max": COMM.allreduce(float(T.max()), op=MPI.MAX), "newton": solver.iterations,
            "wall": wall}


def box_table(ns):
    for label, c_f, c_t in (("isotropic", 0.06, 0.06), ("anisotropic", 0.06, 0.024)):
        say(f"\nbox, {label}: c_f {c_f}, c_t {c_t} cm/ms, source |x|_M <= {R0} cm at a corner")
        say("| n | DOFs | T max [ms] | rms error [ms] | max error [ms] | order (rms) | "
            "Newton per level | wall [s] |")
        say("|---|---|---|---|---|---|---|---|")
        prev = None
        for n in ns:
            r = box_row(n, c_f, c_t)
            order = "" if prev is None else \
                f"{np.log(prev['rms'] / r['rms']) / np.log(r['n'] / prev['n']):.2f}"
            say(f"| {n} | {r['dofs']} | {r['T_max']:.1f} | {r['rms']:.2f} | {r['max']:.2f} | "
                f"{order} | {r['newton']} | {r['wall']:.1f} |")
            prev = r


def lv_table(refinements, overrides=()):
    say(f"\nhuman LV, {CASE.name} {' '.join(overrides)}: activation times on the electrics' mesh")
    say("| tissue.refinement | nodes | source nodes | median [ms] | p95 [ms] | "
        "total activation time [ms] | wall [s] (meshes, fibres, coordinates, eikonal) |")
    say("|---|---|---|---|---|---|---|")
    for r in refinements:
        cfg = load_config(CASE, [*overrides, f"tissue.refinement={r}"])
        t0 = time.perf_counter()
        tissue = build_tissue(cfg, COMM)
        Ve = fem.functionspace(tissue.electrics.mesh, ("Lagrange", 1))
        coordinates = build_ventricular_coordinates(cfg, tissue.electrics)
        T = build_activation_times(cfg, Ve, tissue.fibres_e, coordinates)
        wall = COMM.allreduce(time.perf_counter() - t0, op=MPI.MAX)
        nl = Ve.dofmap.index_map.size_local
        t_all = np.concatenate(COMM.allgather(T.x.array[:nl]))
        q50, q95 = np.percentile(t_all, [50, 95])
        say(f"| {r} | {t_all.size} | {int(np.count_nonzero(t_all == 0.0))} | {q50:.1f} | "
            f"{q95:.1f} | {t_all.max():.1f} | {wall:.1f} |")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--only", choices=["box", "lv"])
    p.add_argument("--n", type=int, nargs="+", default=[8, 16, 32])
    p.add_argument("--refinements", type=int, nargs="+", default=[1, 2])
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a value of the LV case, e.g. electrics.eikonal.fast_layer_cv=0.2")
    a = p.parse_args(argv)
    say(f"{COMM.size} rank(s)")
    if a.only in (None, "box"):
        box_table(a.n)
    if a.only in (None, "lv"):
        lv_table(a.refinements, a.set)


if __name__ == "__main__":
    main()
