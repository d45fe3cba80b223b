"""Open-loop inputs from a CSV file, as a source component.

The file has a ``time`` column (s) and, for a kinematic plant, the plate angles
``alpha``, ``beta`` (rad), optionally with their rates ``alpha_dot``, ``beta_dot``
(rad/s) and, with the rates, accelerations ``alpha_ddot``, ``beta_ddot`` (rad/s^2); for
any other input (Ker's forces ``F1``, ``F2`` in N, a user's FMU input) a column of its
name. Lines that are blank or start with ``#`` are skipped (and counted in the line
numbers of messages).

Interpolation between the file's rows:

* an angle alone: a quintic interpolating spline (C^4), its rate the spline's derivative;
* an angle with its rate: the cubic Hermite polynomial through both ends of each row
  interval (with the acceleration too: the quintic Hermite one), so the given values are
  met exactly at the file's times;
* any other column: a cubic interpolating spline (C^2).

A time repeated on two rows is a discontinuity (FMPy's convention): the first row's
value holds up to that time, the second row's from then on; each side is interpolated
on its own. The tick that ends at (or spans) the jump moves on the old side's motion to
its end; the next tick starts on the new side (a jump between ticks takes effect at the
next tick).

The file is read and checked once, at construction, in blocks of ``chunk_bytes``
(pyarrow's CSV parser for a block of plain numbers; numpy's, line by line, for one with
comments or names; a cell-by-cell scan only to locate a refused row). Its rows are split
into pieces of about ``chunk_rows`` rows, each interpolated on its own (the quintic and
cubic splines are fitted on the piece with ``MARGIN_ROWS`` rows on either side, whose
influence on the piece's own ticks is far below rounding: a spline's response to a far
row decays geometrically with the number of rows between) and giving the ticks
t_k = k h between its inner rows. The tick table (the plant's inputs at each tick, 48
bytes a tick for a plate) is evaluated lazily, ``chunk_ticks`` ticks at a time, when the
run reaches them: every tick is evaluated from the same piece's interpolant as a whole
evaluation at set-up would, so the numbers do not depend on the chunks. Memory is the
rows used (those up to the stop time, with the columns the plant needs) plus one chunk
of ticks, whatever the stop time; rows past the stop time are checked, not kept.

The plant sees at tick k the triple (angle, rate, acceleration) that it extrapolates over
the tick as angle + rate tau + acceleration tau^2 / 2 (docs/semantics.md). A constant
acceleration cannot meet angle and rate at both ends of the tick; the table hands it
the quadratic through the angles at both ends whose rate is exact in the mean over the
tick and whose acceleration is the tick mean of the rate
(``cosim.models.motion.tick_triple``, the rule of every source that knows the motion):

    acceleration_k = (rate_{k+1} - rate_k) / h
    rate_k'        = (angle_{k+1} - angle_k) / h - (rate_{k+1} - rate_k) / 2

This is the least-squares linear fit to the rate over the tick: the rate's residual is
zero in the mean and in the Simpson-weighted sum over RK4's stages (0, h/2, h), the
angle is exact at both ends and at mid-tick, and the held rate differs from the file's
own by O(h^2 alpha''' / 12) only (about 1e-7 rad/s for the test motions). Holding the
rate exact at both ends instead (the tick mean with the start rate) leaves a mean angle
bias of h^3 alpha''' / 24 and a mean rate bias of h^2 alpha''' / 12, which put the
nonlinear plants (full, reduced, beam) 25 to 90 times further from the continuous
solution (benchmarks/performance/bench_inputs.py). The values at t = 0 for the plant's
initial state (``values_at_zero``) are the interpolated angle and rate themselves.

Bad files are refused at construction, before any step, with a ConfigurationError
(exit status 2) naming the file, the column, the line and the row's time: cells that are
not numbers, NaN, infinite or overflowing, rows with too few or too many cells, time
going backwards or repeated more than twice, a needed column missing, an unknown column,
a time range that does not cover 0..stop time.
"""

from __future__ import annotations

import bisect

import numpy as np

from cosim.core.component import Component
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.models.motion import tick_triple
from cosim.studies.input_reader import (BLOCK_TICKS, CHUNK_BYTES, CHUNK_ROWS, CHUNK_TICKS,
                                        MARGIN_ROWS, NUMERIC, Reader)
from cosim.studies.interpolation import fit_piece, interpolate

__all__ = ["InputTable", "CHUNK_ROWS", "CHUNK_BYTES", "CHUNK_TICKS", "MARGIN_ROWS"]


