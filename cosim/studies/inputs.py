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
import math

import numpy as np
from scipy.interpolate import make_interp_spline

from cosim.core.component import Component
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.models.motion import tick_triple

__all__ = ["InputTable", "CHUNK_ROWS", "CHUNK_BYTES", "CHUNK_TICKS", "MARGIN_ROWS"]

#: rows interpolated at a time
CHUNK_ROWS = 50_000
#: bytes of the file parsed at a time
CHUNK_BYTES = 4 << 20
#: rows of overlap on either side of a chunk for the local splines
MARGIN_ROWS = 64
#: ticks of the table evaluated at a time (3 MB for a plate's six inputs)
CHUNK_TICKS = 65_536
#: ticks of the table converted to Python lists at a time (do_step reads one list)
_BLOCK_TICKS = 4096
#: tick times within this many ticks of a row's time count as that time
_TICK_TOL = 1e-9
#: the bytes of a block of plain numbers (no comment, name, space or quote)
_NUMERIC = b"0123456789.,+-eE\r\n"
_INF_WORDS = ("inf", "+inf", "-inf", "infinity", "+infinity", "-infinity")


def _ticks_from(t: float, h: float) -> int:
    """The first tick k with k h >= t (a tick within rounding of t counts as at t)."""
    return max(0, math.ceil(t / h - _TICK_TOL))


def _on_rows(t, x) -> bool:
    """Whether every time in ``x`` is on one of the rows' times ``t`` (within 1e-9 of
    the row interval: the rounding of k h against the file's times, for a file sampled
    on the tick grid). Pointwise, then all: the same answer for ``x`` in pieces."""
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 2)
    s = (x - t[i]) / (t[i + 1] - t[i])
    return bool(np.all(np.minimum(np.abs(s), np.abs(1.0 - s)) <= 1e-9))


