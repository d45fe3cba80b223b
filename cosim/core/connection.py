"""Connections between components and the modifiers that perturb them.

A connection carries one output of a component to one input of another, with a delay
of whole ticks (a value produced at tick k arrives at tick k + delay) and a chain of
modifiers (libcosim's manipulators): noise, quantisation, saturation, and the
transformations of SSP connections (a gain and offset, a table of values). Modifiers act
when the target samples its input, so a held value keeps its noise sample and a sensor
with period T draws one noise value per measurement.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from cosim.core.errors import ConfigurationError

__all__ = ["Modifier", "GaussianNoise", "Quantize", "Saturate", "Linear", "Mapping",
           "Connection", "apply_chain"]


def apply_chain(modifiers, value):
    """``value`` through ``modifiers`` in order (a connection's chain, an SSP path's)."""
    for m in modifiers:
        value = m.apply(value)
    return value


class Modifier:
    """Base of connection modifiers: ``apply(value) -> value``.

    A modifier that draws random numbers sets ``needs_rng = True``; the master binds a
    fresh seeded generator before every run. One with state resets it in ``reset``.
    """

    needs_rng = False

    def bind(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def reset(self) -> None:
        """Called before every run (after ``bind``)."""

    def apply(self, value: float) -> float:
        raise NotImplementedError


class GaussianNoise(Modifier):
    """Adds zero-mean normal noise of standard deviation ``sigma`` (seeded)."""

    needs_rng = True

    def __init__(self, sigma: float):
        if not sigma >= 0:
            raise ConfigurationError("noise", f"sigma={sigma!r}", variable="sigma",
                                     expected="a standard deviation >= 0")
        self.sigma = float(sigma)

    def apply(self, value):
        return value + self.sigma * float(self.rng.standard_normal())


class Quantize(Modifier):
    """Rounds to the nearest multiple of ``step`` (e.g. a pixel or 0.1 mm)."""

    def __init__(self, step: float):
        if not step > 0:
            raise ConfigurationError("quantize", f"step={step!r}", variable="step",
                                     expected="a quantisation step > 0")
        self.step = float(step)

    def apply(self, value):
        return self.step * math.floor(value / self.step + 0.5)


class Saturate(Modifier):
    """Clips to [lo, hi]."""

    def __init__(self, lo: float, hi: float):
        if not lo <= hi:
            raise ConfigurationError("saturate", f"lo={lo!r} > hi={hi!r}", variable="lo",
                                     expected="lo <= hi")
        self.lo, self.hi = float(lo), float(hi)

    def apply(self, value):
        return min(self.hi, max(self.lo, value))


class Linear(Modifier):
    """``factor * value + offset`` (SSP's LinearTransformation, a unit conversion)."""

    def __init__(self, factor: float = 1.0, offset: float = 0.0):
        self.factor, self.offset = float(factor), float(offset)
        if not (math.isfinite(self.factor) and math.isfinite(self.offset)):
            raise ConfigurationError("linear", f"factor={factor!r}, offset={offset!r}",
                                     variable="factor", expected="finite numbers")

    def apply(self, value):
        return self.factor * value + self.offset


class Mapping(Modifier):
    """A table of values (SSP's Boolean and IntegerMappingTransformation): a value in
    the table becomes its image; one not in it passes unchanged, as SSP says."""

    def __init__(self, table: dict):
        self.table = {float(k): float(v) for k, v in table.items()}

    def apply(self, value):
        return self.table.get(value, value)


class Connection:
    """One output -> one input, with ``delay`` ticks and modifiers.

    The history keeps (tick, value) pairs only while a later delivery can still need
    them, so memory stays bounded by delay / source period.
    """

    def __init__(self, src, src_port: int, dst, dst_port: int, delay: int, modifiers=()):
        self.src, self.src_port, self.dst, self.dst_port = src, src_port, dst, dst_port
        self.delay = delay
        self.modifiers = list(modifiers)
        self._hist: deque = deque()
        self._initial = 0.0

    @property
    def plain(self) -> bool:
        """No delay and no modifier: the input holds the source's output of the tick
        (the master copies it without a call; the recorder reads it at the source)."""
        return not self.delay and not self.modifiers

    def start(self, initial: float) -> None:
        self._initial = initial
        self._hist.clear()

    def publish(self, tick: int, value: float) -> None:
        if self.delay:
            self._hist.append((tick, value))

    def value_at(self, tick: int, current: float) -> float:
        """The value that arrives at ``tick``: the source's value at tick - delay (ZOH)."""
        if self.delay:
            due = tick - self.delay
            hist = self._hist
            while len(hist) > 1 and hist[1][0] <= due:
                hist.popleft()
            value = hist[0][1] if hist and hist[0][0] <= due else self._initial
        else:
            value = current
        return apply_chain(self.modifiers, value)
