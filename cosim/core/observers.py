"""Observers: read-only views of a run. The step loop never records by itself.

An observer has three calls: ``start(master, n_end)`` before the first tick,
``observe(tick)`` at every tick after the components due at that tick have sampled,
``finish(tick)`` once at the end (also after a failure).

:class:`Recorder` keeps chosen signals every ``decimation`` ticks in a preallocated
array and writes CSV. A signal is "comp.port" where port is an output of the component
or one of its inputs (the value as delivered to it, after delay and modifiers).
"""

from __future__ import annotations

import csv
import os

import numpy as np

from cosim.core.errors import ConfigurationError
from cosim.core.result import Result

__all__ = ["Recorder"]


class Recorder:
    """Records ``signals`` ("comp.port") under ``names`` every ``decimation`` ticks.

    Parameters
    ----------
    signals : list of str
        "comp.port", an output or an input of a component of the master.
    names : list of str, optional
        Column names (default: the signals themselves).
    decimation : int
        Record every ``decimation``-th tick (tick 0 included).
    """

    def __init__(self, signals, names=None, decimation: int = 1):
        self.signals = list(signals)
        self.names = list(names) if names is not None else list(self.signals)
        if len(self.names) != len(self.signals):
            raise ConfigurationError("recorder", f"{len(self.names)} names for "
                                     f"{len(self.signals)} signals", variable="names",
                                     expected="one name per signal")
        if int(decimation) != decimation or decimation < 1:
            raise ConfigurationError("recorder", f"decimation {decimation!r}",
                                     variable="decimation", expected="a positive integer")
        self.decimation = int(decimation)
        self.rows = 0
        # empty until start(): a run that fails before its first tick still has a record
        self.h = 0.0
        self.ticks = np.zeros(0, dtype=np.int64)
        self.data = np.zeros((0, len(self.signals)))

    def start(self, master, n_end: int) -> None:
        self.h = master.h
        getters = []
        for sig in self.signals:
            comp_name, _, port = sig.partition(".")
            if comp_name not in master.components:
                raise ConfigurationError("recorder", f"unknown signal '{sig}'", variable=sig,
                                         expected="a component among: "
                                         + ", ".join(master.components))
            comp = master.components[comp_name]
            # the master's value tables are read directly (no call per value): the
            # observer runs every tick
            if port in comp.outputs:
                getters.append((master.output_values, comp_name, comp.outputs.index(port)))
            elif port in comp.inputs:
                getters.append((master.input_values, comp_name, comp.inputs.index(port)))
            else:
                raise ConfigurationError(comp_name, "no such signal", variable=port,
                                         expected="one of: " + ", ".join(comp.outputs + comp.inputs))
        self._get = getters
        self.ticks = np.zeros(n_end // self.decimation + 1, dtype=np.int64)
        self.data = np.full((len(self.ticks), len(getters)), np.nan)
        self.rows = 0

    def observe(self, tick: int) -> None:
        if tick % self.decimation:
            return
        self.data[self.rows] = [table[name][idx] for table, name, idx in self._get]
        self.ticks[self.rows] = tick
        self.rows += 1

    def finish(self, tick: int) -> None:
        pass

    @property
    def time(self) -> np.ndarray:
        return self.ticks[: self.rows] * self.h

    def column(self, name: str) -> np.ndarray:
        return self.data[: self.rows, self.names.index(name)]

    def as_dict(self) -> dict[str, np.ndarray]:
        d = {"time": self.time}
        for j, n in enumerate(self.names):
            d[n] = self.data[: self.rows, j]
        return d

    def write_csv(self, path: str) -> None:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["time"] + self.names)
            t = self.time
            for i in range(self.rows):
                w.writerow([f"{t[i]:.6f}"] + [repr(float(v)) for v in self.data[i]])

    def result(self, status: str = "ok", error=None, wall_s: float = 0.0) -> Result:
        """The record as a :class:`~cosim.core.result.Result` (views, no copy)."""
        n = self.rows
        cols = {name: self.data[:n, j] for j, name in enumerate(self.names)}
        return Result(self.h, self.ticks[:n], cols, status=status, error=error, wall_s=wall_s)
