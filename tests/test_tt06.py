"""TT06 + I_KATP + I_sac (emsolver/ionic/tt06.py) against independent references.

* The CellML files (emsolver/ionic/data/tt06), turned into NumPy code by gotranx (stored:
  tests/tt06_gotranx.py):
  the membrane current at many states (same formulas -> round-off agreement) and one beat
  of every cell type (different ordering inside the step -> O(dt) agreement).
* The single-cell validation table, hyperkalemia and f_ATP series of docs/models.md [S].
* dt convergence, I_sac properties, the I_CaL singularity, and input errors.
All tests are mesh-free, hence `serial`.
"""
from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np
import pytest
import tt06_gotranx
import tt06_paced

from emsolver.ionic.biomarkers import ap_biomarkers
from emsolver.ionic.tt06 import STATE_NAMES, TT06, TT06Parameters

pytestmark = pytest.mark.serial

DT = 0.01
STEPS_PER_BEAT = 100_000          # 1000 ms at DT
STIM_START = 100.0                # CellML stim_start, used in every paced run below
I_CAI = STATE_NAMES.index("Ca_i")


# --------------------------------------------------------------------------------------------
# gotranx reference code generated from the CellML
@pytest.fixture(scope="session")
def cellml_code():
    """{cell type: module} of gotranx NumPy code of the CellML: `hybrid_rush_larsen` (RL for
    the 12 gates, forward Euler for V, concentrations and R', i.e. our scheme up to the
    ordering) and `forward_generalized_rush_larsen` (fenicsx-beat's scheme, our
    v_scheme="rush_larsen" for V). Stored in tests/data/tt06_gotranx (tests/tt06_gotranx.py:
    keyed by the CellML, the gotranx version and the schemes; regenerated and compared by the
    slow test below)."""
    return {ct: tt06_gotranx.load(ct) for ct in tt06_gotranx.CELL_TYPES}


def test_stale_stored_gotranx_code_is_refused(monkeypatch):
    """An edited CellML or another gotranx (here: another key) makes the stored code stale."""
    monkeypatch.setattr(tt06_gotranx, "key", lambda ct: "0" * 16)
    with pytest.raises(RuntimeError, match="stale .* regenerate: scripts/run python tests/tt06"):
        tt06_gotranx.load("epi")


@pytest.mark.slow
def test_the_stored_gotranx_code_is_what_gotranx_generates():
    pytest.importorskip("gotranx")
    for ct in tt06_gotranx.CELL_TYPES:
        stored = (tt06_gotranx.STORED / f"tt06_{ct}.py").read_text()
        assert tt06_gotranx.generate(ct) == stored, ct


def _to_cellml_order(mod, y_ours):
    """(19, n) states in our order -> the gotranx module's order."""
    y = np.empty_like(y_ours)
    for k, name in enumerate(STATE_NAMES):
        y[mod.state_index(name)] = y_ours[k]
    return y


# No numba cache here: the step it calls comes from a module generated at test time, which a
# cached entry cannot re-import in a later session ("No module named '<dynamic>'").
@numba.njit(cache=False)
def _run_reference(step, y, params, dt, nsteps, idx):
    out = np.empty((nsteps + 1, idx.size))
    out[0] = y[idx]
    for n in range(nsteps):
        y = step(y, n * dt, dt, params)
        out[n + 1] = y[idx]
    return out


def _cellml_beat(mod, params):
    """One beat of the gotranx code from its CellML initial state, in our state order.
    The generated NumPy step is compiled with numba (its code unchanged) only to make 1e5
    steps cheap: 0.5 s instead of ~15 s of NumPy call overhead."""
    step = numba.njit(cache=False)(mod.hybrid_rush_larsen)
    idx = np.array([mod.state_index(n) for n in STATE_NAMES])
    return _run_reference(step, mod.init_state_values(), params, DT, STEPS_PER_BEAT, idx)


