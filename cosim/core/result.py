"""What a run leaves behind: the recorded signals on the tick grid, and how it ended."""

from __future__ import annotations

import os

import numpy as np

__all__ = ["Result"]


def _release(*arrays) -> None:
    """Drop the pages of memory-mapped record arrays from this process's resident set
    (they are read again from the file when touched): reading a long spooled record
    block by block then needs one block of memory, not the whole file."""
    import mmap
    seen = set()
    for a in arrays:
        base = a
        while base is not None and not isinstance(base, mmap.mmap):
            base = getattr(base, "_mmap", None) or getattr(base, "base", None)
        if base is not None and id(base) not in seen:
            seen.add(id(base))
            try:
                base.madvise(mmap.MADV_DONTNEED)
            except (AttributeError, OSError, ValueError):
                pass  # not on this platform: the pages stay until the OS reclaims them

#: what became of a run: it reached its stop time, a component failed, a component
#: ended it (an FMU's terminateSimulation), the user stopped it; a domain adds its own
#: (a plant's error type carries its ``status``)
STATUSES = ("ok", "failed", "ended", "stopped")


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
        ``"ok"``, or what ended the run (:data:`STATUSES`, or the ``status`` of
        the error that ended it).
    error : CosimError or None
        The error that ended the run.
    wall_s : float
        Wall time of the step loop (s).
    metrics : dict, optional
        Figures of merit, filled by the studies (scenarios fill the tracking metrics).
    t_end : float, optional
        The time the run reached (s); default: the last recorded time.
    t0 : float, optional
        The run's start time (s): ``time = t0 + ticks * h``.
    events : list of tuple, optional
        ``(component, time, kind)`` of every event a component reported, in time order:
        a Model Exchange FMU's ``state``, ``time``, ``step`` and ``input`` events, a
        contact plant's phase changes (``roll -> fly``, ...).

    Attributes
    ----------
    manipulations : list of (tick, input, value)
        The manipulations the run applied (``Master.run``), in order; empty by default.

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
                 t_end: float | None = None, events: list | None = None, t0: float = 0.0):
        self.h = float(h)
        self.t0 = float(t0)
        self.events = list(events or [])
        self.manipulations: list = []
        self.ticks = np.asarray(ticks, dtype=np.int64)
        self._columns = dict(columns)
        self.status = status
        self.error = error
        self.wall_s = float(wall_s)
        self.metrics = dict(metrics or {})
        self._t_end = t_end

    @property
    def time(self) -> np.ndarray:
        """Recorded times (s), ``t0 + ticks * h`` (never accumulated)."""
        return self.t0 + self.ticks * self.h

    @property
    def signals(self) -> list[str]:
        """Names of the recorded signals, in recording order."""
        return list(self._columns)

    @property
    def t_end(self) -> float:
        """The time the run reached (s): the last complete tick."""
        if self._t_end is not None:
            return float(self._t_end)
        return float(self.t0 + self.ticks[-1] * self.h) if len(self.ticks) else self.t0

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self._columns[name]
        except KeyError:
            from cosim.core.errors import ConfigurationError
            raise ConfigurationError("result", f"no recorded signal '{name}'", variable=name,
                                     expected="one of: " + ", ".join(self._columns)) from None

    def add_column(self, name: str, values) -> None:
        """A signal derived from the recorded ones after the run (an SSP system's output
        connector from the component output behind it), as long as the record."""
        values = np.asarray(values, dtype=float)
        if values.shape != self.ticks.shape or name in self._columns or name == "time":
            from cosim.core.errors import ConfigurationError
            raise ConfigurationError("result", f"a derived column '{name}' of "
                                     f"{values.shape[0] if values.ndim else 0} rows",
                                     variable=name, expected=f"a new name and {len(self)} rows")
        self._columns[name] = values

    def __contains__(self, name: str) -> bool:
        return name == "time" or name in self._columns

    def __len__(self) -> int:
        return len(self.ticks)

    def as_dict(self) -> dict[str, np.ndarray]:
        """``{"time": ..., signal: array, ...}``."""
        return {"time": self.time, **self._columns}

    def to_csv(self, path: str, block: int = 65536) -> None:
        """Write ``time`` and every signal, one row per recorded tick.

        ``time`` with 6 decimals (from the integer tick), every value as its shortest
        round-trip text, by pyarrow's C++ writer (formatting floats one by one in Python
        costs more per tick than a plant's step), ``block`` rows at a time, so that a
        memory-mapped record is never read into memory whole.
        """
        import pyarrow as pa
        import pyarrow.compute as pc
        import pyarrow.csv as pacsv
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        names = list(self._columns)
        opts = pacsv.WriteOptions(include_header=False, quoting_style="none")
        with open(path, "wb") as fh:
            fh.write((",".join(["time"] + names) + "\n").encode())
            for s in range(0, len(self.ticks), block):
                # whole microseconds of t = t0 + k h (times are >= 0), split at the point
                us = pa.array(np.rint(self.ticks[s:s + block] * (self.h * 1e6)
                                      + self.t0 * 1e6).astype(np.int64))
                sec = pc.divide(us, 1_000_000)
                frac = pc.utf8_lpad(pc.cast(pc.subtract(us, pc.multiply(sec, 1_000_000)),
                                            pa.string()), 6, "0")
                cols = {"time": pc.binary_join_element_wise(pc.cast(sec, pa.string()),
                                                            frac, ".")}
                for j, n in enumerate(names):
                    cols[f"c{j}"] = pa.array(np.asarray(self._columns[n][s:s + block],
                                                        dtype=np.float64))
                pacsv.write_csv(pa.table(cols), fh, opts)
                del cols
                _release(*self._columns.values())
                pa.default_memory_pool().release_unused()  # the block's buffers, to the OS

    def __repr__(self) -> str:
        return (f"Result({len(self.signals)} signals, {len(self)} rows to t = "
                f"{self.t_end:g} s, status={self.status!r})")
