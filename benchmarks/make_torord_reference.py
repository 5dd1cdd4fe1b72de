"""The independent reference for ToR-ORd (tests/test_torord.py): myokit + CVODE on the shipped
CellML, and (with --ours) emsolver's own pacing beside it.

    scripts/run python benchmarks/make_torord_reference.py [--beats 500] [--ours]

Needs myokit (PyPI; a test extra) and SUNDIALS' CVODE with its headers: on Debian 13
`apt-get install libsundials-dev` (inside emsolver's environment: scripts/run bash -c
"apt-get install -y libsundials-dev"), and a C compiler. Debian's SUNDIALS headers include
mpi.h, so the OpenMPI include folder goes on C_INCLUDE_PATH (found with mpicc, below).

Protocol, as emsolver's single-cell driver: 1 Hz (bcl 1000 ms), a -53 uA/uF stimulus (the
CellML's amplitude) of 1 ms at the start of every beat, from the CellML initial states of the
endo file, at three conditions: normal (Ko 5 mM, the CellML's), hyperkalaemic (Ko 12 mM) and
hypoxic (f_atp 0.1: APD90 shortens by about a quarter). myokit replaces the CellML's embedded
stimulus by a pacing protocol (a block train), so CVODE stops at each pulse edge; tolerances
rtol 1e-8, atol 1e-10. The traces of the last beat are logged every 0.01 ms and reduced by
emsolver.ionic.biomarkers (the same definitions as ours): V_rest, APD90, Ca_i diastolic and
peak, and the time from the stimulus to the Ca_i peak.

Steady state: `--beats` (500 by default). At Ko 12 mM, the slowest case, the beat-to-beat
change of these biomarkers (and of Na_i) falls as exp(-beat/~80) to about 1e-5 per beat by
beat 400 and then stays there (a slow drift of the resting potential, -66.22 mV at beat 400,
-66.29 mV at beat 600): at 500 beats, 100 beats more move any of them by ~0.1 %, a tenth of
the 1 % to be checked; the normal and hypoxic cases settle faster. The file stores, per condition, the state at
the start of the last beat (the "pre-paced state" the fast test starts from), the biomarkers
of that last beat, and their change from the beat before.

--ours paces emsolver's ToR-ORd (dt 0.01 ms, the generated path) the same number of beats
from the same initial state and prints the comparison (the table of benchmarks/RESULTS.md).
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from emsolver.ionic.biomarkers import ap_biomarkers   # noqa: E402
from emsolver.ionic.torord import SPEC, ToRORd        # noqa: E402

OUT = REPO / "tests" / "data" / "torord_myokit_reference.json"
CASES = [
    {"name": "normal", "cell_type": "endo", "Ko": 5.0, "f_atp": 0.0},
    {"name": "Ko 12 mM", "cell_type": "endo", "Ko": 12.0, "f_atp": 0.0},
    {"name": "hypoxic f_atp 0.1", "cell_type": "endo", "Ko": 5.0, "f_atp": 0.1},
]
BCL, AMPLITUDE, DURATION = 1000.0, -53.0, 1.0
RTOL, ATOL = 1e-8, 1e-10
LOG_DT = 0.01
KEYS = ("V_rest", "APD90", "Ca_i_diastolic", "Ca_i_peak", "Ca_i_time_to_peak")


def beat_biomarkers(t, v, cai) -> dict:
    """The compared biomarkers of one beat, t from 0 at its stimulus (ms, mV, mM)."""
    bm = ap_biomarkers(t, v, 0.0, cai)
    bm["Ca_i_time_to_peak"] = float(t[int(np.argmax(cai))])
    return {k: float(bm[k]) for k in KEYS}


def _mpi_include() -> None:
    """Debian's sundials_types.h includes mpi.h: put OpenMPI's include folder on the path."""
    if shutil.which("mpicc") is None:
        return
    flags = subprocess.run(["mpicc", "--showme:compile"], capture_output=True, text=True).stdout
    dirs = [f[2:] for f in flags.split() if f.startswith("-I")]
    old = os.environ.get("C_INCLUDE_PATH", "")
    os.environ["C_INCLUDE_PATH"] = os.pathsep.join(dirs + ([old] if old else []))


def myokit_model(case: dict):
    import myokit
    import myokit.formats.cellml
    src = SPEC.sources[SPEC.cell_type_names.index(case["cell_type"])]
    model = myokit.formats.cellml.CellMLImporter().model(src)
    byox = {v.meta.get("oxmeta"): v for v in model.variables(deep=True) if v.meta.get("oxmeta")}
    byox["extracellular_potassium_concentration"].set_rhs(case["Ko"])
    byox["membrane_atp_dependent_potassium_current_conductance"].set_rhs(case["f_atp"])
    stim = byox["membrane_stimulus_current"]
    pace = stim.parent().add_variable_allow_renaming("pace")
    pace.set_rhs(0.0)
    pace.set_binding("pace")
    stim.set_rhs(myokit.Multiply(myokit.Number(AMPLITUDE), myokit.Name(pace)))
    return model


def run_myokit(case: dict, beats: int) -> dict:
    import myokit
    model = myokit_model(case)
    sim = myokit.Simulation(model, myokit.pacing.blocktrain(period=BCL, duration=DURATION))
    sim.set_tolerance(ATOL, RTOL)
    v = model.get("membrane.v").qname()
    ca = model.get("intracellular_ions.cai").qname()
    t0 = time.time()
    sim.pre(BCL * (beats - 2))
    out = []
    for _ in range(2):
        state = sim.state()
        d = sim.run(BCL, log_interval=LOG_DT, log=["environment.time", v, ca])
        t = np.asarray(d["environment.time"])
        out.append((state, beat_biomarkers(t - t[0], np.asarray(d[v]), np.asarray(d[ca]))))
    (_, before), (state, last) = out
    names = [s.qname() for s in model.states()]
    return {**case, "state": dict(zip(names, map(float, state))), "biomarkers": last,
            "change_from_previous_beat": {k: abs(last[k] / before[k] - 1.0) for k in KEYS},
            "seconds": round(time.time() - t0, 1)}


def run_ours(case: dict, beats: int, dt: float = 0.01, state: dict | None = None) -> dict:
    """emsolver's ToR-ORd: `beats` beats from the CellML initial state, or one beat from
    `state` ({qname: value}); the stimulus lasts 1 ms = 100 steps of 0.01 ms (the driver's
    window is closed at both ends, so its duration is given as 1 ms less half a step)."""
    cell = ToRORd(1, cell_type=case["cell_type"], Ko=case["Ko"], f_atp=case["f_atp"])
    if state is not None:
        cell.states[:, 0] = [state[q] for q in cell.state_qnames]
        beats = 1
    spb = int(round(BCL / dt))
    stim = dict(bcl=BCL, stim_start=0.0, stim_duration=DURATION - dt / 2,
                stim_amplitude=AMPLITUDE)
    cell.pace(dt, (beats - 1) * spb, **stim)
    rec = cell.pace(dt, spb + 1, record_every=1, **stim)[:, :, 0]
    return beat_biomarkers(np.arange(spb + 1) * dt, rec[:, 0], rec[:, cell.calcium_index])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beats", type=int, default=500)
    ap.add_argument("--ours", action="store_true", help="pace emsolver's model beside it")
    ap.add_argument("--compare", action="store_true",
                    help="no myokit: pace ours beside the stored reference (--out)")
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    if args.compare:
        ref = json.loads(pathlib.Path(args.out).read_text())
        compare(ref["cases"], ref["protocol"]["beats"])
        return 0
    _mpi_include()
    import myokit
    cases = []
    for case in CASES:
        res = run_myokit(case, args.beats)
        print(f"myokit {case['name']}: {res['biomarkers']} ({res['seconds']} s)", flush=True)
        cases.append(res)
    ref = {
        "model": "ToR-ORd fkatp (Tomek et al. 2019, eLife 8:e48890), "
                 "emsolver/ionic/data/torord/ToRORd_fkatp_endo.cellml",
        "command": "scripts/run python benchmarks/make_torord_reference.py "
                   f"--beats {args.beats}",
        "myokit": myokit.__version__, "sundials": str(myokit.Sundials.version()),
        "solver": {"method": "CVODE (myokit.Simulation)", "rtol": RTOL, "atol": ATOL},
        "protocol": {"bcl_ms": BCL, "stim_amplitude": AMPLITUDE, "stim_duration_ms": DURATION,
                     "stim_start_ms": 0.0, "beats": args.beats, "log_interval_ms": LOG_DT},
        "units": {"V_rest": "mV", "APD90": "ms", "Ca_i_diastolic": "mM", "Ca_i_peak": "mM",
                  "Ca_i_time_to_peak": "ms"},
        "cases": cases,
    }
    pathlib.Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(args.out).write_text(json.dumps(ref, indent=1) + "\n")
    print(f"wrote {args.out}")
    if args.ours:
        compare(cases, args.beats)
    return 0


def compare(cases: list[dict], beats: int) -> None:
    """Print the table of ours against myokit's biomarkers (markdown)."""
    print("\n| condition | biomarker | myokit (CVODE) | emsolver (dt 0.01) | difference |")
    print("|---|---|---|---|---|")
    for res in cases:
        t0 = time.time()
        ours = run_ours(res, beats)
        for k in KEYS:
            r, o = res["biomarkers"][k], ours[k]
            print(f"| {res['name']} | {k} | {r:.6g} | {o:.6g} | {100 * (o / r - 1):+.3f} % |")
        print(f"(ours: {time.time() - t0:.0f} s for {beats} beats)", file=sys.stderr, flush=True)


if __name__ == "__main__":
    sys.exit(main())
