"""Signal tables: an SSP component of type ``text/csv`` as a source of signals.

The file (OMSimulator and other tools use such tables for boundary conditions) has a
header, its first column the time (s) and one column per signal, named as the
component's output connectors; rows in time order. Between rows a Real signal is
interpolated linearly, an Integer, Enumeration or Boolean one holds the row's value;
before the first row the first row's values hold, after the last the last row's. A time
written twice is a jump: from that time on the second row counts. Each refusal names
the file, the line and the column.
"""

from __future__ import annotations

import bisect
import csv
import math
import os

from cosim.core.component import Component
from cosim.ssp.structure import SSPError

__all__ = ["SignalTable", "TABLE_TYPES", "read_table"]

#: the component types read as signal tables
TABLE_TYPES = ("text/csv",)


def read_table(file: str, element: str, path: str, names) -> tuple[list, dict]:
    """``(times, {name: values})`` of the table at ``path`` for the signals ``names``."""
    rel = os.path.basename(path)

    def bad(line, what, expected, column=None):
        at = f"{rel} line {line}" + (f", column '{column}'" if column else "")
        return SSPError(file, element, f"{at}: {what}", expected=expected)
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise SSPError(file, element, f"table {rel} not found", expected="a CSV file inside "
                       "the archive or beside the SSD") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SSPError(file, element, f"table {rel} cannot be read ({type(exc).__name__})",
                       expected="a text CSV file") from None
    header = [c.strip() for c in rows[0]] if rows else []
    if len(header) < 2:
        raise bad(1, f"header {header}", "a time column and one column per signal")
    for n in names:
        if n not in header[1:]:
            raise bad(1, f"no column '{n}'", "a column named as each output connector: "
                      + ", ".join(names))
    cols = [header.index(n) for n in names]
    times, values = [], {n: [] for n in names}
    for line, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise bad(line, f"{len(row)} cells, the header has {len(header)}",
                      "one cell per column")
        cells = [(0, header[0])] + [(j, header[j]) for j in cols]
        nums = []
        for j, name in cells:
            try:
                v = float(row[j])
            except ValueError:
                raise bad(line, f"{row[j].strip()!r} is not a number", "a finite number "
                          "in every cell", name) from None
            if not math.isfinite(v):
                raise bad(line, f"{row[j].strip()!r} is not a finite number", "a finite "
                          "number in every cell", name)
            nums.append(v)
        t = nums[0]
        if times and (t < times[-1] or len(times) > 1 and t == times[-1] == times[-2]):
            raise bad(line, f"time {t!r} after {times[-1]!r}", "times in order (a time "
                      "at most twice: a jump)", header[0])
        times.append(t)
        for n, v in zip(names, nums[1:]):
            values[n].append(v)
    if not times:
        raise bad(2, "no data rows", "a header and rows of numbers")
    return times, values


class SignalTable(Component):
    """The outputs of a signal table at each tick (see the module's docstring).

    Parameters
    ----------
    name : str
        The component's name (its path in the system).
    times : list of float
        The rows' times (s).
    values : dict of str to list of float
        Each output's column.
    hold : collection of str
        The outputs held between rows (Integer, Enumeration, Boolean); the others are
        interpolated linearly.
    """

    feedthrough = True

    def __init__(self, name: str, times, values: dict, hold=()):
        self.name = name
        self.outputs = tuple(values)
        self.inputs = ()
        self._t = list(times)
        self._cols = [(list(v), n in hold) for n, v in values.items()]
        self._y = [0.0] * len(self.outputs)

    def _at(self, t: float) -> list:
        T = self._t
        i = bisect.bisect_right(T, t) - 1  # the last row at or before t
        if i < 0:
            return [col[0] for col, _ in self._cols]
        if i + 1 >= len(T):
            return [col[-1] for col, _ in self._cols]
        a = (t - T[i]) / (T[i + 1] - T[i])
        return [col[i] if hold else col[i] + a * (col[i + 1] - col[i])
                for col, hold in self._cols]

    def setup(self, h: float) -> None:
        self.h = h
        self._y = self._at(self.t0)

    def set_inputs(self, values) -> None:
        pass

    def do_step(self, tick: int, n: int) -> None:
        self._y = self._at(self.t0 + tick * self.h)

    def get_outputs(self):
        return self._y
