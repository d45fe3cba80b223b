"""Sources and plain-function blocks: the smallest components a user writes.

:class:`FunctionBlock` turns a Python function ``fn(t, inputs) -> outputs`` into a
component (a controller, a reference, a sensor model in a few lines);
:class:`Signal` is a source of time functions, :class:`Constant` one of constants.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.core.component import Component
from cosim.core.errors import ConfigurationError, SimulationError

__all__ = ["FunctionBlock", "Signal", "Constant", "Replay"]


class FunctionBlock(Component):
    """A plain function as a component, sampled at its period like any other.

    Parameters
    ----------
    name : str
        Component name.
    fn : callable
        ``fn(t, inputs) -> outputs``: ``t`` the sample time in seconds (from the
        integer tick), ``inputs`` a dict of the input values at ``t``; it returns a
        dict with a float for each name of ``outputs`` (a sequence in the order of
        ``outputs`` is accepted too). Held (ZOH) until the next sample.
    inputs : sequence of str
        Input names; ``[]`` makes a source.
    outputs : sequence of str
        Output names.
    feedthrough : bool
        True (default): the outputs at t_k are computed from the inputs at t_k (a
        controller, a sensor). False: ``fn`` is called at the end of each step with the
        inputs held over it, and its outputs belong to that end time (a plant-like
        block; breaks algebraic loops).
    initial : dict, optional
        Outputs before the first step (default 0 for every output; ``fn`` is not called
        before then).

    Raises
    ------
    ConfigurationError
        for duplicate or empty port names; at run time a missing or non-numeric output
        raises SimulationError naming the block, the output and the time.

    Examples
    --------
    >>> import cosim
    >>> gain = cosim.FunctionBlock("gain", lambda t, x: {"y": 2.0 * x["u"]}, ["u"], ["y"])
    >>> gain.inputs, gain.outputs
    (('u',), ('y',))
    """

    def __init__(self, name: str, fn, inputs, outputs, feedthrough: bool = True,
                 initial: dict | None = None):
        if not callable(fn):
            raise ConfigurationError(name, "fn is not callable", variable="fn",
                                     expected="a function fn(t, inputs) -> dict of outputs")
        self.name = name
        self.fn = fn
        self.inputs = tuple(inputs)
        self.outputs = tuple(outputs)
        for kind, names in (("input", self.inputs), ("output", self.outputs)):
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup or any(not isinstance(n, str) or not n for n in names):
                raise ConfigurationError(name, f"bad {kind} names {list(names)}",
                                         variable=dup[0] if dup else kind,
                                         expected=f"distinct non-empty {kind} names")
        if not self.outputs:
            raise ConfigurationError(name, "no outputs", variable="outputs",
                                     expected="at least one output name")
        self.feedthrough = bool(feedthrough)
        self._initial = [float((initial or {}).get(n, 0.0)) for n in self.outputs]
        self.w = [0.0] * len(self.inputs)
        self._y = list(self._initial)

    def setup(self, h: float) -> None:
        self.h = h
        self.w = [0.0] * len(self.inputs)
        self._y = list(self._initial)

    def set_inputs(self, values) -> None:
        self.w = list(values)

    def _call(self, t: float):
        out = self.fn(t, dict(zip(self.inputs, self.w)))
        if isinstance(out, dict):
            try:
                y = [out[n] for n in self.outputs]
            except KeyError as exc:
                raise SimulationError(self.name, "fn returned no value for this output",
                                      variable=exc.args[0], time=t,
                                      expected="a dict with every output") from None
        else:
            y = list(out) if not isinstance(out, (int, float)) else [out]
            if len(y) != len(self.outputs):
                raise SimulationError(self.name, f"fn returned {len(y)} values",
                                      variable="outputs", time=t,
                                      expected=f"{len(self.outputs)} values "
                                      f"({', '.join(self.outputs)})")
        vals = []
        for n, v in zip(self.outputs, y):
            try:
                vals.append(float(v))
            except (TypeError, ValueError):
                raise SimulationError(self.name, f"fn returned {v!r}", variable=n, time=t,
                                      expected="a number") from None
            if not math.isfinite(vals[-1]):
                raise SimulationError(self.name, "output is not finite", variable=n,
                                      time=t, expected="a finite value")
        return vals

    def do_step(self, tick: int, n: int) -> None:
        t = self.t0 + (tick if self.feedthrough else tick + n) * self.h
        self._y = self._call(t)

    def evaluate(self, tick: int) -> None:
        """``fn`` at tick ``tick`` on the inputs just set: an algebraic loop calls it at
        every iteration, so ``fn`` should be a function of its inputs."""
        self._y = self._call(self.t0 + tick * self.h)

    def get_outputs(self):
        return self._y


class Constant(Component):
    """A source that holds constant outputs (``values``: name -> value)."""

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
    integer tick (t = t0 + tick * h), never accumulated.
    """

    feedthrough = True

    def __init__(self, name: str, functions: dict):
        self.name = name
        self.outputs = tuple(functions)
        self._f = list(functions.values())
        self._y = [0.0] * len(self._f)

    def setup(self, h):
        self.h = h
        self._y = [float(f(self.t0)) for f in self._f]

    def set_inputs(self, values):
        pass

    def do_step(self, tick, n):
        t = self.t0 + tick * self.h
        self._y = [float(f(t)) for f in self._f]

    def get_outputs(self):
        return self._y


class Replay(Component):
    """Plays recorded values back tick by tick: output ``name`` at tick k is
    ``columns[name][k // every]`` (the last row is held past the end).

    Parameters
    ----------
    name : str
        Component name.
    columns : dict of str to array
        One value per recorded tick, all of the same length.
    every : int
        The decimation the record was taken with.

    Examples
    --------
    >>> Replay("plate", {"beta": [0.0, 0.1, 0.2], "beta_dot": [0.0, 0.0, 0.0]}).outputs
    ('beta', 'beta_dot')
    """

    feedthrough = True

    def __init__(self, name: str, columns: dict, every: int = 1):
        self.name = name
        self.outputs = tuple(columns)
        # rows of Python floats, cut to the shortest column (numpy does the transposing:
        # a record's columns are arrays, whose items are slow to take one at a time)
        cols = [np.asarray(c, dtype=float) for c in columns.values()]
        n = min((len(c) for c in cols), default=0)
        self._rows = np.column_stack([c[:n] for c in cols]).tolist() if n else []
        if not self._rows:
            raise ConfigurationError(name, "no recorded rows", variable="columns",
                                     expected="at least one row per column")
        self.every = int(every)
        self._y = list(self._rows[0])

    def setup(self, h):
        self.h = h
        self._y = list(self._rows[0])

    def set_inputs(self, values):
        pass

    def do_step(self, tick, n):
        self._y = self._rows[min(tick // self.every, len(self._rows) - 1)]

    def get_outputs(self):
        return self._y
