"""``sweep``: one scenario on several models over a grid and random draws of parameters.

A SPEC (a TOML file, or the dict it reads to) names a scenario, the models and the
parameters to vary::

    scenario = "rentsch-lqr-sine"
    models = ["full", "linear"]      # the reference as in compare-models unless reference = "..."
    seed = 7                         # seeds the random draws and the noise
    samples = 3                      # random draws per grid point
    stop_time = 2.0                  # optional: a shorter run than the scenario's (s)
    physical = true                  # optional: also the physical ball (default false)
    [grid]                           # lists: Cartesian product
    "ball.hollow" = [true, false]
    "u0" = [0.0, 0.05]
    [random]                         # uniform, loguniform = [lo, hi]; normal = [mean, std]
    "ball.r" = { uniform = [0.015, 0.03] }

Keys are the plant's ``--set`` keys, ``seed`` (the noise seed, swept) and the scenario's
parameters ``servo.omega`` (rad/s), ``servo.zeta``, ``servo.accel_limit`` (rad/s^2),
``delay`` (s, the actuation delay where the scenario has one), ``sensor.sigma`` (m) and
the controller's timing ``timing.jitter``, ``timing.latency`` (s, rounded to whole 1 ms
ticks) and ``timing.drop`` (a probability; :class:`cosim.Timing`).

A point is its parameter values and its sample index. Its noise seed is its ``seed``
(swept, else the SPEC's) plus the sample index, so sample 0 of a point is what
``python -m cosim run`` / ``compare-models --seed SEED`` give with the same settings, and
every grid point of one sample shares its noise (common random numbers). The random
draws of a point come from a generator seeded by the SPEC's seed, the grid point's index
and the sample index: the same SPEC gives the same points and the same numbers, wherever
they run. Each point runs the scenario on every model and measures it against the
reference model as compare-models does (:mod:`cosim.studies.deviation`).

A run that fails (a refused parameter value, a failed step, the ball off the plate, a
crashed plant process, a lost worker) is a row with ``status = "failed"`` and its
``error``; the sweep goes on. Plants with compiled code (FMUs, Exudyn) run in an
isolated child process (:func:`cosim.studies.engine.isolated`), so that a crash takes
one run down, after one retry, not the worker.
"""

from __future__ import annotations

import csv
import math
import os
import time
from dataclasses import dataclass

import numpy as np

from cosim.core.artifacts import commit, file_sha256, versions, write_json
from cosim.core.errors import ConfigurationError
from cosim.plants.fmu_plants import fmu_paths
from cosim.studies.engine import Engine, resolve_jobs
from cosim.studies.sweep.plots import plots
from cosim.studies.sweep.point import METRICS, one_line, point_job
from cosim.studies.sweep.spec import (DISTRIBUTIONS, SCENARIO_KEYS, Point, SweepSpec,
                                      is_number, key_kinds, load_spec, point_setup,
                                      refuse)
from cosim.studies.sweep.table import (cell, column_types, columns_of, read_done,
                                       write_csv, write_parquet)

__all__ = ["sweep", "SweepResult", "SweepSpec", "Point", "load_spec", "SCENARIO_KEYS",
           "METRICS", "DISTRIBUTIONS"]

