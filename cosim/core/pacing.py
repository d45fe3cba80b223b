"""Real-time pacing: a run whose ticks follow the wall clock (libcosim's real-time mode).

:class:`Pacer` is an observer: at tick k it waits (sleeps, it does not spin) until the
wall clock reaches ``start + k h / factor``. A tick reached after that instant is late:
counted, with its lateness, and run at once (never skipped), so the simulated clock
catches up as soon as the loop is fast enough again.
"""

from __future__ import annotations

import math
import time

from cosim.core.errors import ConfigurationError

__all__ = ["Pacer"]


class Pacer:
    """Keeps a run at ``factor`` times real time (1: real time; 2: twice as fast).

    After the run, :meth:`report` gives ``{"factor", "achieved_factor", "late_ticks",
    "max_lateness_s"}``: the simulated time over the wall time of the loop, how many
    ticks were reached after their instant and by how much at most.
    """

    def __init__(self, factor: float = 1.0):
        try:
            factor = float(factor)
        except (TypeError, ValueError):
            factor = math.nan
        if not (factor > 0 and math.isfinite(factor)):
            raise ConfigurationError("master", f"real-time factor {factor!r} is refused",
                                     variable="real_time", expected="a positive factor")
        self.factor = factor
        self.late_ticks = 0
        self.max_lateness_s = 0.0
        self.paused_s = 0.0
        self._wall0 = None
        self._tick = 0

    def shift(self, seconds: float) -> None:
        """The run was paused for ``seconds`` of wall time: the schedule moves on by as
        much, and the paused time counts neither as lateness nor in the achieved factor."""
        self.paused_s += seconds
        if self._wall0 is not None:
            self._wall0 += seconds

    def start(self, run, n_end: int) -> None:
        self._h = run.h
        self._dt = run.h / self.factor  # wall seconds per tick
        self.late_ticks, self.max_lateness_s, self._tick, self.paused_s = 0, 0.0, 0, 0.0
        self._wall_end = None
        self._wall0 = time.perf_counter()

    def observe(self, tick: int) -> None:
        due = self._wall0 + tick * self._dt
        now = time.perf_counter()
        if now < due:
            time.sleep(due - now)
        elif tick > 0:
            self.late_ticks += 1
            self.max_lateness_s = max(self.max_lateness_s, now - due)
        self._tick = tick

    def finish(self, tick: int) -> None:
        self._wall_end = time.perf_counter()
        self._tick = tick

    def report(self) -> dict:
        if self._wall0 is None:  # the run never started
            return {"factor": self.factor, "achieved_factor": None, "late_ticks": 0,
                    "max_lateness_s": 0.0, "paused_s": 0.0}
        # _wall0 moved on by every pause: this is the wall time the run was not paused
        end = self._wall_end if self._wall_end is not None else time.perf_counter()
        wall, sim = end - self._wall0, self._tick * self._h
        return {"factor": self.factor,
                "achieved_factor": sim / wall if wall > 0 else None,
                "late_ticks": self.late_ticks, "max_lateness_s": self.max_lateness_s,
                "paused_s": self.paused_s}
