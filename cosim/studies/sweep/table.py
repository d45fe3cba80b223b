"""A sweep's table: its columns, results.csv (written row by row, so that ``--resume``
picks an interrupted sweep up) and results.parquet."""

from __future__ import annotations

import csv
import os

from cosim.studies.sweep.point import METRICS, TAIL
from cosim.studies.sweep.spec import Point, SweepSpec, refuse

__all__ = ["cell", "columns_of", "column_types", "write_csv", "write_parquet", "point_key",
           "read_done"]

def cell(v) -> str:
    """A CSV cell that reads back to the same value (floats by repr)."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return " ".join(str(v).split()) if isinstance(v, str) else str(v)


def columns_of(spec: SweepSpec) -> tuple[str, ...]:
    return spec.keys + ("sample", "noise_seed", "model") + METRICS + TAIL


def write_csv(path, columns, rows) -> str:
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        w.writerows([cell(r[c]) for c in columns] for r in rows)
    os.replace(tmp, path)  # a reader never sees half a file
    return path


def write_parquet(path, columns, rows, types) -> str:
    import pyarrow as pa
    import pyarrow.parquet as pq
    pa_type = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(),
               "str": pa.string()}
    schema = pa.schema([(c, pa_type[types[c]]) for c in columns])
    table = pa.Table.from_pylist([{c: r[c] for c in columns} for r in rows], schema=schema)
    pq.write_table(table, path)
    return path


def column_types(spec: SweepSpec) -> dict:
    types = {}
    for k, values in spec.grid.items():
        v = values[0]
        types[k] = ("bool" if isinstance(v, bool) else "int" if isinstance(v, int)
                    else "float" if isinstance(v, float) else "str")
    types.update({k: "float" for k in spec.random})
    types.update({"sample": "int", "noise_seed": "int", "model": "str", "status": "str",
                  "error": "str", "wall_s": "float", "status_at_s": "float"})
    types.update({m: "float" for m in METRICS})
    return types



def point_key(keys, values: dict, sample) -> tuple:
    return tuple(cell(values[k]) for k in keys) + (str(sample),)


def read_done(path: str, spec: SweepSpec, points: list[Point]) -> dict:
    """--resume: the rows of results.csv by point index, for the points of this SPEC
    whose every model has its row (a point cut off half-way runs again)."""
    columns = columns_of(spec)
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            return {}
        if tuple(header) != columns:
            raise refuse(f"{path} has the columns of another SPEC", "--resume",
                          "the results.csv this SPEC wrote, or a run without --resume")
        found: dict[tuple, dict] = {}
        nk = len(spec.keys)
        for cells in reader:
            if len(cells) != len(columns):  # a line cut off by an interrupted write
                continue
            rec = dict(zip(columns, cells))
            found.setdefault(tuple(cells[:nk]) + (rec["sample"],), {})[rec["model"]] = rec
    done = {}
    for p in points:
        recs = found.get(point_key(spec.keys, p.values, p.sample))
        if recs is None or any(m not in recs for m in spec.models):
            continue
        rows = []
        for m in spec.models:
            rec = recs[m]
            row = {**p.values, "sample": p.sample, "noise_seed": p.noise_seed, "model": m}
            for c in METRICS + ("wall_s", "status_at_s"):
                row[c] = float(rec[c]) if rec[c] != "" else None
            row["status"] = rec["status"]
            row["error"] = rec["error"] or None
            rows.append(row)
        done[p.index] = rows
    return done