@dataclass
class SweepResult:
    """The rows of a sweep, one per point and model, and its summary.

    Attributes
    ----------
    rows : list of dict
        Keyed by :attr:`columns`: the swept keys, ``sample``, ``noise_seed``, ``model``,
        the metrics (:data:`METRICS`; None where a run has none), ``wall_s`` (the run's
        own seconds), ``status`` (ok, failed, off-plate, contact-lost, slip), ``status_at_s``, ``error``.
    columns : tuple of str
    summary : dict
        What summary.json holds: the SPEC, provenance, the engine, counts and per-model
        statistics.
    """
    rows: list
    columns: tuple
    summary: dict

    def column(self, name: str) -> list:
        """The values of column ``name``, row by row."""
        if name not in self.columns:
            raise ConfigurationError("sweep", f"no column '{name}'", variable=name,
                                     expected="one of: " + ", ".join(self.columns))
        return [r[name] for r in self.rows]

    def write(self, out_dir: str, plot: bool = True) -> list[str]:
        """Write DIR/results.csv, DIR/results.parquet, DIR/summary.json and, with
        ``plot``, DIR/<key>.png (each metric against each swept key, one colour a model)
        and, for two swept keys, DIR/map_<model>.png (max_dev_m with the tolerance
        contour). Returns the paths written."""
        os.makedirs(out_dir, exist_ok=True)
        paths = [write_csv(os.path.join(out_dir, "results.csv"), self.columns, self.rows),
                 write_parquet(os.path.join(out_dir, "results.parquet"), self.columns,
                                self.rows, self.summary["column_types"])]
        if plot:
            paths += plots(out_dir, self)
        path = os.path.join(out_dir, "summary.json")
        write_json(path, {**self.summary, "files": [os.path.basename(p) for p in
                                                   paths + [path]]})
        return paths + [path]


def _statistics(spec: SweepSpec, rows: list, tol: float) -> dict:
    per = {}
    for m in spec.models:
        mine = [r for r in rows if r["model"] == m]
        ok = [r for r in mine if r["error"] is None]  # slid or lifted off: still measured
        block = {"runs": len(mine), "failed": len(mine) - len(ok),
                 "run_wall_s_mean": float(np.mean([r["wall_s"] for r in mine
                                                   if r["wall_s"] is not None]))
                 if mine else None}
        for metric in METRICS:
            vals = [r[metric] for r in ok if isinstance(r[metric], float)
                    and math.isfinite(r[metric])]
            if vals:
                block[metric] = {"min": min(vals), "median": float(np.median(vals)),
                                 "max": max(vals)}
        devs = [r["max_dev_m"] for r in ok if r["max_dev_m"] is not None]
        if m != spec.reference and devs:
            block["fraction_within_tol"] = float(np.mean([d <= tol for d in devs]))
        per[m] = block
    return per