def test_cellml_codes_epi_and_M_share_equations(cellml_code):
    """The M file differs from epi only in values (g_Ks and the initial states; its MathML
    groups the sqrt(Ko/5.4) factors differently), so epi and M can run as two columns of one
    vectorised call of the epi code below. Checked: same parameter set except g_Ks, and the
    two codes' right-hand sides agree to round-off (1e-12 relative) at 40 states along a beat
    with the M parameters."""
    epi, M = cellml_code["epi"], cellml_code["M"]
    pe, pm = epi.init_parameter_values(), M.init_parameter_values()
    assert list(epi.parameter) == list(M.parameter) and list(epi.state) == list(M.state)
    assert [n for n in epi.parameter if pe[epi.parameter_index(n)] != pm[M.parameter_index(n)]] \
        == ["g_Ks"]
    cell = TT06(1, cell_type="M")
    y = _to_cellml_order(epi, cell.pace(DT, 40_000, stim_start=STIM_START,
                                        record_every=1000)[:, :, 0].T)
    np.testing.assert_allclose(epi.rhs(0.0, y, pm), M.rhs(0.0, y, pm), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("Ko", [5.4, 10.0, 20.0])
def test_ionic_current_equals_cellml_rhs(cellml_code, Ko):
    """I_ion = -dV/dt of the CellML (no stimulus) at 300 states along a beat of each cell
    type, for normal and raised Ko (exercises the sqrt(Ko/5.4) factors of I_K1 and I_Kr).
    Same formulas evaluated in a different order: agreement to round-off. Tolerance
    1e-9 * (1 + |I|): I_ion is a sum of terms up to ~1e3 pA/pF in the upstroke, each exact
    to ~1e-16 relative; the I_CaL GHK term is computed with expm1 here and exp - 1 there,
    which differ by ~1e-12 relative near V = 15 mV."""
    rng = np.random.default_rng(1)
    for ct in ("epi", "endo", "M"):
        mod = cellml_code[ct]
        # states along one beat (every 2 ms of 600 ms), V perturbed by up to 5 mV
        cell = TT06(1, cell_type=ct)
        rec = cell.pace(DT, 60_000, stim_start=STIM_START, record_every=200)
        y_ours = rec[:, :, 0].T                     # (19, 300) along the beat
        y_ours[0] += rng.uniform(-5, 5, y_ours.shape[1])
        p = mod.init_parameter_values(K_o=Ko)
        dy = mod.rhs(0.0, _to_cellml_order(mod, y_ours), p)   # t = 0: no stimulus
        ref = -dy[mod.state_index("V")]
        test = TT06(y_ours.shape[1], cell_type=ct, Ko=Ko)
        test.states[:] = y_ours
        out = np.empty(y_ours.shape[1])
        test.ionic_current(y_ours[0].copy(), out)
        np.testing.assert_array_less(np.abs(out - ref), 1e-9 * (1 + np.abs(ref)))


@pytest.mark.parametrize("dt", [0.01, 0.1])
def test_rush_larsen_v_step_equals_cellml_grl(cellml_code, dt):
    """v_scheme="rush_larsen": V after one step_godunov equals V after gotranx's forward
    generalized Rush-Larsen step of the CellML (fenicsx-beat's cell step) at 300 states along
    a beat of each cell type, V perturbed by up to 5 mV, no stimulus. With the exact formulas
    (lut=False) the one difference is dI_ion/dV: a central difference over 1e-4 mV here
    (truncation h^2/6 times the third derivative), gotranx's symbolic derivative there. It
    enters the step as O(dt^2) times its error, so V agrees to round-off: 1e-9 of the step's
    change of V (measured ~4e-12). (The lookup tables with this V step: next tests.)"""
    rng = np.random.default_rng(3)
    for ct in ("epi", "endo", "M"):
        mod = cellml_code[ct]
        rec = TT06(1, cell_type=ct).pace(DT, 60_000, stim_start=STIM_START, record_every=200)
        y_ours = rec[:, :, 0].T.copy()
        y_ours[0] += rng.uniform(-5, 5, y_ours.shape[1])
        p = mod.init_parameter_values(stim_amplitude=0.0)
        ref = mod.forward_generalized_rush_larsen(_to_cellml_order(mod, y_ours), 0.0, dt, p)
        v_ref = ref[mod.state_index("V")]
        change = np.abs(v_ref - y_ours[0])
        cell = TT06(y_ours.shape[1], cell_type=ct, lut=False, v_scheme="rush_larsen")
        cell.states[:] = y_ours
        cell.step_godunov(dt)
        np.testing.assert_array_less(np.abs(cell.states[0] - v_ref), 1e-9 * change + 1e-12)
        # the default forward Euler V step is another scheme: far outside that tolerance
        euler = TT06(y_ours.shape[1], cell_type=ct, lut=False)
        euler.states[:] = y_ours
        euler.step_godunov(dt)
        assert np.abs(euler.states[0] - v_ref).max() > 1e-6 * change.max()


def test_one_beat_matches_cellml(cellml_code):
    """One 1000 ms beat from the CellML initial state at dt = 0.01 ms, all 19 states of epi,
    endo and M, against the gotranx hybrid Rush-Larsen code of the CellML (M runs the epi
    code with the M parameters, equal equations checked above).

    Both are first-order splittings of the same ODE, but ours uses the new gates inside the
    concentration update and the new states in I_ion (the paper's IMEX order) while gotranx
    evaluates everything at t^n: the traces differ by O(dt). Measured: every state
    difference halves from dt 0.01 to 0.005 (epi: largest 6.7e-2 -> 3.4e-2 of the state's
    range), i.e. first order towards the same limit. The largest differences sit in the
    upstroke and Ca release (100-110 ms), where a shift by a fraction of a step on a
    300 V/s front or the Ca_ss spike is a large pointwise difference: there the bound is
    RANGE_ALL of each state's range; elsewhere RANGE_REST and |dV| < DV_REST mV. These are
    the measured dt = 0.01 maxima over the three cell types with ~30 % margin (see the
    constants), far below what a wrong term gives (dropping sqrt(Ko/5.4) or mis-signing a
    current moves V by mV and the states by O(1) of their range)."""
    RANGE_ALL, RANGE_REST, DV_REST = 0.15, 0.015, 0.25   # measured: 0.116, 0.0104, 0.18
    t = np.arange(STEPS_PER_BEAT + 1) * DT
    rest = (t < STIM_START) | (t > STIM_START + 10.0)
    epi = cellml_code["epi"]
    params = {"epi": epi.init_parameter_values(), "M": cellml_code["M"].init_parameter_values(),
              "endo": cellml_code["endo"].init_parameter_values()}
    cell = TT06(3, cell_type=np.array(["epi", "endo", "M"]))
    ours = cell.pace(DT, STEPS_PER_BEAT + 1, stim_start=STIM_START, record_every=1)
    epi_step = numba.njit(cache=False)(epi.hybrid_rush_larsen)    # compiled once for epi and M
    epi_index = np.array([epi.state_index(n) for n in STATE_NAMES])
    for k, ct in enumerate(("epi", "endo", "M")):
        if ct == "endo":
            ref = _cellml_beat(cellml_code["endo"], params["endo"])
        else:  # M: the M file's own initial state with the shared (epi) equations
            ref = _run_reference(epi_step, cellml_code[ct].init_state_values(), params[ct], DT,
                                 STEPS_PER_BEAT, epi_index)
        err = np.abs(ours[:, :, k] - ref)
        span = ref.max(axis=0) - ref.min(axis=0)
        print(ct, "all:", np.round(err.max(axis=0) / span, 4).tolist())
        print(ct, "rest:", np.round(err[rest].max(axis=0) / span, 4).tolist(),
              "dV", err[rest, 0].max())
        assert np.all(err.max(axis=0) <= RANGE_ALL * span), ct
        assert np.all(err[rest].max(axis=0) <= RANGE_REST * span), ct
        assert err[rest, 0].max() < DV_REST, ct


# --------------------------------------------------------------------------------------------
def _last_beat(cell, beats):
    """Pace `beats` beats (1 Hz, CellML stimulus); return t and the recorded last beat."""
    cell.pace(DT, (beats - 1) * STEPS_PER_BEAT, stim_start=STIM_START)
    rec = cell.pace(DT, STEPS_PER_BEAT, stim_start=STIM_START, record_every=1)
    return np.arange(STEPS_PER_BEAT) * DT, rec


# docs/models.md single-cell table (1000 beats) and f_ATP series (300 beats, epi) [S].
TABLE = {  # V_rest, V_max, dVdt_max, APD50, APD90, Ca_i peak [uM]
    "epi": (-85.4, 38.3, 374.0, 273.0, 301.0, 0.91),
    "endo": (-86.1, 40.3, 386.0, 272.0, 300.0, 0.84),
    "M": (-85.9, 39.2, 386.0, 366.0, 398.0, 1.32),
}
FATP = {0.001: (272.0, 0.79), 0.0025: (225.0, 0.60), 0.005: (154.0, 0.34), 0.01: (79.0, 0.16)}
PACED_BEATS = 300
# epi, endo, M and epi at the 4 f_ATP > 0 values, paced PACED_BEATS - 1 beats before the recorded one
TABLE_RUN = ((0, 1, 2, 0, 0, 0, 0), (0.0, 0.0, 0.0, *FATP), DT, STEPS_PER_BEAT, STIM_START,
             PACED_BEATS - 1)


@pytest.fixture(scope="module")
def paced_biomarkers():
    """epi, endo, M and epi at the 4 f_ATP > 0 values: 7 points of ONE array, paced
    PACED_BEATS beats (7 x 3e7 cell-steps, ~23 CPU s: the first PACED_BEATS - 1 are stored,
    tests/tt06_paced.py, and compared with a fresh pacing by the slow test below).

    Why 300 and not the table's 1000 beats: measured with this code (one run recording beats
    1, 5, ..., 1000), the slow Na_i/K_i drift still matters at 100 beats (endo peak Ca_i
    0.869 uM, 3.5 % above its beat-1000 value; epi dV/dt max 2 % high), but from beat 300 to
    1000 it moves APD90 by -0.4 (epi), +0.3 (endo), +0.6 ms (M), V_max by < 0.12 mV, V_rest
    by < 0.02 mV, peak Ca_i by < 0.008 uM and dV/dt max by < 0.3 %: well inside the table
    tolerances, which are therefore applied unchanged. The f_ATP series is given at 300
    beats, i.e. compared like for like."""
    ct, fatp, *_ = TABLE_RUN
    cell = TT06(7, cell_type=np.array(ct, dtype=np.int8), f_atp=np.array(fatp))
    cell.states[:] = tt06_paced.paced_states(*TABLE_RUN)      # the first 299 beats, stored
    rec = cell.pace(DT, STEPS_PER_BEAT, stim_start=STIM_START, record_every=1)
    t = np.arange(STEPS_PER_BEAT) * DT
    out = [ap_biomarkers(t, rec[:, 0, k], STIM_START, rec[:, I_CAI, k]) for k in range(7)]
    for name, b in zip(["epi", "endo", "M"] + [f"epi f_ATP {f}" for f in FATP], out):
        print(name, {k: round(v * (1e3 if k.startswith("Ca") else 1), 3) for k, v in b.items()})
    return out


@pytest.mark.slow
def test_the_stored_paced_states_are_what_pacing_gives():
    """tests/data/tt06_paced.npz: current for this TT06 source, and what 299 beats give (to
    round-off: another CPU may contract a multiply-add differently)."""
    with np.load(tt06_paced.STORED) as f:
        assert str(f["key"]) == tt06_paced.key(*TABLE_RUN), "stale: run tests/tt06_paced.py"
        stored = f["states"]
    fresh = tt06_paced.pace(*TABLE_RUN)
    assert np.allclose(stored, fresh, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("k,ct", [(0, "epi"), (1, "endo"), (2, "M")])
def test_single_cell_table(paced_biomarkers, k, ct):
    """docs/models.md table: APD90 within 1 %, V_rest within 0.5 mV, V_max, dV/dt max, Ca_i peak
    and APD50 within 3 % (the brief's tolerances: the [S] reference uses the same scheme and
    dt but an unknown biomarker code, e.g. its dV/dt sampling and APD threshold)."""
    b = paced_biomarkers[k]
    v_rest, v_max, dvdt, apd50, apd90, ca_peak = TABLE[ct]
    assert abs(b["V_rest"] - v_rest) <= 0.5
    assert b["APD90"] == pytest.approx(apd90, rel=0.01)
    assert b["APD50"] == pytest.approx(apd50, rel=0.03)
    assert b["V_max"] == pytest.approx(v_max, rel=0.03)
    assert b["dVdt_max"] == pytest.approx(dvdt, rel=0.03)
    assert b["Ca_i_peak"] * 1e3 == pytest.approx(ca_peak, rel=0.03)


def test_fatp_series(paced_biomarkers):
    """I_KATP: docs/models.md epi APD90 and peak Ca_i vs f_ATP after 300 beats [S]. APD90 within
    1 % (as in the table), peak Ca_i within 0.02 uM (the [S] values are given to 0.01 uM, and
    the table's 3 % of ~0.5 uM). V_rest: docs/models.md says it moves by under 0.5 mV; measured
    here -0.05, -0.15, -0.35, -0.63 mV at f_ATP 0.001 .. 0.01, so the 0.5 mV bound is
    asserted up to f_ATP 0.005 (the paper's 0.5 %), and at 0.01 only the direction (towards
    E_K, monotone) -- the 0.63 mV is reported as a discrepancy, not hidden by a wider bound."""
    base = paced_biomarkers[0]
    v_rest = [base["V_rest"]]
    for k, (f, (apd90, ca_peak)) in enumerate(FATP.items(), start=3):
        b = paced_biomarkers[k]
        assert b["APD90"] == pytest.approx(apd90, rel=0.01), f
        assert abs(b["Ca_i_peak"] * 1e3 - ca_peak) <= 0.02, f
        if f <= 0.005:
            assert abs(b["V_rest"] - base["V_rest"]) < 0.5, f
        v_rest.append(b["V_rest"])
    assert np.all(np.diff(v_rest) < 0)


def test_hyperkalemia_resting_potential():
    """Quiescent epi for 60 s at Ko 5.4, 10, 14, 20 mM (4 points, one array): docs/models.md
    V_rest -86.4, -70.3, -61.3, -51.4 mV [S]; tolerance 0.5 mV (the table's precision is
    0.1 mV; 0.5 mV is the resting-V tolerance used throughout)."""
    ko = np.array([5.4, 10.0, 14.0, 20.0])
    cell = TT06(4, Ko=ko)
    cell.pace(DT, 6_000_000, stim_amplitude=0.0)
    np.testing.assert_allclose(cell.states[0], [-86.4, -70.3, -61.3, -51.4], atol=0.5)


@pytest.mark.parametrize("v_scheme", ["euler", "rush_larsen"])
def test_apd90_converges_in_dt(v_scheme):
    """First-beat epi APD90 at dt 0.05, 0.02, 0.01, 0.005 ms (4 separate runs), V by forward
    Euler or by generalized Rush-Larsen. Either step is first order, so successive differences
    shrink like dt: the observed
    order p from the triple (0.02, 0.01, 0.005) must lie in [0.6, 1.6] and the dt 0.01 value
    is within 1 ms of the dt 0.005 one. (The stimulus window, inclusive at both ends like the
    CellML, also lasts 1 ms + dt: another O(dt) term.)"""
    apd = {}
    for dt in (0.05, 0.02, 0.01, 0.005):
        n = int(round(600 / dt))
        cell = TT06(1, v_scheme=v_scheme)
        rec = cell.pace(dt, n, stim_start=STIM_START, record_every=1)
        apd[dt] = ap_biomarkers(np.arange(n) * dt, rec[:, 0, 0], STIM_START)["APD90"]

    def order(a, b, c):  # A = A0 + C dt^p at dt = a, b = a/2, c = b/2
        return math.log2(abs(apd[a] - apd[b]) / abs(apd[b] - apd[c]))

    p = order(0.02, 0.01, 0.005)
    print(f"APD90 {apd}; observed order (0.02, 0.01, 0.005): {p:.2f}")
    assert 0.6 <= p <= 1.6
    assert abs(apd[0.01] - apd[0.005]) < 1.0


# --------------------------------------------------------------------------------------------
def _nernst(cell):
    p = cell.params
    rtf = p.R * p.T / p.F
    s = cell.states
    e_na = rtf * np.log(p.Na_o / s[STATE_NAMES.index("Na_i")])
    e_k = rtf * np.log(cell.Ko / s[STATE_NAMES.index("K_i")])
    return e_na, e_k


def _iion(cell, v):
    out = np.empty(cell.num_points)
    cell.ionic_current(np.asarray(v, dtype=float), out)
    return out


def test_isac_non_specific_part_vanishes_unstretched():
    """For lambda <= 1 only I_Ko remains: I_ion(sac) - I_ion(no sac) = G_Ko g_Ko (V - E_K) /
    (1 + exp(-(10 + V)/45)), g_Ko = 3 (lambda - 1) + 0.7 (the paper's formula, by hand)."""
    v = np.linspace(-90, 40, 27)
    for lam in (0.9, 0.97, 1.0):
        on = TT06(v.size, sac=True, stretch=lam)
        off = TT06(v.size, sac=False, stretch=lam)
        _, e_k = _nernst(on)
        expected = on.params.G_Ko * (3 * (lam - 1) + 0.7) * (v - e_k) / (1 + np.exp(-(10 + v) / 45))
        np.testing.assert_allclose(_iion(on, v) - _iion(off, v), expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("v_R", [-20.0, -10.0, 0.0])
def test_isac_non_specific_reverses_at_vR(v_R):
    """With E_Na = 65 and E_K = -85 mV (Na_i, K_i set accordingly) the non-specific current
    I_sac,Na + I_sac,K is zero at V = v_R and changes sign there (G_Ko = 0 isolates it)."""
    params = dataclasses.replace(TT06Parameters(), G_Ko=0.0, v_R=v_R)
    rtf = params.R * params.T / params.F
    cells = [TT06(3, params=params, sac=s, stretch=1.05) for s in (True, False)]
    for c in cells:
        c.states[STATE_NAMES.index("Na_i")] = params.Na_o * math.exp(-65.0 / rtf)
        c.states[STATE_NAMES.index("K_i")] = 5.4 * math.exp(85.0 / rtf)
    v = np.array([v_R - 10.0, v_R, v_R + 10.0])
    i_n = _iion(cells[0], v) - _iion(cells[1], v)
    assert abs(i_n[1]) < 1e-12
    assert i_n[0] < 0 < i_n[2]
    # magnitude: G_sac g_sac (V - v_R) (1 + r), r = -(v_R+85)/(v_R-65), from the two terms
    r = -(v_R + 85.0) / (v_R - 65.0)
    np.testing.assert_allclose(i_n[2], params.G_sac * 0.5 * 10.0 * (1 + r), rtol=1e-9)


def test_sac_switch_S2_vs_S3():
    """sac=False (the paper's S2): stretch does not enter I_ion at all; sac=True (S3): it does."""
    v = np.linspace(-85, 30, 6)
    off = [_iion(TT06(6, sac=False, stretch=lam), v) for lam in (1.0, 1.08)]
    on = [_iion(TT06(6, sac=True, stretch=lam), v) for lam in (1.0, 1.08)]
    np.testing.assert_array_equal(off[0], off[1])
    assert np.all(np.abs(on[1] - on[0]) > 1e-4)


def test_isac_shortens_apd_as_calibrated():
    """The documented calibration of G_Ko (TT06Parameters): epi APD90 after 10 beats shortens
    by 8-12 % with I_sac on at lambda = 1 (calibrated to 9.8 % at 20 beats; the paper's Case
    1 reports ~10 %), and a 5 % stretch shortens it further (g_Ko grows to 0.85 and the
    non-specific current adds). Points: sac off; on at 1.0; on at 1.05."""
    cells = [TT06(1), TT06(2, sac=True, stretch=np.array([1.0, 1.05]))]
    apd = []
    for c in cells:
        t, rec = _last_beat(c, 10)
        apd += [ap_biomarkers(t, rec[:, 0, k], STIM_START)["APD90"] for k in range(c.num_points)]
    shortening = 1 - np.array(apd[1:]) / apd[0]
    print(f"APD90 off/on(1.0)/on(1.05): {apd}; shortening {shortening}")
    assert 0.08 <= shortening[0] <= 0.12
    assert shortening[1] > shortening[0]


# --------------------------------------------------------------------------------------------
def test_ical_singularity_is_smooth():
    """I_CaL's GHK factor has a removable singularity at V = 15 mV; I_ion must be finite and
    smooth through it: on a 2e-6 mV grid across the switch to the Taylor branch (|V-15| <
    ~1.3e-3 mV) the first differences stay within 1e-10 of the analytic slope times h
    (round-off level: I ~ 1, h ~ 1e-6), and I(15) equals the midpoint of I(15 -/+ 1e-3) to
    O(h^2) (curvature ~ 1e-3 per mV^2 -> 1e-9)."""
    v = 15.0 + np.linspace(-3e-3, 3e-3, 3001)
    cell = TT06(v.size)
    cell.states[STATE_NAMES.index("d")] = 0.5  # open the channel so I_CaL dominates
    i = _iion(cell, v)
    assert np.all(np.isfinite(i))
    di = np.diff(i)
    assert np.max(np.abs(di - np.median(di))) < 1e-10
    c3 = TT06(3)
    c3.states[STATE_NAMES.index("d")] = 0.5
    i3 = _iion(c3, np.array([15.0 - 1e-3, 15.0, 15.0 + 1e-3]))
    assert abs(i3[1] - 0.5 * (i3[0] + i3[2])) < 1e-8


@pytest.mark.parametrize("v_scheme", ["euler", "rush_larsen"])
def test_lookup_tables_match_exact_formulas(v_scheme):
    """lut=True (default) vs lut=False over one beat at dt 0.01 ms, for epi/endo/M, Ko 20,
    f_ATP 0.005 and stretch 1.05 with I_sac, either V step: the tables interpolate every 0.01 mV, error
    <= dV^2/8 max|f''| ~ 1e-7 relative per step; measured over a beat: |dV| <= 1.0e-5 mV,
    gates <= 3e-7. Tolerances 1e-4 mV and 1e-5 (10x margin; a wrong column or an off-by-one
    row would give errors of order 1e-2 and more)."""
    kw = dict(cell_type=np.array([0, 1, 2, 0, 0, 0], dtype=np.int8),
              Ko=np.array([5.4, 5.4, 5.4, 20.0, 5.4, 5.4]),
              f_atp=np.array([0, 0, 0, 0, 0.005, 0]), stretch=np.array([1, 1, 1, 1, 1, 1.05]),
              sac=True, v_scheme=v_scheme)
    recs = [TT06(6, lut=lut, **kw).pace(DT, STEPS_PER_BEAT, stim_start=STIM_START,
                                         record_every=10) for lut in (True, False)]
    err = np.abs(recs[0] - recs[1]).max(axis=(0, 2))
    assert err[0] < 1e-4
    assert np.all(err[1:13] < 1e-5)          # gates
    span = recs[1].max(axis=(0, 2)) - recs[1].min(axis=(0, 2))
    assert np.all(err[13:] < 1e-5 * span[13:])  # concentrations, R'


def test_lookup_tables_fall_back_outside_their_range():
    """Outside the tables (V in [-150, 100], V - E_K in [-150, 300] mV) the exact formulas
    are used: the same step as lut=False to round-off."""
    v = np.array([-300.0, -250.0, 250.0, 320.0])   # V - E_K also outside its table
    cells = [TT06(4, lut=lut) for lut in (True, False)]
    out = [np.empty(4), np.empty(4)]
    for c, o in zip(cells, out):
        c.step(v, DT, o)
    np.testing.assert_allclose(cells[0].states, cells[1].states, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(out[0], out[1], rtol=1e-12)


def test_state_layout_and_initial_states(tt06_data):
    """19 states, V first, CellML names; initial states per point from its cell type."""
    import json
    ref = json.loads((tt06_data / "tt06_params.json").read_text())
    cell = TT06(3, cell_type=["M", "epi", "endo"])
    assert cell.states.shape == (19, 3) and cell.state_names[0] == "V"
    for k, ct in enumerate(("M", "epi", "endo")):
        assert set(STATE_NAMES) == set(ref[ct]["initial_state"])
        for name, value in ref[ct]["initial_state"].items():
            assert cell.state_row(name)[k] == value
    d = TT06Parameters()
    for name, value in ref["epi"]["parameters"].items():
        if hasattr(d, name):
            assert getattr(d, name) == value, name
    assert (d.g_Ks_M, d.g_to_endo) == (ref["M"]["parameters"]["g_Ks"],
                                       ref["endo"]["parameters"]["g_to"])


def test_step_writes_iion_and_holds_v():
    """base.CellModel.step: states[0] = v^n, I_ion(v^n, states^{n+1}) == ionic_current after."""
    cell = TT06(4, cell_type=np.array([0, 1, 2, 0], dtype=np.int8), f_atp=0.005, sac=True,
                stretch=1.03)
    v = np.array([-85.0, -20.0, 10.0, 30.0])
    iion = np.empty(4)
    cell.step(v, DT, iion)
    np.testing.assert_array_equal(cell.states[0], v)
    # step() carries E_Na..E_Ca over the step by the log(1+x) series, ionic_current() takes
    # libm logs: the two agree to round-off (I_ion ~ 1, ulp ~ 2e-16)
    np.testing.assert_allclose(iion, _iion(cell, v), rtol=0, atol=1e-13)


def test_log_ratio_series_is_exact_to_roundoff():
    from emsolver.ionic.tt06 import _log_ratio
    old = 0.137
    for x in (0.0, 1e-12, -3e-8, 2e-5, -9.9e-4, 9.9e-4, 2e-3, -0.3, 4.0):
        new = old * (1.0 + x)
        # log1p of the relative change is the accurate reference (log(new/old) itself carries
        # an absolute error of ulp(1) = 2e-16, which is what the series avoids)
        assert _log_ratio(new, old) == pytest.approx(math.log1p((new - old) / old), rel=1e-14)


def test_cache_follows_rewritten_fields_and_rewound_states():
    """The per-point cache (Ko factors, reversal potentials) must never go stale: a solver
    that rewrites Ko in place, or rewinds the states, gets what a fresh cell would give."""
    n, steps = 3, 300
    v = np.array([-85.0, -30.0, 20.0])

    def run(cell, k):
        out = np.empty(n)
        for _ in range(k):
            cell.step(v, DT, out)
        return out

    cell = TT06(n, f_atp=0.005, sac=True, stretch=1.03)
    run(cell, steps)
    cell.Ko[:] = 10.0                                   # in place, as the solver does
    saved = cell.states.copy()
    a = run(cell, steps)
    fresh = TT06(n, Ko=10.0, f_atp=0.005, sac=True, stretch=1.03)
    fresh.states[:] = saved
    np.testing.assert_allclose(a, run(fresh, steps), rtol=0, atol=1e-12)
    cell.states[:] = saved                              # rewind (CoupledSolver.rewind)
    np.testing.assert_allclose(run(cell, steps), a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cell.states, fresh.states, rtol=1e-12, atol=0)


@pytest.mark.parametrize("kwargs,match", [
    (dict(cell_type="purkinje"), "unknown cell type"),
    (dict(cell_type=np.array([0, 3])), "cell_type codes"),
    (dict(Ko=-1.0), "Ko"),
    (dict(f_atp=1.5), "f_atp"),
    (dict(f_atp=-0.1), "f_atp"),
    (dict(stretch=0.0), "stretch"),
    (dict(v_scheme="rk4"), "v_scheme"),
])
def test_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TT06(2, **kwargs)


def test_bad_dt():
    cell = TT06(2)
    with pytest.raises(ValueError, match="dt"):
        cell.step_godunov(0.0)
    with pytest.raises(ValueError, match="dt"):
        cell.step(np.zeros(2), -0.01)
