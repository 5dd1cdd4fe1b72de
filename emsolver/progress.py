"""The run's progress lines: one every ~5 % of the simulated time, with an ETA from a measured
rate.

The rate is simulated ms per wall-clock second over the steps since the previous line (the
last ~5 % of the run; longer where that held fewer than `min_steps` steps), the first step of
the run left out: that step carries the one-off
costs (numba and FFCx compilation on a new machine, the first factorisation), which made the
old estimate elapsed * (t_end - t) / t read "ETA 50757.5 s" for a 40 s run. An ETA is printed
only once that window holds at least `min_steps` steps; before, the line says "ETA --".
A restarted run (t starting above 0) is measured the same way.
"""
from __future__ import annotations

import time

from .log import logger

__all__ = ["Progress", "RateEstimate"]


class RateEstimate:
    """Simulated time per wall second over a window of steps; the window restarts at each
    `restart()` and never contains the first step after construction."""

    def __init__(self, min_steps: int = 10, clock=time.perf_counter):
        if min_steps < 1:
            raise ValueError(f"min_steps must be >= 1, got {min_steps}")
        self.min_steps = min_steps
        self.clock = clock
        self.start = None        # (wall, t) where the window opens: after the first step
        self.last = None         # (wall, t) of the latest step
        self.steps = 0           # steps inside the window
        self.first_seen = False

    def step(self, t: float) -> None:
        """Record that a step has just ended at simulated time t."""
        now = (self.clock(), float(t))
        if not self.first_seen:          # the first step's end opens the first window
            self.first_seen = True
            self.start = now
        elif self.start is not None:
            self.steps += 1
        self.last = now

    def restart(self) -> None:
        """Open a new window at the latest step, once the current one has measured a rate
        (a window of fewer than min_steps steps keeps growing, so that a run of few steps
        per line still gets an ETA)."""
        if self.steps >= self.min_steps:
            self.start, self.steps = self.last, 0

    def rate(self) -> float | None:
        """ms of simulated time per wall second over the window, or None while it holds fewer
        than min_steps steps (or no wall time has passed)."""
        if self.start is None or self.steps < self.min_steps:
            return None
        wall = self.last[0] - self.start[0]
        sim = self.last[1] - self.start[1]
        if wall <= 0.0 or sim <= 0.0:
            return None
        return sim / wall

    def eta(self, t_end: float) -> float | None:
        """Wall seconds left to t_end at the measured rate, or None (no rate yet)."""
        r = self.rate()
        if r is None:
            return None
        return max(0.0, t_end - self.last[1]) / r


class Progress:
    """Call it after every step with the simulated time: it logs one line every 5 % of
    t_end with the elapsed wall time and the ETA (RateEstimate over the steps since the
    previous line)."""

    def __init__(self, t_end: float, enabled: bool = True, clock=time.perf_counter,
                 min_steps: int = 10, emit=logger.info):
        self.on = enabled
        self.t_end = t_end
        self.clock = clock
        self.t0 = clock()
        self.next = 0.0
        self.rate = RateEstimate(min_steps, clock)
        self.emit = emit

    def __call__(self, t: float, extra: str = "") -> None:
        if not self.on:
            return
        self.rate.step(t)
        if t < self.next:
            return
        self.next = t + 0.05 * self.t_end
        elapsed = self.clock() - self.t0
        eta = self.rate.eta(self.t_end)
        self.rate.restart()
        eta_text = f"ETA {eta:7.1f} s" if eta is not None else "ETA      -- "
        self.emit(f"  t = {t:8.2f} / {self.t_end:.0f} ms  {100 * t / self.t_end:5.1f} %  "
                  f"elapsed {elapsed:7.1f} s  {eta_text} {extra}")
