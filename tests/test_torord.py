"""ToR-ORd fkatp (emsolver/ionic/torord.py, through the generated path) against myokit + CVODE.

The reference, tests/data/torord_myokit_reference.json, is made by
benchmarks/make_torord_reference.py (myokit and SUNDIALS versions, tolerances and the command in
the file): 500 beats at 1 Hz from the CellML initial states, at normal Ko (5 mM), Ko 12 mM and
f_atp 0.1. Here each case starts from myokit's state at the start of its last beat and paces
that beat with ours (dt 0.01 ms): APD90, the resting potential and the Ca_i transient
(diastolic, peak, time from the stimulus to the peak) within 1 % of CVODE's. The 500-beat
pacing with ours beside it is the benchmark (make_torord_reference.py --compare, table in
benchmarks/RESULTS.md).
"""
from __future__ import annotations

import csv
import json
import pathlib

import numpy as np
import pytest
from cell_steps import shipped_module

from emsolver.app import cli
from emsolver.ionic import cell as cell_driver
from emsolver.ionic.biomarkers import ap_biomarkers
from emsolver.ionic import generated
from emsolver.ionic.torord import CELL_TYPES, SPEC, ToRORd

pytestmark = pytest.mark.serial

REFERENCE = json.loads((pathlib.Path(__file__).resolve().parent / "data"
                        / "torord_myokit_reference.json").read_text())
DT = 0.01


def test_the_shipped_generated_code_is_current():
    """emsolver/ionic/data/torord/generated/ holds the module of today's key (else every new
    machine generates it again: refresh with scripts/run python -m emsolver.ionic.torord)."""
    shipped_module(SPEC)


@pytest.mark.slow
def test_the_shipped_generated_code_is_what_the_generator_makes():
    assert shipped_module(SPEC).read_text() == generated.generate_source(SPEC)


def test_one_kernel_three_cell_types():
    """endo/epi/mid from one kernel: the codes are the CellML's celltype, the initial states
    each file's own (V: -88.7638, -89.1400, -89.1704 mV in the files)."""
    c = ToRORd(3, cell_type=list(CELL_TYPES))
    assert c.cell_type_names == ("endo", "epi", "mid") and c.cell_type.tolist() == [0, 1, 2]
    np.testing.assert_array_equal(c.states[0], [-88.7638, -89.14, -89.1704])
    assert c.state_names[c.calcium_index] == "cai" and c.region_fields == ("Ko", "f_atp")
    assert c.Ko.tolist() == [5.0] * 3 and c.f_atp.tolist() == [0.0] * 3
    assert c.stimulus_amplitude == -53.0                      # the CellML's, pace's default
    # IKr's Markov chain: one backward Euler step together (keeps the occupancies' sum)
    assert c.chains == (("C1", "C2", "C3", "I_", "O_"),) and not set(c.chains[0]) & set(c.gates)
    assert {"m", "h", "j", "d", "xs1", "Jrel_np"} <= set(c.gates)
    assert ToRORd.has_sac and ToRORd(1, sac=True).sac     # the split I_sac (S3, S4)
    with pytest.raises(ValueError, match="unknown cell type"):
        ToRORd(1, cell_type="M")


def test_markov_chain_keeps_its_occupancy_and_is_stable_at_the_tissue_dt():
    """The IMEX step (V held, as in tissue) at dt 0.1 ms, the default case.dt, over a recorded
    beat: finite, and C1 + C2 + C3 + I + O stays 1 to round-off (forward Euler of the chain
    diverged at dt 0.05; Rush-Larsen per state let the sum drift to 1.01 in 50 beats)."""
    c = ToRORd(1)
    rec = c.pace(DT, 100001, stim_duration=1.0 - DT / 2, stim_amplitude=-53.0,
                 record_every=10)[:, :, 0]
    tissue = ToRORd(1)
    rows = [tissue.state_names.index(n) for n in tissue.chains[0]]
    total0 = tissue.states[rows, 0].sum()
    iion = np.zeros(1)
    for k in range(rec.shape[0]):
        tissue.step(rec[k, :1].copy(), 0.1, iion)
    assert np.all(np.isfinite(tissue.states)) and np.isfinite(iion[0])
    assert tissue.states[rows, 0].sum() == pytest.approx(total0, abs=1e-12)


