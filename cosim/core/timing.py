"""Controller timing as on a real computer: jitter, latency and dropped samples.

A sampled component (a controller, a sensor: one stepped with feedthrough) added with
``Master.add(component, period=..., timing=Timing(...))`` is sampled and publishes as
follows (P its period in ticks; docs/semantics.md, "Timing"):

- the j-th sample's nominal tick is j P; it is taken at tick s_j = j P + J_j: the
  component reads its inputs as they are at that tick and steps;
- its outputs are published at tick s_j + L_j and hold until the next publication;
  readers see them from that tick on (a latency of 0: within the tick, as without
  timing);
- with probability ``drop`` a sample is lost: the component is not stepped for it (no
  input read, no state change), nothing is published, the held value stays;
- before its first publication a component's outputs are its start values;
- a sample's step runs from its tick to the next sample that will be taken (an FMU's
  communication points stay contiguous; a discrete block steps once a sample);
- J_j and L_j are each seconds (a whole multiple of the base step), a discrete
  distribution ``{seconds: probability}`` or ``("uniform", lo, hi)`` (every whole tick
  from lo to hi, equally likely); the draws are independent per sample, from the
  component's own random stream, derived from the master's seed and the component's
  place in the system (the noise modifiers' streams are untouched): the same seed gives
  the same bits, and ``Timing()`` the bits of no timing;
- ``trace=`` a CSV file (columns ``sample, jitter_s, latency_s, dropped``; a row a
  sample, in order from sample 0) replays a measured timing instead of the draws; a
  trace with fewer samples than the run needs is refused before the first tick;
- a jitter of a period or more is refused (a sample would fall into the next one's
  period); a latency may exceed the period: publications are applied in sample order,
  so a sample's output that would arrive after a later sample's is dropped.
"""

from __future__ import annotations

import collections
import csv
import math
import os

import numpy as np

from cosim.core.errors import ConfigurationError
from cosim.core.ticks import to_ticks

__all__ = ["Timing", "TimingSchedule", "distribution", "read_trace"]

#: the spawn key of the timing streams (SeedSequence(seed, spawn_key=(TIMING_KEY, i)))
TIMING_KEY = 0x74696D65  # "time"


class Timing:
    """A sampled component's timing (see the module's docstring).

    Parameters
    ----------
    jitter, latency : float, dict or tuple
        Seconds, ``{seconds: probability}``, or ``("uniform", lo, hi)``.
    drop : float
        The probability that a sample is lost, in [0, 1].
    trace : str or path, optional
        A measured timing to replay (CSV: ``sample, jitter_s, latency_s, dropped``);
        then ``jitter``, ``latency`` and ``drop`` must be left at their defaults.

    Examples
    --------
    >>> from cosim.core.timing import Timing
    >>> t = Timing(jitter={0.0: 0.5, 0.001: 0.5}, latency=0.005, drop=0.1)
    >>> t.drop
    0.1
    """

    def __init__(self, jitter=0.0, latency=0.0, drop: float = 0.0, trace=None):
        self.jitter, self.latency = jitter, latency
        self.trace = None if trace is None else os.fspath(trace)
        try:
            self.drop = float(drop)
        except (TypeError, ValueError):
            self.drop = math.nan
        if not 0.0 <= self.drop <= 1.0:
            raise ConfigurationError("timing", f"drop={drop!r}", variable="drop",
                                     expected="a probability in [0, 1]")
        if self.trace is not None and (jitter, latency, self.drop) != (0.0, 0.0, 0.0):
            raise ConfigurationError("timing", "a trace and jitter, latency or drop",
                                     variable="trace", expected="a trace alone (it gives "
                                     "every sample's jitter, latency and loss)")

    def __repr__(self) -> str:
        if self.trace is not None:
            return f"Timing(trace={self.trace!r})"
        return f"Timing(jitter={self.jitter!r}, latency={self.latency!r}, drop={self.drop!r})"

    def schedule(self, component: str, h: float, period: int,
                 rng: np.random.Generator, ticks: int | None = None) -> "TimingSchedule":
        """The timing of ``component`` (period ``period`` ticks, base step ``h``) for one
        run of ``ticks`` ticks (None: without an end), drawing from ``rng``; refuses what
        cannot be (one line naming it)."""
        if self.trace is not None:
            rows = read_trace(component, self.trace, h)
            need = 0 if ticks is None else ticks // period + 1  # samples at j P <= ticks
            if len(rows) < need:
                raise ConfigurationError(component, f"the timing trace {self.trace} has "
                                         f"{len(rows)} samples", variable="timing.trace",
                                         expected=f"at least the run's {need} samples")
            jitter = ([max((r[0] for r in rows if r[0] is not None), default=0)], [1.0])
            latency = ([0], [1.0])
        else:
            rows = None
            jitter = distribution(component, "jitter", self.jitter, h)
            latency = distribution(component, "latency", self.latency, h)
        if max(jitter[0]) >= period:
            raise ConfigurationError(component, f"a jitter of {max(jitter[0]) * h:g} s "
                                     f"reaches the next sample (period {period * h:g} s)",
                                     variable="timing.jitter",
                                     expected="a jitter shorter than the period")
        return TimingSchedule(period, jitter, latency, self.drop, rng, trace=rows)


