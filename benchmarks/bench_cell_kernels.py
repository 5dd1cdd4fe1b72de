"""Cost of the generated cell kernels (emsolver/ionic/generated.py) beside TT06's hand kernels,
and how closely generated TT06 follows the hand kernel over a beat.

    NUMBA_NUM_THREADS=1 scripts/run python benchmarks/bench_cell_kernels.py [--points 20000]

ns per cell-step of `step` (the IMEX step the tissue solver calls, with I_ion out) and of
`pace` (the single-cell Godunov loop), one thread, measured side by side in one process:
hand TT06 with its lookup tables (the default), hand TT06 with exact formulas (lut=False, the
scheme the generated kernel reproduces), TT06 generated from its CellML (epi), and ToR-ORd
generated from the fkatp CellML. Each kernel is compiled (or loaded from the disk cache) and
run once before it is timed; the best of --repeat runs is reported.

Then one 1000 ms beat (dt 0.01, Godunov) of generated and hand (lut=False) TT06 from the CellML
initial state: the largest |V difference|, beside the difference the hand kernel makes with
itself when its initial V is moved by 1e-13 mV, the size of one rounding of V, i.e. what
round-off alone does over a beat.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from emsolver.ionic import generated          # noqa: E402
from emsolver.ionic.torord import ToRORd      # noqa: E402
from emsolver.ionic.tt06 import TT06          # noqa: E402

TT06_EPI = REPO / "emsolver" / "ionic" / "data" / "tt06" / "ten_tusscher_model_2006_epi.cellml"
TT06_SPEC = generated.ModelSpec(name="TT06 CellML epi", sources=(str(TT06_EPI),),
                                cell_type_names=("epi",), euler_states=("R_prime",))


def _best(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def ns_per_cell_step(make, n: int, steps: int, repeat: int) -> tuple[float, float]:
    """(step, pace) ns per cell-step for the model `make(n)` (states spread over a beat so
    that the points are not all at rest)."""
    cell = make(n)
    one = make(1)
    rec = one.pace(0.01, 40000, stim_start=0.0, stim_amplitude=-52.0,
                   record_every=40)[:, :, 0]                               # 1000 states
    cell.states[:] = rec[np.arange(n) % rec.shape[0]].T
    v = cell.states[0].copy()
    iion = np.zeros(n)
    cell.step(v, 0.01, iion)                                # compile / load, tables
    cell.pace(0.01, 1)

    def run_step():
        for _ in range(steps):
            cell.step(v, 0.01, iion)

    t_step = _best(run_step, repeat)
    t_pace = _best(lambda: cell.pace(0.01, steps, stim_start=0.0, stim_amplitude=-52.0), repeat)
    return 1e9 * t_step / (n * steps), 1e9 * t_pace / (n * steps)


def beat_difference() -> tuple[float, float]:
    gen = generated.GeneratedCell(TT06_SPEC, 1)
    hand = TT06(1, lut=False)
    kick = TT06(1, lut=False)
    kick.states[0] += 1e-13
    kw = dict(stim_start=10.0, stim_amplitude=-52.0, record_every=1)
    rg, rh, rk = (m.pace(0.01, 100000, **kw)[:, 0, 0] for m in (gen, hand, kick))
    return float(np.abs(rg - rh).max()), float(np.abs(rk - rh).max())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=20000)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    models = [
        ("TT06 hand, tables (default)", lambda n: TT06(n)),
        ("TT06 hand, exact (lut=False)", lambda n: TT06(n, lut=False)),
        ("TT06 generated from CellML", lambda n: generated.GeneratedCell(TT06_SPEC, n)),
        ("ToR-ORd generated (fkatp CellML)", lambda n: ToRORd(n)),
    ]
    print(f"{args.points} points, {args.steps} steps, best of {args.repeat}\n")
    print("| kernel | step [ns/cell-step] | pace [ns/cell-step] |")
    print("|---|---|---|")
    for name, make in models:
        s, p = ns_per_cell_step(make, args.points, args.steps, args.repeat)
        print(f"| {name} | {s:.0f} | {p:.0f} |", flush=True)
    d_gen, d_kick = beat_difference()
    print(f"\none beat, max |V_generated - V_hand| = {d_gen:.2e} mV; hand kernel with V(0) "
          f"moved by 1e-13 mV: max |dV| = {d_kick:.2e} mV")
    return 0


if __name__ == "__main__":
    sys.exit(main())