def test_region_fields_are_written_in_place():
    """Ko and f_atp are read at every call. At V = 0 (states of the CellML), f_atp = 0.1 adds
    I_KATP = f_atp gkatp (ko/5)^0.24 / (1 + (A_atp/K_atp)^2) (V - E_K), E_K = RT/F ln(ko/ki)
    (the CellML's I_katp component), to round-off; at rest (V held at -88.76 mV) Ko 12 mM
    moves E_K to about -66 mV, turning I_K1 inward (the depolarisation of hyperkalaemia)."""
    c = ToRORd(2)
    p = c.params
    out, base = np.zeros(2), np.zeros(2)
    v = np.zeros(2)
    c.ionic_current(v, base)
    c.f_atp[1] = 0.1
    c.ionic_current(v, out)
    ki = c.state_row("ki")[1]
    e_k = p["R"] * p["T"] / p["F"] * np.log(5.0 / ki)
    i_katp = 0.1 * p["gkatp"] / (1 + (p["A_atp"] / p["K_atp"]) ** 2) * (0.0 - e_k)
    assert out[0] == base[0]
    assert out[1] - base[1] == pytest.approx(i_katp, rel=1e-9)
    c.f_atp[1] = 0.0
    v = c.states[0].copy()
    c.ionic_current(v, base)
    c.Ko[1] = 12.0
    c.ionic_current(v, out)
    assert out[0] == base[0] and out[1] < base[1] - 10.0


@pytest.mark.parametrize("case", REFERENCE["cases"], ids=lambda c: c["name"])
def test_last_beat_matches_myokit(case):
    cell = ToRORd(1, cell_type=case["cell_type"], Ko=case["Ko"], f_atp=case["f_atp"])
    cell.states[:, 0] = [case["state"][q] for q in cell.state_qnames]
    proto = REFERENCE["protocol"]
    spb = int(round(proto["bcl_ms"] / DT))
    # myokit's pulse lasts 1 ms: 100 steps (the driver's window is closed at both ends)
    rec = cell.pace(DT, spb + 1, bcl=proto["bcl_ms"], stim_start=0.0,
                    stim_duration=proto["stim_duration_ms"] - DT / 2,
                    stim_amplitude=proto["stim_amplitude"], record_every=1)[:, :, 0]
    t = np.arange(spb + 1) * DT
    cai = rec[:, cell.calcium_index]
    bm = ap_biomarkers(t, rec[:, 0], 0.0, cai)
    ours = {"V_rest": bm["V_rest"], "APD90": bm["APD90"], "Ca_i_diastolic": bm["Ca_i_diastolic"],
            "Ca_i_peak": bm["Ca_i_peak"], "Ca_i_time_to_peak": t[int(np.argmax(cai))]}
    ref = case["biomarkers"]
    assert set(ours) == set(ref)
    for k, r in ref.items():
        assert ours[k] == pytest.approx(r, rel=0.01), k


@pytest.mark.parametrize("active", ["land2017", "land2012"])
def test_coupled_to_land_through_cai(active):
    """Land driven by ToR-ORd's cai (mM, the unit both Land models take): a twitch. The
    driver hands the active model the row calcium_index; its peak Ca_i is ToR-ORd's (~0.4 uM
    for endo), and the tension peaks after the calcium, as a twitch does."""
    res = cell_driver.run_cell(model="torord", beats=1, dt=0.01, active=active, active_beats=1)
    tr, bm = res["traces"], res["biomarkers"]
    assert res["calcium"] == "cai" and 0.3 < bm["Ca_i_peak"] < 0.6        # uM
    assert bm["T_A_peak"] > 1.0
    t_ca = res["t"][int(np.argmax(tr["cai"]))]
    t_ta = res["t"][int(np.argmax(tr["T_A"]))]
    assert t_ca < t_ta < t_ca + 300.0


def test_cli_torord(tmp_path):
    assert cli.main(["cell", "--model", "torord", "--cell-type", "mid", "--beats", "1",
                     "--Ko", "5.4", "--outdir", str(tmp_path)]) == 0
    with open(tmp_path / "traces.csv") as fh:
        header = next(csv.reader(fh))
    assert header[:2] == ["t", "v"] and len(header) == 1 + 43
    saved = json.loads((tmp_path / "biomarkers.json").read_text())
    s = saved["settings"]
    assert (s["model"], s["cell_type"], s["Ko"], s["stim_amplitude"]) == ("torord", "mid", 5.4,
                                                                           -53.0)
    assert saved["biomarkers"]["APD90"] > 200.0
    with pytest.raises(SystemExit) as e:
        cli.main(["cell", "--model", "torord", "--cell-type", "M"])
    assert e.value.code == 2 and "unknown cell type" in str(e.value)
