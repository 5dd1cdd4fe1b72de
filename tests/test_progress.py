"""The progress lines' ETA (emsolver/progress.py) with a fake clock: no ETA from the first step,
which carries the compilation; then the rate over the steps since the previous line."""
import pytest

from emsolver.progress import Progress, RateEstimate

pytestmark = pytest.mark.serial


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def run(step_seconds, dt=0.1, t_end=None, min_steps=10):
    """Drive Progress through len(step_seconds) steps of dt; returns the logged lines."""
    clock, lines = FakeClock(), []
    t_end = t_end if t_end is not None else dt * len(step_seconds)
    show = Progress(t_end, clock=clock, min_steps=min_steps, emit=lines.append)
    t = 0.0
    for s in step_seconds:
        clock.now += s
        t += dt
        show(t)
    return lines


def eta_of(line):
    text = line.split("ETA")[1].split("s")[0].strip()
    return None if text == "--" else float(text)


def test_first_step_compilation_gives_no_eta():
    """The cold start of the default case: step 1 takes 20 s (compiling), the others 5 ms.
    The old estimate elapsed * (t_end - t) / t said ~80000 s at the first line; now the first
    line has no ETA and the 5 % line extrapolates the measured 5 ms per step only."""
    steps = [20.0] + [0.005] * 3999                 # 4000 steps of 0.1 ms = 400 ms
    lines = run(steps)
    assert len(lines) == 20
    assert eta_of(lines[0]) is None and "elapsed    20.0 s" in lines[0]
    # line 2 is at t = 20.1 ms (step 201): 3799 steps of 5 ms remain
    assert eta_of(lines[1]) == pytest.approx(3799 * 0.005, abs=0.06)
    for line in lines[1:]:                        # every later ETA is the true remaining time
        t = float(line.split("t =")[1].split("/")[0])
        assert eta_of(line) == pytest.approx((400.0 - t) / 0.1 * 0.005, abs=0.06)


def test_rate_follows_recent_steps():
    """The run slows down tenfold halfway: the ETA after one more line uses the new rate,
    not the average since the start."""
    steps = [1.0] + [0.01] * 1999 + [0.1] * 2000
    lines = run(steps)
    late = [ln for ln in lines if float(ln.split("t =")[1].split("/")[0]) > 250][0]
    t = float(late.split("t =")[1].split("/")[0])
    assert eta_of(late) == pytest.approx((400.0 - t) / 0.1 * 0.1, rel=1e-6)


def test_eta_waits_for_min_steps_and_windows_grow_on_short_runs():
    """A run of 30 steps logs a line every 1.5 steps; the window keeps growing until it holds
    min_steps steps, so an ETA appears from the line after step 11 on, and is exact."""
    lines = run([5.0] + [1.0] * 29, dt=1.0, min_steps=10)
    etas = [(float(ln.split("t =")[1].split("/")[0]), eta_of(ln)) for ln in lines]
    assert all(e is None for t, e in etas if t < 11)
    measured = [(t, e) for t, e in etas if e is not None]
    assert measured and measured[0][0] <= 12
    for t, e in measured:
        assert e == pytest.approx(30 - t)


def test_restarted_run_measures_from_its_own_first_step():
    """A run restarted at t = 200 ms (the first call sees t > 0): the same rule."""
    clock, lines = FakeClock(), []
    show = Progress(400.0, clock=clock, emit=lines.append)
    t = 200.0
    for k in range(2000):
        clock.now += 30.0 if k == 0 else 0.002
        t += 0.1
        show(t)
    assert eta_of(lines[0]) is None
    assert all(eta_of(ln) == pytest.approx((400.0 - float(ln.split("t =")[1].split("/")[0]))
                                           * 0.02, abs=0.01) for ln in lines[1:])


def test_disabled_logs_nothing_and_bad_window_is_refused():
    clock, lines = FakeClock(), []
    show = Progress(10.0, enabled=False, clock=clock, emit=lines.append)
    for k in range(20):
        clock.now += 1
        show(0.5 * (k + 1))
    assert lines == []
    with pytest.raises(ValueError, match="min_steps"):
        RateEstimate(min_steps=0)
    est = RateEstimate(min_steps=1, clock=clock)
    assert est.eta(10.0) is None                  # nothing measured yet