def read_trace(component: str, path: str, h: float) -> list:
    """The samples of a timing trace: ``[(jitter ticks or None if dropped, latency
    ticks)]`` in sample order. The CSV has a header ``sample, jitter_s, latency_s,
    dropped`` and a row a sample, numbered 0, 1, ...; ``dropped`` is 0/1 or
    false/true. Anything else is refused in one line naming the file and the row."""
    def bad(row, what, expected):
        return ConfigurationError(component, f"timing trace {path}, row {row}: {what}",
                                  variable="timing.trace", expected=expected)
    try:
        with open(path, newline="") as f:
            lines = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigurationError(component, f"timing trace {path}: cannot be read "
                                 f"({type(exc).__name__})", variable="timing.trace",
                                 expected="a readable CSV file") from None
    header = [c.strip() for c in lines[0]] if lines else []
    cols = ("sample", "jitter_s", "latency_s", "dropped")
    if not all(c in header for c in cols):
        raise bad(1, f"header {header}", "the columns " + ", ".join(cols))
    at = [header.index(c) for c in cols]
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        if not any(c.strip() for c in line):
            continue
        if len(line) < len(header):
            raise bad(n, f"{len(line)} fields", f"{len(header)} fields")
        sample, jit, lat, dropped = (line[i].strip() for i in at)
        if sample != str(len(rows)):
            raise bad(n, f"sample {sample!r}", f"sample {len(rows)} (rows in order from 0)")
        if dropped.lower() not in ("0", "1", "false", "true"):
            raise bad(n, f"dropped {dropped!r}", "0, 1, false or true")
        j = to_ticks(component, f"timing trace row {n} jitter_s", jit, h, allow_zero=True)
        lt = to_ticks(component, f"timing trace row {n} latency_s", lat, h, allow_zero=True)
        rows.append((None if dropped.lower() in ("1", "true") else j, lt))
    return rows


def distribution(component: str, what: str, spec, h: float):
    """(ticks, probabilities) of a jitter or latency specification."""
    variable = f"timing.{what}"
    if isinstance(spec, tuple) and len(spec) == 3 and spec[0] == "uniform":
        lo = to_ticks(component, f"{what} {spec[1]!r}", spec[1], h, allow_zero=True)
        hi = to_ticks(component, f"{what} {spec[2]!r}", spec[2], h, allow_zero=True)
        if hi < lo:
            raise ConfigurationError(component, f"{what} uniform from {spec[1]} to {spec[2]}",
                                     variable=variable, expected="lo <= hi")
        ticks = list(range(lo, hi + 1))
        return ticks, [1.0 / len(ticks)] * len(ticks)
    if isinstance(spec, dict):
        if not spec:
            raise ConfigurationError(component, f"{what} {{}} has no values",
                                     variable=variable, expected="{seconds: probability}")
        ticks = [to_ticks(component, f"{what} {s!r}", s, h, allow_zero=True) for s in spec]
        probs = []
        for p in spec.values():
            try:
                probs.append(float(p))
            except (TypeError, ValueError):
                probs.append(math.nan)
        if not all(0.0 <= p <= 1.0 for p in probs) or abs(sum(probs) - 1.0) > 1e-9:
            raise ConfigurationError(component, f"the probabilities of {what} "
                                     f"{spec!r} sum to {sum(probs):g}", variable=variable,
                                     expected="probabilities in [0, 1] that sum to 1")
        return ticks, probs
    return [to_ticks(component, what, spec, h, allow_zero=True)], [1.0]


