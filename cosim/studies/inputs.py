"""Open-loop inputs from a CSV file, as a source component.

The file has a ``time`` column (s) and either plate angles ``alpha``, ``beta`` (rad),
optionally with ``alpha_dot``, ``alpha_ddot``, ``beta_dot``, ``beta_ddot`` (used as
given), or forces ``F1``, ``F2`` (N). Missing derivatives come from a quintic
interpolating spline of the angle (C^4, so twice differentiable); given derivative
columns and forces are interpolated by a cubic spline (C^2). The source is sampled at
every tick; the plant adapter then extrapolates the angle by its Taylor polynomial
inside the tick. A derived acceleration is the spline's mean over the tick,
(rate(t + h) - rate(t)) / h, so that the plate rate the plant integrates is exact at
every tick (error O(h^2); a sampled acceleration lags by h/2, error O(h)).
"""

from __future__ import annotations

import csv

import numpy as np
from scipy.interpolate import make_interp_spline

from cosim.core.component import Component
from cosim.core.errors import ConfigurationError

ANGLE_COLUMNS = ("alpha", "beta")
DERIV = ("_dot", "_ddot")
FORCE_COLUMNS = ("F1", "F2")


def read_csv(path: str, component: str = "input") -> dict[str, np.ndarray]:
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise ConfigurationError(component, f"cannot read {path}: {exc.strerror}",
                                 variable="file", expected="a readable CSV file") from None
    rows = [r for r in rows if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 2:
        raise ConfigurationError(component, f"{path} has no data rows", variable="file",
                                 expected="a header and at least 4 rows")
    header = [h.strip() for h in rows[0]]
    data = {}
    for j, name in enumerate(header):
        try:
            data[name] = np.array([float(r[j]) for r in rows[1:]])
        except (ValueError, IndexError):
            bad = next(i for i, r in enumerate(rows[1:], start=2)
                       if j >= len(r) or not _is_float(r[j]))
            raise ConfigurationError(component, f"{path} line {bad} is not numeric",
                                     variable=name, expected="a number in every cell") from None
    return data


class _TickMean:
    """The mean of d(rate)/dt over the tick [t, t + h]: (rate(t + h) - rate(t)) / h."""

    def __init__(self, rate):
        self.rate = rate
        self.h = 1e-3

    def __call__(self, t: float) -> float:
        return (self.rate(t + self.h) - self.rate(t)) / self.h


def _is_float(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


class InputTable(Component):
    """Plays a CSV file into the inputs a plant needs (``needed``, in its order)."""

    feedthrough = True

    def __init__(self, path: str, needed: tuple[str, ...], stop_time: float,
                 name: str = "input"):
        self.name = name
        self.outputs = tuple(needed)
        data = read_csv(path, name)
        if "time" not in data:
            raise ConfigurationError(name, f"{path} has no 'time' column", variable="time",
                                     expected="columns: time, " + ", ".join(needed))
        t = data["time"]
        if len(t) < 4 or not np.all(np.diff(t) > 0):
            raise ConfigurationError(name, f"{path}: time is not strictly increasing over "
                                     ">= 4 rows", variable="time",
                                     expected="strictly increasing times")
        if t[0] > 1e-12 or t[-1] < stop_time - 1e-9:
            raise ConfigurationError(name, f"{path} covers {t[0]:g}..{t[-1]:g} s",
                                     variable="time", expected=f"a range covering 0..{stop_time:g} s")
        known = set(needed)
        for base in ANGLE_COLUMNS:
            known.update(base + s for s in DERIV)
        unknown = sorted(set(data) - known - {"time"})
        if unknown:
            raise ConfigurationError(name, f"{path} has unknown column(s) {unknown}",
                                     variable=unknown[0],
                                     expected="columns among: time, " + ", ".join(needed))
        funcs = []
        for out in needed:
            funcs.append(self._function(out, t, data, path))
        self._f = funcs
        self._y = [0.0] * len(funcs)
        self.values_at_zero = {n: float(f(0.0)) for n, f in zip(needed, funcs)}

    def _function(self, out, t, data, path):
        if out in data:
            spline = make_interp_spline(t, data[out], k=3)
            return lambda x, s=spline: float(s(x))
        for base in ANGLE_COLUMNS:
            if base not in data:
                continue
            spline = make_interp_spline(t, data[base], k=5 if len(t) > 5 else 3)
            if out == base + "_dot":
                return lambda x, s=spline: float(s(x, 1))
            if out == base + "_ddot":
                if base + "_dot" in data:   # the mean of the rate the file gives
                    spline = make_interp_spline(t, data[base + "_dot"], k=3)
                    return _TickMean(lambda x, s=spline: float(s(x)))
                return _TickMean(lambda x, s=spline: float(s(x, 1)))
        if out in ("beta", "beta_dot", "beta_ddot") and "beta" not in data and "alpha" in data:
            return lambda x: 0.0   # a one-axis excitation leaves the other angle level
        raise ConfigurationError(self.name, f"{path} lacks the input '{out}'", variable=out,
                                 expected="columns: time, " + ", ".join(
                                     n for n in self.outputs if not n.endswith(DERIV)))

    def setup(self, h):
        self.h = h
        for f in self._f:
            if isinstance(f, _TickMean):
                f.h = h
        self._y = [f(0.0) for f in self._f]

    def set_inputs(self, values):
        pass

    def do_step(self, tick, n):
        t = tick * self.h
        self._y = [f(t) for f in self._f]

    def get_outputs(self):
        return self._y