class InputTable(Component):
    """Plays a CSV file into the inputs a plant needs.

    Parameters
    ----------
    path : str
        The CSV file (see the module documentation for its columns).
    needed : tuple of str
        The plant's inputs, in its order; a kinematic plant's ``X, X_dot, X_ddot``.
    stop_time : float
        End of the run in s; the file must cover start_time..stop_time.
    name : str, optional
        Component name (default ``"input"``), named in every error.
    h : float, optional
        Base step in s (default 1e-3): the tick grid the file is evaluated on. A master
        with another base step makes :meth:`setup` read the file again.
    chunk_rows : int, optional
        Rows interpolated at a time (default ``CHUNK_ROWS``).
    chunk_bytes : int, optional
        Bytes of the file parsed at a time (default ``CHUNK_BYTES``).
    chunk_ticks : int, optional
        Ticks of the table evaluated at a time (default ``CHUNK_TICKS``); the numbers do
        not depend on it, the memory held does.
    start_time : float, optional
        The run's start time t0 in s (default 0): tick k is the file's time t0 + k h, and
        the file must start at t0 or before. A master that runs it from another start
        time (``Master.run(start_time=...)``) makes :meth:`setup` read the file again.

    Attributes
    ----------
    values_at_zero : dict
        The inputs at t = 0 (interpolated angle and rate, the first tick's acceleration),
        for the plant's initial state.

    Raises
    ------
    ConfigurationError
        A file that cannot be read, lacks a needed column, has an unknown column, a bad
        cell, time that goes back or does not cover start_time..stop_time; one line naming the
        file, the column, the line number and the row's time.
    """

    feedthrough = True

    def __init__(self, path: str, needed: tuple[str, ...], stop_time: float,
                 name: str = "input", h: float = 1e-3, chunk_rows: int = CHUNK_ROWS,
                 chunk_bytes: int = CHUNK_BYTES, chunk_ticks: int = CHUNK_TICKS,
                 start_time: float = 0.0):
        self.name = name
        self.start_time = self.t0 = float(start_time)
        self.path = str(path)
        self.outputs = tuple(needed)
        self.inputs = ()
        self.stop_time = float(stop_time)
        self.chunk_rows = max(int(chunk_rows), 1)
        self.chunk_bytes = max(int(chunk_bytes), 1)
        self.chunk_ticks = max(int(chunk_ticks), 1)
        self._read(float(h))

    # --- reading -----------------------------------------------------------------------
    def _open(self):
        try:
            return open(self.path, "rb")
        except OSError as exc:
            raise ConfigurationError(self.name, f"cannot read {self.path}: {exc.strerror}",
                                     variable="file", expected="a readable CSV file") from None

    def _layout(self, header: list[str], line: int) -> None:
        """Columns -> interpolation groups; refuses missing, unknown and repeated names."""
        cols = [c.strip().strip('"').strip() for c in header]
        path = self.path
        for j, c in enumerate(cols):
            if not c:
                raise ConfigurationError(self.name, f"{path} line {line}: column {j + 1} has "
                                         "no name", variable=f"column {j + 1}",
                                         expected="a header naming every column")
            if c in cols[:j]:
                raise ConfigurationError(self.name, f"{path} line {line}: column '{c}' "
                                         "appears twice", variable=c,
                                         expected="each column once")
        self.columns = cols
        need = self.outputs
        triples = [n for n in need if n + "_dot" in need and n + "_ddot" in need]
        derived = {n + s for n in triples for s in ("_dot", "_ddot")}
        plain = [n for n in need if n not in triples and n not in derived]
        base = [n for n in need if n not in derived]
        expected = "columns: time, " + ", ".join(base) + (
            " (and optionally " + ", ".join(sorted(derived)) + ")" if derived else "")
        if "time" not in cols:
            raise ConfigurationError(self.name, f"{path} has no column 'time'",
                                     variable="time", expected=expected)
        for n in base:
            if n not in cols:
                raise ConfigurationError(self.name, f"{path} has no column '{n}', which the "
                                         "plant needs", variable=n, expected=expected)
        unknown = [c for c in cols if c != "time" and c not in need]
        if unknown:
            raise ConfigurationError(self.name, f"{path} has unknown column '{unknown[0]}'",
                                     variable=unknown[0], expected=expected)
        for n in triples:
            if n + "_ddot" in cols and n + "_dot" not in cols:
                raise ConfigurationError(self.name, f"{path} gives '{n}_ddot' without "
                                         f"'{n}_dot'", variable=n + "_dot",
                                         expected=f"'{n}_dot' with '{n}_ddot' (or neither)")
        self._time_col = cols.index("time")
        src: list[int] = []      # file columns used, in the order of the buffered values

        def col(c):
            src.append(cols.index(c))
            return len(src) - 1
        groups, n_state = [], 0
        self._where = {}         # output -> ("angle"|"rate"|"value", state column)
        for n in need:
            if n in triples:
                a = col(n)
                if n + "_dot" in cols:
                    s = [a, col(n + "_dot")] + ([col(n + "_ddot")] if n + "_ddot" in cols
                                                else [])
                    groups.append(("hermite", s, (n_state, n_state + 1)))
                else:
                    groups.append(("spline5", [a], (n_state, n_state + 1)))
                self._where[n] = ("angle", n_state, n_state + 1)
                n_state += 2
            elif n in plain:
                groups.append(("spline3", [col(n)], (n_state,)))
                self._where[n] = ("value", n_state)
                n_state += 1
        self._src, self._groups, self._n_state = src, groups, n_state
        self._triples = triples

    def _read(self, h: float) -> None:
        self.h = h
        self.n_ticks = round((self.stop_time - self.start_time) / h)
        with self._open() as fh:
            line, header = 0, None
            try:
                for raw in fh:
                    line += 1
                    text = raw.decode("utf-8-sig" if line == 1 else "utf-8")
                    if text.strip() and not text.lstrip().startswith("#"):
                        header = (line, text.rstrip("\r\n"))
                        break
                if header is None:
                    raise ConfigurationError(self.name, f"{self.path} has no header",
                                             variable="file",
                                             expected="a header line naming the columns")
                self._layout(header[1].split(","), header[0])
                reader = Reader(self, h, self.chunk_rows)
                while True:
                    raw_lines = fh.readlines(self.chunk_bytes)
                    if not raw_lines:
                        break
                    first = line + 1
                    line += len(raw_lines)
                    data = b"".join(raw_lines)
                    # a row of numbers has >= 3 bytes ("0,0"): a shorter line is blank
                    if not data.translate(None, NUMERIC) and min(map(len, raw_lines)) > 2:
                        reader.block(data, first, len(raw_lines))   # the common case
                        continue
                    lines, nums = [], []
                    for i, raw in enumerate(raw_lines):
                        line = first + i      # named if the line is not UTF-8
                        text = raw.decode("utf-8")
                        if text.strip() and not text.lstrip().startswith("#"):
                            lines.append(text.rstrip("\r\n"))
                            nums.append(line)
                    line = first + len(raw_lines) - 1
                    if lines:
                        reader.chunk(lines, nums)
            except UnicodeDecodeError:
                raise ConfigurationError(self.name, f"{self.path} line {line} is not UTF-8 "
                                         "text", variable="file",
                                         expected="a UTF-8 CSV file") from None
            pieces = reader.finish()
        if reader.arrow:
            # the parser's pool keeps the pages of the blocks it freed; give them back
            # before the run (a few MB a block read, held to the end otherwise)
            import pyarrow as pa
            pa.default_memory_pool().release_unused()
        self._pieces = pieces
        self._piece_ends = [p.k_hi for p in pieces]
        self._end_values = reader.end_values
        self._end_ticks = sorted(reader.end_values)
        self._fit_cache = {}                  # piece index -> fit_piece of that piece
        state, end = self._state_and_end(0, 1)
        self.values_at_zero = dict(zip(self.outputs, self._start_values(state, end, h)))
        self._c0, self._chunk = 0, np.empty((0, len(self.outputs)))
        self._rows, self._b0 = [], 0
        self._y = self.row(0)

    def _state(self, a: int, b: int) -> np.ndarray:
        """The interpolated state at ticks a .. b - 1, each from its own piece."""
        out = np.empty((b - a, self._n_state))
        i = bisect.bisect_right(self._piece_ends, a)   # the first piece with k_hi > a
        k = a
        while k < b:
            p = self._pieces[i]
            hi = min(b, p.k_hi)
            fits = self._fit_cache.get(i)
            if fits is None:
                # a piece spans many chunks: fitted once, kept while the run is in it
                fits = fit_piece(p, self._groups, self.h, self.chunk_ticks)
                self._fit_cache = {i: fits}
            out[k - a:hi - a] = interpolate(p.t, p.v, np.arange(k, hi) * self.h, self._groups,
                                        self._n_state, fits)
            k = hi
            i += 1
        return out

    def _state_and_end(self, a: int, b: int):
        """The state at the start and at the end of ticks a .. b - 1: the next tick's
        start, or the old side's limit where a jump follows."""
        state = self._state(a, b + 1)
        end = state[1:]
        j = bisect.bisect_left(self._end_ticks, a)
        if j < len(self._end_ticks) and self._end_ticks[j] < b:
            end = end.copy()
            for k in self._end_ticks[j:bisect.bisect_left(self._end_ticks, b)]:
                end[k - a] = self._end_values[k]
        return state[:-1], end

    def evaluate(self, k0: int, k1: int) -> np.ndarray:
        """The plant's inputs at ticks ``k0`` .. ``k1 - 1``, one row a tick, in the order
        of ``outputs`` (the same numbers :meth:`row` hands the plant).

        Parameters
        ----------
        k0, k1 : int
            First tick and one past the last, 0 <= k0 <= k1 <= N + 1 (N: the stop time's
            tick); the memory is that of k1 - k0 ticks.

        Returns
        -------
        numpy.ndarray
            Shape (k1 - k0, len(outputs)).
        """
        if not 0 <= k0 <= k1 <= self.n_ticks + 1:
            raise ValueError(f"ticks {k0}..{k1} outside 0..{self.n_ticks + 1}")
        if k0 == k1:
            return np.empty((0, len(self.outputs)))
        start, end = self._state_and_end(k0, k1)
        return self._per_tick(start, end, self.h)

    def _per_tick(self, start: np.ndarray, end: np.ndarray, h: float) -> np.ndarray:
        """The plant's inputs at a run of ticks from the interpolated state at each
        tick's start and end."""
        table = np.empty((len(start), len(self.outputs)))
        idx = {n: i for i, n in enumerate(self.outputs)}
        for n, where in self._where.items():
            if where[0] == "value":
                table[:, idx[n]] = start[:, where[1]]
                continue
            ia, ir = where[1], where[2]
            # the one rule of every source that knows the motion (see the module doc)
            a, r, c = tick_triple(start[:, ia], end[:, ia], start[:, ir], end[:, ir], h)
            table[:, idx[n]] = a
            table[:, idx[n + "_dot"]] = r
            table[:, idx[n + "_ddot"]] = c
        return table

    def _start_values(self, state, end, h):
        out = []
        for n in self.outputs:
            w = self._where.get(n)
            if w is not None:
                out.append(float(state[0, w[1]]))
                continue
            base = n[:-5] if n.endswith("_ddot") else n[:-4]
            _, ia, ir = self._where[base]
            out.append(float(state[0, ir]) if n.endswith("_dot")
                       else float((end[0, ir] - state[0, ir]) / h))
        return out

    # --- the step protocol -------------------------------------------------------------
    def setup(self, h: float) -> None:
        if h != self.h or self.t0 != self.start_time:
            # the pieces are cut on the tick grid: another base step, or a run from
            # another start time (the master's t0), splits the file again
            self.start_time = float(self.t0)
            self._read(h)
        self._rows, self._b0 = [], 0
        self._y = self.row(0)

    def set_inputs(self, values) -> None:
        pass

    def do_step(self, tick: int, n: int) -> None:
        self._y = self.row(tick)

    def row(self, tick: int) -> list:
        """The plant's inputs for the step from tick ``tick`` (a list; do not modify)."""
        i = tick - self._b0
        rows = self._rows
        if not 0 <= i < len(rows):
            if not 0 <= tick <= self.n_ticks:
                raise SimulationError(self.name, f"{self.path} was evaluated up to "
                                      f"{self.stop_time:g} s",
                                      time=self.start_time + tick * self.h,
                                      expected="a run no longer than the table's stop time")
            j = tick - self._c0
            if not 0 <= j < len(self._chunk):
                # the next chunk of the table, on a grid of chunks from tick 0 (any order
                # of ticks gives the same chunks; the numbers do not depend on them). The
                # old chunk goes first, so that two are never held (a view would keep it)
                self._chunk = np.empty((0, len(self.outputs)))
                self._c0 = tick - tick % self.chunk_ticks
                self._chunk = self.evaluate(self._c0, min(self._c0 + self.chunk_ticks,
                                                          self.n_ticks + 1))
                j = tick - self._c0
            # Python lists a block at a time: one list per tick, no per-tick numpy call
            self._b0 = tick
            self._rows = rows = self._chunk[j:j + BLOCK_TICKS].tolist()
            i = 0
        return rows[i]

    def get_outputs(self):
        return self._y
