"""Sources: constant and time-function outputs, sampled at their period."""

from __future__ import annotations

from cosim.core.component import Component


class Constant(Component):
    """A source that holds constant outputs."""

    feedthrough = True

    def __init__(self, name: str, values: dict[str, float]):
        self.name = name
        self.outputs = tuple(values)
        self._y = [float(v) for v in values.values()]

    def set_inputs(self, values):
        pass

    def do_step(self, tick, n):
        pass

    def get_outputs(self):
        return self._y


class Signal(Component):
    """A source whose outputs are functions of time, sampled at its ticks.

    ``functions`` maps output names to callables f(t) -> float; t is computed from the
    integer tick (t = tick * h), never accumulated.
    """

    feedthrough = True

    def __init__(self, name: str, functions: dict):
        self.name = name
        self.outputs = tuple(functions)
        self._f = list(functions.values())
        self._y = [0.0] * len(self._f)

    def setup(self, h):
        self.h = h
        self._y = [float(f(0.0)) for f in self._f]

    def set_inputs(self, values):
        pass

    def do_step(self, tick, n):
        t = tick * self.h
        self._y = [float(f(t)) for f in self._f]

    def get_outputs(self):
        return self._y