def sweep(spec, out_dir: str | None = None, *, scheduler: str | None = None, jobs: int = 1,
          resume: bool = False, tol: float = 1e-3, progress: bool = True,
          plot: bool = True) -> SweepResult:
    """Run a parameter sweep of one scenario on several models.

    Parameters
    ----------
    spec : str, os.PathLike, dict or SweepSpec
        The SPEC (see the module doc): a TOML file or the dict it reads to.
    out_dir : str or None
        Where to write results.csv (row by row as points finish, so that ``resume``
        can pick up an interrupted sweep), results.parquet, summary.json and the plots.
        None: write nothing (call :meth:`SweepResult.write` later).
    scheduler : str or None
        Address of a Dask scheduler (``tcp://HOST:8786``) or its scheduler file: every
        run goes to its workers. None: this machine, with ``jobs`` workers.
    jobs : int
        Local worker processes (default 1: this process, no Dask; 0: every core).
    resume : bool
        Skip the points whose rows ``out_dir``/results.csv already holds.
    tol : float
        Tolerance in m for ``fraction_within_tol`` and the contour of the maps.
    progress : bool
        Show a progress bar with the rate and the time left.
    plot : bool
        Write the plots (with ``out_dir``).

    Returns
    -------
    SweepResult
        One row per point and model, in point order (the reference model included).

    Raises
    ------
    ConfigurationError
        A refused SPEC (naming the key), ``resume`` without ``out_dir`` or with the
        results of another SPEC, an unreachable scheduler. Failed runs are rows, not
        errors.

    Examples
    --------
    >>> res = sweep({"scenario": "lqr-step", "models": ["linear"], "stop_time": 1.0,
    ...              "grid": {"u0": [0.0, 0.05]}}, progress=False)   # doctest: +SKIP
    >>> [(r["u0"], r["model"], r["status"]) for r in res.rows]      # doctest: +SKIP
    [(0.0, 'full', 'ok'), (0.0, 'linear', 'ok'), (0.05, 'full', 'ok'), (0.05, 'linear', 'ok')]
    """
    spec = load_spec(spec)
    if not (is_number(tol) and tol > 0):
        raise refuse(f"tol={tol!r}", "tol", "a positive distance in m")
    if resume and out_dir is None:
        raise refuse("resume needs the folder of the earlier results", "resume",
                      "an out_dir holding results.csv")
    t_start = time.perf_counter()
    points = spec.points()
    columns = columns_of(spec)
    csv_path = None if out_dir is None else os.path.join(out_dir, "results.csv")
    done = {}
    if resume and os.path.isfile(csv_path):
        done = read_done(csv_path, spec, points)
    todo = [p for p in points if p.index not in done]
    tasks = []
    for p in todo:
        scn, settings = point_setup(spec, p.values)
        tasks.append((scn, spec.models, spec.reference, settings, p.noise_seed,
                      spec.physical))
    fmus = {m: {"path": path, "sha256": file_sha256(path)}
            for m, path in fmu_paths(spec.models).items()}
    by_point = dict(done)
    # the engine first: a scheduler that does not answer leaves earlier results alone
    # no more local workers than points: each one costs its start and imports; they
    # stop while the summary and the files are made (close_later)
    with Engine(scheduler, min(resolve_jobs(jobs), max(1, len(tasks))),
                close_later=True) as engine:
        writer = fh = None
        if out_dir is not None:
            os.makedirs(out_dir, exist_ok=True)
            # the file afresh with the rows kept, then each point appended as it finishes
            write_csv(csv_path, columns, [r for i in sorted(done) for r in done[i]])
            fh = open(csv_path, "a", newline="")
            writer = csv.writer(fh)
        try:
            for i, outcome, error in engine.imap(point_job, tasks, progress=progress,
                                                 desc=f"sweep {spec.scenario}", unit="point"):
                p = todo[i]
                if error is not None:  # the job itself was lost (its worker died twice, ...)
                    outcome = [{**dict.fromkeys(METRICS), "wall_s": None, "status": "failed",
                                "status_at_s": None, "error": f"point lost: {one_line(error)}"}
                               for _ in spec.models]
                rows = [{**p.values, "sample": p.sample, "noise_seed": p.noise_seed,
                         "model": m, **res} for m, res in zip(spec.models, outcome)]
                by_point[p.index] = rows
                if writer is not None:
                    writer.writerows([cell(r[c]) for c in columns] for r in rows)
                    fh.flush()
        finally:
            if fh is not None:
                fh.close()
        info = engine.info()
    try:  # the workers' close (close_later) ends before this returns
        rows = [r for i in sorted(by_point) for r in by_point[i]]
        # a slip or a lift-off is no failure
        failed = [r for r in rows if r["error"] is not None]
        summary = {
            "spec": spec.source, "scenario": spec.scenario, "models": list(spec.models),
            "reference": spec.reference, "seed": spec.seed, "samples": spec.samples,
            "stop_time_s": spec.stop_time, "keys": key_kinds(spec),
            "noise_seed": "the point's seed (swept, else the SPEC's) plus its sample index",
            "points": len(points), "rows": len(rows), "resumed_points": len(done),
            "status": {"ok": len(rows) - len(failed), "failed": len(failed)},
            "first_errors": [{"model": r["model"], "sample": r["sample"], "error": r["error"],
                              **{k: r[k] for k in spec.keys}} for r in failed[:5]],
            "tolerance_m": tol, "per_model": _statistics(spec, rows, tol),
            "engine": info, "versions": versions(), **commit(), "fmus": fmus,
            "wall_s": time.perf_counter() - t_start, "columns": list(columns),
            "column_types": column_types(spec),
        }
        result = SweepResult(rows, columns, summary)
        if out_dir is not None:
            result.write(out_dir, plot=plot)
    finally:
        engine.join()
    return result
