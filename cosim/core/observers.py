"""Observers: read-only views of a run. The step loop never records by itself.

An observer (:class:`cosim.core.protocols.Observer`) has three calls: ``start(run,
n_end)`` before the first tick (the :class:`~cosim.core.run.Run`),
``observe(tick)`` at every tick after the components due at that tick have sampled,
``finish(tick)`` once at the end (also after a failure).

:class:`Recorder` keeps chosen signals every ``decimation`` ticks in a preallocated
array and writes CSV. A signal is "comp.port" where port is an output of the component
or one of its inputs (the value as delivered to it, after delay and modifiers).
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from array import array

import numpy as np

from cosim.core.errors import ConfigurationError
from cosim.core.result import Result


@contextlib.contextmanager
def _held_interrupt():
    """SIGINT held over a block (in the main thread; elsewhere there is none to hold)
    and raised as KeyboardInterrupt after it."""
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield
        return
    caught = []
    signal.signal(signal.SIGINT, lambda *_: caught.append(True))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if caught:
        raise KeyboardInterrupt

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
    spool : bool or None
        Stream the rows to a temporary file in chunks and read them back memory-mapped,
        so that memory stays bounded however long the run; None (default) spools a record
        larger than ``SPOOL_BYTES``.
    """

    #: a record larger than this is streamed to disk (bytes)
    SPOOL_BYTES = 32 * 2 ** 20
    #: rows buffered in memory between writes when spooling
    CHUNK = 4096

    def __init__(self, signals, names=None, decimation: int = 1, spool: bool | None = None):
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
        self.spool = spool
        self.rows = 0
        # empty until start(): a run that fails before its first tick still has a record
        self.h = 0.0
        self.t0 = 0.0
        self._ticks = np.zeros(0, dtype=np.int64)
        self._data = np.zeros((0, len(self.signals)))
        self._file = None
        self._get, self._groups, self._keep = [], [], []
        self._base, self._pending_ticks = 0, []

    def start(self, master, n_end: int) -> None:
        # ``master``: the run (or anything with its read-only view: components,
        # connections, period, h, t0, output_values, input_values)
        self.h = master.h
        self.t0 = master.t0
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
                j = comp.inputs.index(port)
                src = self._plain_source(master, comp, j)
                getters.append((master.output_values, src[0], src[1]) if src is not None
                               else (master.input_values, comp_name, j))
            else:
                raise ConfigurationError(comp_name, "no such signal", variable=port,
                                         expected="one of: " + ", ".join(comp.outputs + comp.inputs))
        self._get = getters
        # a tick's record is one C-level copy per component (array.fromlist of the list
        # the master publishes, not a Python call per value: the observer runs every
        # tick), turned into columns a chunk at a time
        groups: dict = {}
        for col, (table, name, i) in enumerate(getters):
            g = groups.setdefault((id(table), name), [table, name, [], []])
            g[2].append(col)
            g[3].append(i)
        self._groups = []
        for table, name, cols, idx in groups.values():
            comp = master.components[name]
            width = len(comp.outputs if table is master.output_values else comp.inputs)
            self._groups.append((table, name, array("d"), width, cols, idx))
        self._keep = [(table, name, buf.fromlist) for table, name, buf, _, _, _ in self._groups]
        n_rows = n_end // self.decimation + 1
        self._close()
        spool = self.spool
        if spool is None:
            spool = n_rows * (len(getters) + 1) * 8 > self.SPOOL_BYTES
        self.rows = 0
        self._base = 0          # rows already in the array or the file
        self._pending_ticks = []  # the ticks of the rows since
        if spool:
            fd, self._path = tempfile.mkstemp(prefix="cosim-record-", suffix=".f64")
            self._file = os.fdopen(fd, "wb")
            # the signals only: the recorded ticks are 0, d, 2d, ... (every d-th tick)
            self._ticks = self._data = None
        else:
            self._file = None
            self._ticks = np.zeros(n_rows, dtype=np.int64)
            self._data = np.full((n_rows, len(getters)), np.nan)

    @staticmethod
    def _plain_source(master, comp, j):
        """(component, output index) whose value input ``j`` of ``comp`` holds at every
        tick: the source of a plain connection (no delay, no modifier) into a component
        that takes its inputs at every tick; None for any other input."""
        if master.period.get(comp.name) != 1:
            return None
        for conn in master.connections:
            if conn.dst is comp and conn.dst_port == j:
                if not conn.plain:
                    return None
                return conn.src.name, conn.src_port
        return None

    def columns(self, master) -> list[tuple[str, str, int]]:
        """Where each column is read, as ``("out" | "in", component, index)`` of the
        tables of ``master`` (the run :meth:`start` was given)."""
        return [("out" if table is master.output_values else "in", name, i)
                for table, name, i in self._get]

    def add_rows(self, ticks: np.ndarray, block: np.ndarray) -> None:
        """Rows recorded elsewhere (the native tick loop), after the rows so far:
        ``ticks`` ascending multiples of the decimation, ``block`` a row each."""
        self._flush()
        with _held_interrupt():
            self._store(np.ascontiguousarray(block, dtype=np.float64), ticks)
        self.rows += len(ticks)

    def observe(self, tick: int) -> None:
        if tick % self.decimation:
            return
        for table, name, keep in self._keep:
            keep(table[name])
        self._pending_ticks.append(tick)
        self.rows += 1
        if len(self._pending_ticks) == self.CHUNK:
            self._flush()

    def _flush(self) -> None:
        n = len(self._pending_ticks)
        if not n:
            return
        # Ctrl-C must not land between the buffers' moves (it would leave them of
        # different lengths, and the record unreadable): it is held until they are done
        with _held_interrupt():
            block = np.empty((n, len(self._get)))
            for _, _, buf, width, cols, idx in self._groups:
                # n rows exactly: an interrupted tick may have filled some groups only
                block[:, cols] = np.frombuffer(buf, dtype=np.float64,
                                               count=n * width).reshape(n, width)[:, idx]
                del buf[:n * width]  # (the view above is gone: the buffer may shrink)
            self._store(block, self._pending_ticks)
            self._pending_ticks = []

    def _store(self, block: np.ndarray, ticks) -> None:
        """Rows after those stored: to the spool file, or into the arrays."""
        n = len(block)
        if self._file is not None:
            self._file.write(block.tobytes())
            self._ticks = self._data = None  # mapped anew on the next read
        else:
            self._data[self._base:self._base + n] = block
            self._ticks[self._base:self._base + n] = ticks
        self._base += n

    def finish(self, tick: int) -> None:
        self._flush()
        if self._file is not None:
            self._file.flush()
            self._map()
            # the mapping keeps the bytes; the name goes, so nothing is left behind
            self._file.close()
            os.unlink(self._path)
            self._file = None

    def _map(self) -> None:
        if self._file is not None:
            self._flush()
            self._file.flush()
        if self.rows == 0:
            self._ticks, self._data = np.zeros(0, dtype=np.int64), np.zeros((0, len(self._get)))
            return
        # mapped, not read: a page is resident only while something reads it
        self._data = np.memmap(self._path, dtype=np.float64, mode="r",
                               shape=(self.rows, len(self._get)))
        self._ticks = np.arange(self.rows, dtype=np.int64) * self.decimation

    def _close(self) -> None:
        if self._file is not None:
            self._file.close()
            os.unlink(self._path)
            self._file = None

    @property
    def data(self) -> np.ndarray:
        """The recorded values, one row per recorded tick (memory-mapped when spooled)."""
        if self._file is None:
            self._flush()
        if self._data is None:
            self._map()
        return self._data

    @property
    def ticks(self) -> np.ndarray:
        if self._file is None:
            self._flush()
        if self._ticks is None:
            self._map()
        return self._ticks

    @property
    def time(self) -> np.ndarray:
        return self.t0 + self.ticks[: self.rows] * self.h

    def column(self, name: str) -> np.ndarray:
        return self.data[: self.rows, self.names.index(name)]

    def as_dict(self) -> dict[str, np.ndarray]:
        d = {"time": self.time}
        for j, n in enumerate(self.names):
            d[n] = self.data[: self.rows, j]
        return d

    def write_csv(self, path: str) -> None:
        self.result().to_csv(path)

    def result(self, status: str = "ok", error=None, wall_s: float = 0.0) -> Result:
        """The record as a :class:`~cosim.core.result.Result` (views, no copy)."""
        n = self.rows
        cols = {name: self.data[:n, j] for j, name in enumerate(self.names)}
        return Result(self.h, self.ticks[:n], cols, status=status, error=error, wall_s=wall_s,
                      t0=self.t0)
