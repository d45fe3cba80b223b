"""One pass over an input file (:class:`cosim.studies.inputs.InputTable`): every row
checked, the rows split into the pieces that the ticks are interpolated from, a chunk
of the file at a time."""

from __future__ import annotations

import math

import numpy as np

from cosim.core.errors import ConfigurationError
from cosim.studies.interpolation import Piece, interpolate

__all__ = ["Reader", "number", "ticks_from", "CHUNK_ROWS", "CHUNK_BYTES", "CHUNK_TICKS",
           "MARGIN_ROWS", "BLOCK_TICKS", "NUMERIC", "INF_WORDS", "TICK_TOL"]


#: rows interpolated at a time
CHUNK_ROWS = 50_000
#: bytes of the file parsed at a time
CHUNK_BYTES = 4 << 20
#: rows of overlap on either side of a chunk for the local splines
MARGIN_ROWS = 64
#: ticks of the table evaluated at a time (3 MB for a plate's six inputs)
CHUNK_TICKS = 65_536
#: ticks of the table converted to Python lists at a time (do_step reads one list)
BLOCK_TICKS = 4096
#: tick times within this many ticks of a row's time count as that time
TICK_TOL = 1e-9
#: the bytes of a block of plain numbers (no comment, name, space or quote)
NUMERIC = b"0123456789.,+-eE\r\n"
INF_WORDS = ("inf", "+inf", "-inf", "infinity", "+infinity", "-infinity")


def ticks_from(t: float, h: float) -> int:
    """The first tick k with k h >= t (a tick within rounding of t counts as at t)."""
    return max(0, math.ceil(t / h - TICK_TOL))


class Reader:
    """One pass over the file: checks every row and splits the rows into the pieces that
    the ticks are interpolated from (evaluated later, by the table, chunk by chunk)."""

    def __init__(self, table, h: float, chunk_rows: int):
        self.tab, self.h = table, h
        self.path, self.name = table.path, table.name
        self.chunk_rows = chunk_rows
        self.n_last = table.n_ticks + 1       # the triple at tick N needs the tick after it
        self.pieces = []                      # Piece, consecutive, from tick 0 to n_last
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
            v = number(cells[ti])
            if v is not None and math.isfinite(v):
                return v
        return None

    def _bad_cell(self, line, text, j, cell):
        cols = self.tab.columns
        t = None if j == self.tab._time_col else self._time_of(text)
        v = number(cell)
        if v is None:
            what = f"{cell.strip()!r} is not a number" if cell.strip() else "the cell is empty"
        elif math.isnan(v):
            what = f"{cell.strip()!r} is not a finite number"
        elif cell.strip().lower() in INF_WORDS:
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
                v is None or not math.isfinite(v) for v in map(number, cells))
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
                v = number(cell)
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
            self._evaluate(ticks_from(self.buf_t[n - m], self.h))
            self.buf_t, self.buf_v = self.buf_t[n - 2 * m:], self.buf_v[n - 2 * m:]

    def _end_segment(self, t_jump):
        """The rows so far end at a jump at ``t_jump``: their ticks are those before it.
        The tick before the jump ends on the values before it (their limit at its end), so
        the plant moves on the old motion up to the jump and starts the next tick on the
        new one."""
        k_j = ticks_from(t_jump, self.h)
        self._evaluate(k_j)
        if 1 <= k_j <= self.n_last and self.buf_t.size:
            self.end_values[k_j - 1] = interpolate(self.buf_t, self.buf_v,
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
        self.pieces.append(Piece(self.next_k, k_hi, self.buf_t, self.buf_v))
        self.next_k = k_hi


def number(cell: str):
    """The float in a cell as the fast parser reads it, or None."""
    if "_" in cell:
        return None
    try:
        return float(cell)
    except ValueError:
        return None