def _hermite(t, y, d1, d2, x, on_rows=None):
    """Value and first derivative at ``x`` of the piecewise Hermite polynomial through
    ``y`` and its derivative ``d1`` (and second derivative ``d2``, if not None) at the
    rows' times ``t``: cubic per interval, or quintic with ``d2``. Local to each
    interval, so a chunk's values do not depend on rows outside it. ``on_rows`` is
    :func:`_on_rows` over all the ticks the rows give (computed on ``x`` if None): a part
    of those ticks takes the branch that all of them take, so the bits are the same."""
    if len(t) == 1:  # a one-row segment: its Taylor polynomial
        dx = (x - t[0])[:, None]
        acc = 0.0 if d2 is None else d2[0]
        return y[0] + d1[0] * dx + 0.5 * acc * dx * dx, d1[0] + acc * dx
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 2)
    dt = (t[i + 1] - t[i])[:, None]
    s = (x - t[i])[:, None] / dt
    if _on_rows(t, x) if on_rows is None else on_rows:
        # every tick on a row: the rows' own values
        near = np.where(s[:, 0] > 0.5, i + 1, i)
        return y[near], d1[near]
    y0, y1, p0, p1 = y[i], y[i + 1], d1[i] * dt, d1[i + 1] * dt
    s2 = s * s
    s3 = s2 * s
    if d2 is None:
        val = (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * p0 \
            + (3 * s2 - 2 * s3) * y1 + (s3 - s2) * p1
        der = (6 * s2 - 6 * s) * (y0 - y1) + (3 * s2 - 4 * s + 1) * p0 + (3 * s2 - 2 * s) * p1
        return val, der / dt
    q0, q1 = d2[i] * dt * dt, d2[i + 1] * dt * dt
    s4 = s3 * s
    s5 = s4 * s
    val = (1 - 10 * s3 + 15 * s4 - 6 * s5) * y0 + (s - 6 * s3 + 8 * s4 - 3 * s5) * p0 \
        + (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5) * q0 \
        + (0.5 * s3 - s4 + 0.5 * s5) * q1 + (-4 * s3 + 7 * s4 - 3 * s5) * p1 \
        + (10 * s3 - 15 * s4 + 6 * s5) * y1
    der = (-30 * s2 + 60 * s3 - 30 * s4) * (y0 - y1) \
        + (1 - 18 * s2 + 32 * s3 - 15 * s4) * p0 \
        + (s - 4.5 * s2 + 6 * s3 - 2.5 * s4) * q0 \
        + (1.5 * s2 - 4 * s3 + 2.5 * s4) * q1 + (-12 * s2 + 28 * s3 - 15 * s4) * p1
    return val, der / dt


def _spline(t, y, x, k: int, derivative: bool, fit=None):
    """Interpolating spline of degree k (lower for few rows) through y at t, at x; ``fit``
    is that spline already fitted (:func:`_fits`)."""
    if len(t) == 1:  # a one-row segment holds its value
        val = np.repeat(y[:1], len(x), axis=0)
        return (val, np.zeros_like(val)) if derivative else (val, None)
    s = make_interp_spline(t, y, k=min(k, len(t) - 1)) if fit is None else fit
    return s(x), (s(x, 1) if derivative else None)


_DEGREE = {"spline5": 5, "spline3": 3}


class _Piece:
    """The ticks ``k_lo`` .. ``k_hi - 1`` and the file rows they are interpolated from:
    times ``t`` and the used columns ``v`` (in the order of ``InputTable._src``)."""

    __slots__ = ("k_lo", "k_hi", "t", "v")

    def __init__(self, k_lo: int, k_hi: int, t: np.ndarray, v: np.ndarray):
        self.k_lo, self.k_hi, self.t, self.v = k_lo, k_hi, t, v


def _fits(piece: _Piece, groups, h: float, chunk_ticks: int):
    """What evaluating ``piece`` at any of its ticks needs, computed once: the fitted
    spline of each spline group (None for the others and for a one-row piece) and, with a
    Hermite group, :func:`_on_rows` over all of the piece's ticks (in chunks of
    ``chunk_ticks``, so that the memory is one chunk's)."""
    t, v = piece.t, piece.v
    splines = [make_interp_spline(t, v[:, src], k=min(_DEGREE[kind], len(t) - 1))
               if kind in _DEGREE and len(t) > 1 else None for kind, src, _ in groups]
    on_rows = None
    if len(t) > 1 and any(kind == "hermite" for kind, _, _ in groups):
        on_rows = True
        for k in range(piece.k_lo, piece.k_hi, chunk_ticks):
            if not _on_rows(t, np.arange(k, min(k + chunk_ticks, piece.k_hi)) * h):
                on_rows = False
                break
    return splines, on_rows


def _values(t, v, x, groups, n_state: int, fits=None):
    """The interpolated state (angle and rate, or value, per group) at times ``x`` from
    the rows ``t``, ``v``; ``fits`` from :func:`_fits` (or None: fitted on ``x``)."""
    splines, on_rows = fits if fits is not None else ([None] * len(groups), None)
    out = np.empty((len(x), n_state))
    for (kind, src, dst), fit in zip(groups, splines):
        if kind == "spline5":
            val, der = _spline(t, v[:, src], x, 5, True, fit)
            out[:, dst[0]], out[:, dst[1]] = val[:, 0], der[:, 0]
        elif kind == "spline3":
            val, _ = _spline(t, v[:, src], x, 3, False, fit)
            out[:, dst[0]] = val[:, 0]
        else:
            d2 = v[:, src[2]:src[2] + 1] if len(src) == 3 else None
            val, der = _hermite(t, v[:, src[0]:src[0] + 1], v[:, src[1]:src[1] + 1], d2, x,
                                on_rows)
            out[:, dst[0]], out[:, dst[1]] = val[:, 0], der[:, 0]
    return out


class _Reader:
    """One pass over the file: checks every row and splits the rows into the pieces that
    the ticks are interpolated from (evaluated later, by the table, chunk by chunk)."""

    def __init__(self, table: "InputTable", h: float, chunk_rows: int):
        self.tab, self.h = table, h
        self.path, self.name = table.path, table.name
        self.chunk_rows = chunk_rows
        self.n_last = table.n_ticks + 1       # the triple at tick N needs the tick after it
        self.pieces = []                      # _Piece, consecutive, from tick 0 to n_last
        self.end_values = {}                  # tick -> state at its end, where a jump follows
        self.next_k = 0
        self.buf_t = np.empty(0)
        self.buf_v = np.empty((0, len(table._src)))
        self.prev_t = None                    # time of the last row read
        self.prev_line = None
        self.repeat = False                   # the last row repeated the time before it
        self.rows = 0
        self.arrow = False                    # a block went through pyarrow's parser

    # --- errors ----------------------------------------------------------------------
    def refuse(self, line, column, message, time=None, expected="a finite number in every cell"):
        where = f"{self.path} line {line}"
        if time is not None:
            where += f" (time {time!r} s)"
        raise ConfigurationError(self.name, f"{where}: {message}", variable=column,
                                 time=time, expected=expected)

    def _time_of(self, text: str):
        cells = text.split(",")
        ti = self.tab._time_col
        if ti < len(cells):
            v = _number(cells[ti])
            if v is not None and math.isfinite(v):
                return v
        return None

    def _bad_cell(self, line, text, j, cell):
        cols = self.tab.columns
        t = None if j == self.tab._time_col else self._time_of(text)
        v = _number(cell)
        if v is None:
            what = f"{cell.strip()!r} is not a number" if cell.strip() else "the cell is empty"
        elif math.isnan(v):
            what = f"{cell.strip()!r} is not a finite number"
        elif cell.strip().lower() in _INF_WORDS:
            what = f"{cell.strip()!r} is not a finite number"
        else:
            what = f"{cell.strip()!r} overflows a double (|x| > {np.finfo(float).max:.4g})"
        self.refuse(line, cols[j], f"column '{cols[j]}': {what}", t)

    def _scan(self, lines, linenos):
        """Find and refuse the first bad row of a chunk the fast parser refused."""
        cols = self.tab.columns
        for r, (text, line) in enumerate(zip(lines, linenos)):
            cells = text.split(",")
            bad = len(cells) != len(cols) or any(
                v is None or not math.isfinite(v) for v in map(_number, cells))
            if bad and r:  # a fault in the time of the rows before it comes first
                self._check_times(np.loadtxt(lines[:r], delimiter=",", comments=None,
                                             ndmin=2)[:, self.tab._time_col], linenos[:r])
            if len(cells) != len(cols):
                t = self._time_of(text)
                missing = cols[len(cells)] if len(cells) < len(cols) else None
                self.refuse(line, missing or f"cell {len(cols) + 1}",
                            f"{len(cells)} cells, the header has {len(cols)}", t,
                            expected="one cell per column: " + ", ".join(cols))
            for j, cell in enumerate(cells):
                v = _number(cell)
                if v is None or not math.isfinite(v):
                    self._bad_cell(line, text, j, cell)
        raise ConfigurationError(self.name, f"{self.path} lines {linenos[0]}-{linenos[-1]} "
                                 "cannot be read", variable="file",
                                 expected="numbers separated by commas")

    # --- rows --------------------------------------------------------------------------
    def block(self, data: bytes, first: int, n: int) -> None:
        """Parse, check and take in ``n`` lines of digits, signs, points, exponents and
        commas only (no comment or blank line), the first being line ``first``: pyarrow's
        parser, or numpy's and the cell-by-cell scan where it refuses the block."""
        import pyarrow as pa
        import pyarrow.csv as pacsv
        linenos = np.arange(first, first + n)
        cols = self.tab.columns
        self.arrow = True
        try:
            tab = pacsv.read_csv(pa.BufferReader(data), read_options=pacsv.ReadOptions(
                column_names=cols, use_threads=False), convert_options=pacsv.ConvertOptions(
                column_types={c: pa.float64() for c in cols}, null_values=[]))
        except (pa.ArrowInvalid, pa.ArrowException):
            tab = None
        if tab is None or tab.num_rows != n or any(c.null_count for c in tab.columns):
            return self.chunk(data.decode("ascii").splitlines(), linenos)
        arr = np.column_stack([c.to_numpy() for c in tab.columns])
        self._rows_in(arr, lambda: data.decode("ascii").splitlines(), linenos)

    def chunk(self, lines, linenos) -> None:
        """Parse, check and take in one chunk of data rows (text, file line numbers)."""
        ncol = len(self.tab.columns)
        try:
            arr = np.loadtxt(lines, delimiter=",", comments=None, ndmin=2, dtype=float)
        except ValueError:
            arr = None
        if arr is None or arr.shape[1] != ncol or any("_" in x for x in lines):
            self._scan(lines, linenos)  # refuses ('_' : numpy and Python disagree on 1_0)
        self._rows_in(arr, lambda: lines, linenos)

    def _rows_in(self, arr, text_of, linenos) -> None:
        """Check the parsed rows (finite, time) and interpolate them."""
        finite = np.isfinite(arr)
        if not finite.all():
            i, j = np.argwhere(~finite)[0]
            if i:  # a fault in the time of the rows before it comes first
                self._check_times(arr[:i, self.tab._time_col], linenos[:i])
            line = text_of()[i]
            self._bad_cell(linenos[i], line, int(j), line.split(",")[j])
        t = arr[:, self.tab._time_col]
        self._check_times(t, linenos)
        self.rows += len(t)
        # split the chunk where a time repeats: each side of a jump is its own segment
        start = 0
        jumps = np.flatnonzero(np.diff(t) == 0) + 1
        if self.prev_t is not None and t[0] == self.prev_t:
            jumps = np.concatenate([[0], jumps])
        v = arr[:, self.tab._src]
        tau = t - self.tab.start_time if self.tab.start_time else t  # the run's own clock
        for j in jumps:
            self._take(tau[start:j], v[start:j])
            self._end_segment(tau[j])
            start = j
        self._take(tau[start:], v[start:])
        self.prev_t, self.prev_line = float(t[-1]), int(linenos[-1])

    def _check_times(self, t, linenos):
        if self.prev_t is None:
            start = self.tab.start_time
            if t[0] > start + 1e-12:
                t0 = float(t[0])
                self.refuse(linenos[0], "time", f"the first row is at {t0!r} s", t0,
                            expected=f"a first row at the start time {start:g} s (or before)"
                            if start else "a first row at time 0 (or before)")
            d = np.diff(t)
            rep_before = False
        else:
            d = np.diff(np.concatenate([[self.prev_t], t]))
            rep_before = self.repeat
        back = np.flatnonzero(d < 0)
        if back.size:
            i = back[0] + (1 if self.prev_t is None else 0)
            before = float(t[i - 1]) if i > 0 else self.prev_t
            line_before = linenos[i - 1] if i > 0 else self.prev_line
            self.refuse(linenos[i], "time", f"time goes back from {before!r} s (line "
                        f"{line_before})", float(t[i]),
                        expected="non-decreasing times (a time on two rows marks a jump)")
        eq = d == 0
        if eq.size:
            third = np.flatnonzero(eq & np.concatenate([[rep_before], eq[:-1]]))
            if third.size:
                i = third[0] + (1 if self.prev_t is None else 0)
                self.refuse(linenos[i], "time", "a third row at the same time", float(t[i]),
                            expected="non-decreasing times (a time on two rows marks a jump)")
            self.repeat = bool(eq[-1])

    def _take(self, t, v):
        if not t.size or self.next_k > self.n_last:  # rows past the last tick: checked only
            return
        self.buf_t = np.concatenate([self.buf_t, t])
        self.buf_v = np.concatenate([self.buf_v, v])
        m = MARGIN_ROWS
        while len(self.buf_t) >= self.chunk_rows + 2 * m:
            n = len(self.buf_t)
            self._evaluate(_ticks_from(self.buf_t[n - m], self.h))
            self.buf_t, self.buf_v = self.buf_t[n - 2 * m:], self.buf_v[n - 2 * m:]

    def _end_segment(self, t_jump):
        """The rows so far end at a jump at ``t_jump``: their ticks are those before it.
        The tick before the jump ends on the values before it (their limit at its end), so
        the plant moves on the old motion up to the jump and starts the next tick on the
        new one."""
        k_j = _ticks_from(t_jump, self.h)
        self._evaluate(k_j)
        if 1 <= k_j <= self.n_last and self.buf_t.size:
            self.end_values[k_j - 1] = _values(self.buf_t, self.buf_v,
                                               np.array([k_j * self.h]), self.tab._groups,
                                               self.tab._n_state)[0]
        self.buf_t, self.buf_v = self.buf_t[:0], self.buf_v[:0]

    def finish(self):
        if self.rows == 0:
            raise ConfigurationError(self.name, f"{self.path} has no data rows",
                                     variable="file", expected="a header and rows of numbers")
        N, t0 = self.tab.n_ticks, self.tab.start_time
        if self.prev_t < t0 + N * self.h - 1e-9:
            self.refuse(self.prev_line, "time", f"the last row is at {self.prev_t!r} s",
                        self.prev_t, expected=f"rows up to the stop time "
                        f"{t0 + N * self.h:g} s")
        self._evaluate(self.n_last + 1)
        return self.pieces

    def _evaluate(self, k_hi):
        """The ticks next_k .. k_hi - 1 come from the buffered rows: one piece. The buffer
        is never written in place (only replaced), so the piece keeps its rows as they
        are now."""
        k_hi = min(k_hi, self.n_last + 1)
        if k_hi <= self.next_k or not self.buf_t.size:
            return
        self.pieces.append(_Piece(self.next_k, k_hi, self.buf_t, self.buf_v))
        self.next_k = k_hi


def _number(cell: str):
    """The float in a cell as the fast parser reads it, or None."""
    if "_" in cell:
        return None
    try:
        return float(cell)
    except ValueError:
        return None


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
                reader = _Reader(self, h, self.chunk_rows)
                while True:
                    raw_lines = fh.readlines(self.chunk_bytes)
                    if not raw_lines:
                        break
                    first = line + 1
                    line += len(raw_lines)
                    data = b"".join(raw_lines)
                    # a row of numbers has >= 3 bytes ("0,0"): a shorter line is blank
                    if not data.translate(None, _NUMERIC) and min(map(len, raw_lines)) > 2:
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
        self._fit_cache = {}                  # piece index -> _fits of that piece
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
                fits = _fits(p, self._groups, self.h, self.chunk_ticks)
                self._fit_cache = {i: fits}
            out[k - a:hi - a] = _values(p.t, p.v, np.arange(k, hi) * self.h, self._groups,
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
            self._rows = rows = self._chunk[j:j + _BLOCK_TICKS].tolist()
            i = 0
        return rows[i]

    def get_outputs(self):
        return self._y
