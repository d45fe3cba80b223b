"""Seconds to ticks: time in a run is an integer tick count, t = t0 + tick * h.

Every period, delay, stop time and run length must be a whole number of base steps;
:func:`to_ticks` converts or refuses with one line.
"""

from __future__ import annotations

import math

from cosim.core.errors import ConfigurationError

__all__ = ["to_ticks", "run_ticks", "NanosecondClock"]


def to_ticks(component: str, variable: str, seconds: float, h: float, *,
             allow_zero: bool) -> int:
    """Convert seconds to a whole number of ticks or refuse with one line."""
    try:
        seconds = float(seconds)
    except (TypeError, ValueError):
        raise ConfigurationError(component, f"{variable} {seconds!r} is not a number",
                                 variable=variable, expected="seconds") from None
    lowest = 0 if allow_zero else 1
    what = "a non-negative" if allow_zero else "a positive"
    if not math.isfinite(seconds) or seconds < 0 or (seconds == 0 and not allow_zero):
        raise ConfigurationError(component, f"{variable} {seconds:g} s is refused",
                                 variable=variable,
                                 expected=f"{what} integer multiple of the base step {h:g} s")
    ticks = seconds / h
    n = round(ticks)
    if n < lowest or abs(n - ticks) > 1e-9 * max(1.0, ticks):
        raise ConfigurationError(component,
                                 f"{variable} {seconds:g} s is not a multiple of the base step",
                                 variable=variable,
                                 expected=f"{what} integer multiple of {h:g} s")
    return n


def run_ticks(stop_time: float, start_time: float, h: float, *,
              allow_zero: bool = True) -> tuple[float, int]:
    """(t0, ticks) of a run from ``start_time`` to ``stop_time``, or refuse with one
    line: a start time that is not a non-negative number, a stop time (from 0) or a
    run length (from another start) that is not a multiple of ``h``."""
    try:
        t0 = float(start_time)
    except (TypeError, ValueError):
        t0 = math.nan
    if not (math.isfinite(t0) and t0 >= 0):
        raise ConfigurationError("master", f"start time {start_time!r} is refused",
                                 variable="start_time", expected="a non-negative time in s")
    if t0 == 0.0:
        return t0, to_ticks("master", "stop time", stop_time, h, allow_zero=allow_zero)
    try:  # the ticks count the run's length from its start
        length = float(stop_time) - t0
    except (TypeError, ValueError):
        length = stop_time  # refused by to_ticks as not a number
    return t0, to_ticks("master", "run length", length, h, allow_zero=allow_zero)


class NanosecondClock:
    """A step's time as libcosim reckons it: in integer nanoseconds, the base step and
    the start time each truncated to a whole number of them once (as
    ``std::chrono::duration_cast`` does), the step from t_k to t_{k+n} then

        t = (t0_ns + k h_ns) / 1e9,    dt = (t0_ns + (k + n) h_ns) / 1e9 - t,

    so that an FMU stepped by this master receives the very doubles libcosim passes
    (``to_double_time_point``, ``to_double_duration``). Picklable, for a child process.
    """

    def __init__(self, h: float, t0: float = 0.0):
        self.h_ns = int(h * 1e9)
        self.t0_ns = int(t0 * 1e9)

    def __call__(self, tick: int, n: int) -> tuple[float, float]:
        t = (self.t0_ns + tick * self.h_ns) / 1e9
        return t, (self.t0_ns + (tick + n) * self.h_ns) / 1e9 - t

    def __repr__(self) -> str:
        return f"NanosecondClock(h_ns={self.h_ns}, t0_ns={self.t0_ns})"

