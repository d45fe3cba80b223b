"""What a run leaves behind: the recorded signals on the tick grid, and how it ended."""

from __future__ import annotations

import csv
import os

import numpy as np

__all__ = ["Result"]

#: what became of a run, the first that happened (one vocabulary for every summary)
STATUSES = ("ok", "failed", "off-plate", "contact-lost", "slip")


class Result:
    """The recorded signals of one run and how it ended.

    Parameters
    ----------
    h : float
        Base step (s).
    ticks : numpy.ndarray of int
        The recorded ticks; ``time = ticks * h``.
    columns : dict of str to numpy.ndarray
        One array per recorded signal, named ``"comp.port"`` (or by the alias the run
        was asked to record it under), each as long as ``ticks``.
    status : str
        ``"ok"``, or what ended the run (``"failed"``, ``"off-plate"``, ...).
    error : CosimError or None
        The error that ended the run.
    wall_s : float
        Wall time of the step loop (s).
    metrics : dict, optional
        Figures of merit, filled by the studies (scenarios fill the tracking metrics).
    t_end : float, optional
        The time the run reached (s); default: the last recorded time.

    Examples
    --------
    >>> import numpy as np
    >>> r = Result(0.001, np.arange(3), {"plant.u": np.array([0.0, 0.1, 0.2])})
    >>> r.time
    array([0.   , 0.001, 0.002])
    >>> float(r["plant.u"][-1])
    0.2
    """

    def __init__(self, h: float, ticks, columns: dict, status: str = "ok", error=None,
                 wall_s: float = 0.0, metrics: dict | None = None,
                 t_end: float | None = None):
        self.h = float(h)
        self.ticks = np.asarray(ticks, dtype=np.int64)
        self._columns = dict(columns)
        self.status = status
        self.error = error
        self.wall_s = float(wall_s)
        self.metrics = dict(metrics or {})
        self._t_end = t_end

    @property
    def time(self) -> np.ndarray:
        """Recorded times (s), ``ticks * h`` (never accumulated)."""
        return self.ticks * self.h

    @property
    def signals(self) -> list[str]:
        """Names of the recorded signals, in recording order."""
        return list(self._columns)

    @property
    def t_end(self) -> float:
        """The time the run reached (s): the last complete tick."""
        if self._t_end is not None:
            return float(self._t_end)
        return float(self.ticks[-1] * self.h) if len(self.ticks) else 0.0

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self._columns[name]
        except KeyError:
            from cosim.core.errors import ConfigurationError
            raise ConfigurationError("result", f"no recorded signal '{name}'", variable=name,
                                     expected="one of: " + ", ".join(self._columns)) from None

    def __contains__(self, name: str) -> bool:
        return name == "time" or name in self._columns

    def __len__(self) -> int:
        return len(self.ticks)

    def as_dict(self) -> dict[str, np.ndarray]:
        """``{"time": ..., signal: array, ...}``."""
        return {"time": self.time, **self._columns}

    def to_csv(self, path: str) -> None:
        """Write ``time`` and every signal, one row per recorded tick (full precision)."""
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        names = list(self._columns)
        cols = [self._columns[n] for n in names]
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["time"] + names)
            # in blocks: a memory-mapped record is never read into memory whole
            for s in range(0, len(self.ticks), 8192):
                t = self.ticks[s:s + 8192] * self.h
                block = [c[s:s + 8192].tolist() for c in cols]
                for i in range(len(t)):
                    w.writerow([f"{t[i]:.6f}"] + [repr(v[i]) for v in block])

    def __repr__(self) -> str:
        return (f"Result({len(self.signals)} signals, {len(self)} rows to t = "
                f"{self.t_end:g} s, status={self.status!r})")
