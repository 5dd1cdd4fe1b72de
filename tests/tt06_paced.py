"""TT06 cells paced towards their 1 Hz steady state: the start of tests/test_tt06.py's single-cell
table, stored in tests/data/tt06_paced.npz (pacing the table's 7 cells 299 beats costs ~23 CPU
s of the suite; the recorded beat after it is paced in the test itself).

The file holds the states and a key: the source digest of emsolver/ionic/tt06.py and the
emsolver modules it imports (kernel_cache.source_digest, numba's own key) and the run (cells,
dt, stimulus, beats). `paced_states` returns the stored states when the key is current, else
paces them (as slow as before, with a warning naming the command that refreshes the file):

    scripts/run python tests/tt06_paced.py

The slow test in tests/test_tt06.py paces them again and compares.
"""
from __future__ import annotations

import hashlib
import pathlib
import sys
import warnings

import numpy as np

from emsolver import kernel_cache
from emsolver.ionic import tt06

STORED = pathlib.Path(__file__).resolve().parent / "data" / "tt06_paced.npz"


def _run(cell_type, f_atp, dt, steps_per_beat, stim_start, beats) -> tuple:
    return (tuple(int(c) for c in cell_type), tuple(float(f) for f in f_atp), float(dt),
            int(steps_per_beat), float(stim_start), int(beats))


def key(*run) -> str:
    h = hashlib.sha256(kernel_cache.source_digest(tt06.__file__).encode())
    h.update(repr(_run(*run)).encode())
    return h.hexdigest()[:16]


def pace(cell_type, f_atp, dt, steps_per_beat, stim_start, beats) -> np.ndarray:
    """The states (19, n) of TT06 cells after `beats` beats at 1 Hz, the CellML stimulus."""
    cell = tt06.TT06(len(cell_type), cell_type=np.asarray(cell_type, dtype=np.int8),
                     f_atp=np.asarray(f_atp, dtype=float))
    cell.pace(dt, beats * steps_per_beat, stim_start=stim_start)
    return cell.states.copy()


def paced_states(*run) -> np.ndarray:
    """The stored states of `run` (pace's arguments) if current, else pace them here."""
    if STORED.is_file():
        with np.load(STORED) as f:
            if str(f["key"]) == key(*run):
                return f["states"].copy()
    warnings.warn(f"{STORED.name} is missing or stale for this TT06 source: pacing here "
                  f"(~23 CPU s); refresh it with scripts/run python tests/tt06_paced.py")
    return pace(*run)


def store(*run) -> None:
    np.savez(STORED, key=key(*run), states=pace(*run))
    print(f"wrote {STORED}", file=sys.stderr)


if __name__ == "__main__":
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    import test_tt06
    store(*test_tt06.TABLE_RUN)