class TimingSchedule:
    """One run's timing of one component: where its samples fall and when their
    outputs are published. The samples are drawn in sample order (jitter, latency, loss,
    three draws a sample whatever their distributions), as far ahead as a step needs:
    a component's step runs from its sample to the next sample that will be taken, so
    that an FMU's communication points stay contiguous."""

    #: a tick's schedule entry that is a timing, not an algebraic loop
    is_loop = False

    def __init__(self, period: int, jitter, latency, drop: float, rng, trace=None):
        self.period, self.drop, self.rng = period, drop, rng
        self._trace = trace       # [(jitter ticks or None, latency ticks)]: a replay
        self._jitter, self._latency = jitter, latency
        self._ahead: collections.deque = collections.deque()  # (index, nominal, tick, delay)
        self._drawn = 0           # samples drawn so far
        self.published = -1       # the index of the last sample published
        self.pending: list = []   # (tick, sample index, outputs) waiting for their tick
        self.samples = 0          # samples taken
        self.dropped = 0          # samples lost

    def _pick(self, dist) -> int:
        ticks, probs = dist
        if len(ticks) == 1:
            return ticks[0]
        return ticks[int(self.rng.choice(len(ticks), p=probs))]

    def _draw(self) -> None:
        """The next sample: its jitter, its latency, whether it is lost (tick None)."""
        nominal = self._drawn * self.period
        if self._trace is not None:
            # past the trace's end (only a step's look-ahead beyond the run's end, or a
            # run without an end): nominal samples
            j, lat = self._trace[self._drawn] if self._drawn < len(self._trace) else (0, 0)
            self._ahead.append((self._drawn, nominal, None if j is None else nominal + j,
                                lat))
            self._drawn += 1
            return
        j = self._pick(self._jitter)
        lat = self._pick(self._latency)
        lost = self.drop > 0.0 and (self.drop >= 1.0 or self.rng.random() < self.drop)
        self._ahead.append((self._drawn, nominal, None if lost else nominal + j, lat))
        self._drawn += 1

    def _head(self):
        if not self._ahead:
            self._draw()
        return self._ahead[0]

    def due(self, k: int) -> bool:
        """Whether the component samples at tick ``k`` (a lost sample is counted and
        passed over at its nominal tick)."""
        while True:
            _, nominal, tick, _ = self._head()
            if tick is None:
                if k >= nominal:  # this sample is lost: on to the next
                    self.dropped += 1
                    self._ahead.popleft()
                    continue
                return False
            return k == tick

    def step_length(self, k: int) -> int:
        """The ticks from the sample at ``k`` to the next sample that will be taken
        (drawn ahead as far as that needs)."""
        i = 1
        while True:
            while len(self._ahead) <= i:
                self._draw()
            tick = self._ahead[i][2]
            if tick is not None:
                return tick - k
            i += 1

    def taken(self, k: int, outputs) -> int | None:
        """The sample at ``k`` is taken with ``outputs``: returns the tick they are
        published at, or None where that is now (latency 0)."""
        index, _, _, delay = self._ahead.popleft()
        self.samples += 1
        at = k + delay
        if at == k:
            self.published = index
            return None
        self.pending.append((at, index, outputs))
        return at

    def publications(self, k: int) -> list:
        """The outputs published at tick ``k``, in sample order; one older than a
        sample already published is dropped (publications never go back in time)."""
        if not self.pending:
            return []
        now = sorted((p for p in self.pending if p[0] == k), key=lambda p: p[1])
        if not now:
            return []
        self.pending = [p for p in self.pending if p[0] != k]
        out = []
        for _, index, y in now:
            if index > self.published:
                self.published = index
                out.append(y)
        return out
