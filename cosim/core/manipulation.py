"""Manipulations: settings changed during a run at given ticks (libcosim's manipulators).

A manipulation is ``(tick, input, value)`` with ``input`` = ``"component.name"``: at the
start of ``tick``, before any component samples, the master calls
``component.set_parameter(name, value)``. A run records every manipulation it applied
(``Result.manipulations``), so a run steered live replays to the same bits.
"""

from __future__ import annotations

import bisect
import math

from cosim.core.errors import ConfigurationError

__all__ = ["Schedule"]


class Schedule:
    """A fixed list of manipulations, as a manipulator (``due(tick)``)."""

    def __init__(self, manipulations, master):
        by_tick: dict[int, list] = {}
        for i, m in enumerate(manipulations):
            try:
                tick, target, value = m
                tick, value = int(tick), float(value)
            except (TypeError, ValueError):
                raise ConfigurationError("master", f"manipulation {i}: {m!r}",
                                         variable="manipulations",
                                         expected="(tick, 'component.name', value)") from None
            if tick < 0 or not math.isfinite(value) or "." not in str(target):
                raise ConfigurationError("master", f"manipulation {i}: {m!r}",
                                         variable="manipulations", expected="a tick >= 0, "
                                         "'component.name' and a finite value")
            comp = str(target).partition(".")[0]
            if comp not in master.components:
                raise ConfigurationError(comp, f"manipulation {i} names no component",
                                         variable=str(target), expected="one of: "
                                         + ", ".join(master.components))
            by_tick.setdefault(tick, []).append((str(target), value))
        self._by_tick = by_tick
        self._ticks = sorted(by_tick)

    def due(self, tick: int):
        return self._by_tick.get(tick, ())

    def next_due(self, tick: int) -> float:
        """The first tick from ``tick`` with a manipulation (inf: none left)."""
        i = bisect.bisect_left(self._ticks, tick)
        return self._ticks[i] if i < len(self._ticks) else math.inf
