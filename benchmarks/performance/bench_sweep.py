"""Sweeps: the per-run cost of each plant, the engine's overhead per run, and the scaling
from one local worker to two.

(a) One run of the scenario (build + run, the controller design included) per plant, in
this process, and for the plants with compiled code also through the isolated child a
sweep runs them in (the child warm: its start-up is paid once per worker).
(b) The same sweep (grid x samples on the reference and one model) in this process
(``--jobs 1``, no Dask), on a local Dask cluster of one worker and on one of two, both
warmed by a small sweep first, in turns for ``--rounds`` rounds keeping the fastest of
each, and cold with ``jobs=2`` (start-up included). The
engine's overhead per run is the sweep's wall time less the runs' own seconds, per run;
the scaling is the one-worker time over the two-worker time, in the same call.
(c) From (a) and (b): what a 10 000-point study with the Exudyn reference and the four
analytic models needs, in worker hours.

Run:  .venv/bin/python -m benchmarks.performance.bench_sweep [--points 40]
Writes results/benchmarks/sweep.json. The numbers are wall-clock seconds on the machine
it runs on: compare them only within one run (another load on the machine shows in the
load average printed with them).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import statistics
import time

from cosim.studies.engine import Isolator
from cosim.studies.scenarios import SCENARIOS
from cosim.studies.sweep import sweep
from cosim.studies.sweep.point import run_model
from benchmarks.performance import description

PLANTS = ("full", "reduced", "linear", "linear-di", "exudyn", "fmu:reduced", "fmu:linear")
STUDY_MODELS = ("exudyn", "full", "reduced", "linear", "linear-di")   # compare-models' list


def per_run_cost(scenario: str, repeats: int) -> list[dict]:
    scn = SCENARIOS[scenario]
    iso = Isolator()
    rows = []
    try:
        for plant in PLANTS:
            run_model(scn, plant, {}, 0)     # imports, FMU build: not part of a run
            own = [run_model(scn, plant, {}, 0).wall_s for _ in range(repeats)]
            row = {"plant": plant, "run_s": statistics.median(own)}
            if plant.startswith(("exudyn", "fmu")):
                iso.call(run_model, scn, plant, {}, 0)   # start the child
                t = []
                for _ in range(repeats):
                    t0 = time.perf_counter()
                    iso.call(run_model, scn, plant, {}, 0)
                    t.append(time.perf_counter() - t0)
                row["isolated_s"] = statistics.median(t)
            rows.append(row)
    finally:
        iso.close()
    return rows


def _spec(scenario: str, points: int, models) -> dict:
    return {"scenario": scenario, "models": list(models), "seed": 1,
            "samples": max(1, points // 4), "grid": {"u0": [0.0, 0.02, 0.04, 0.06]},
            "random": {"ball.r": {"uniform": [0.015, 0.03]}}}


def _timed(spec, **kw) -> tuple[float, float, int]:
    """(wall s, the runs' own seconds summed, runs)."""
    t0 = time.perf_counter()
    res = sweep(spec, progress=False, **kw)
    wall = time.perf_counter() - t0
    assert all(r["status"] == "ok" for r in res.rows), "a benchmark run failed"
    return wall, sum(r["wall_s"] for r in res.rows), len(res.rows)


def scaling(scenario: str, points: int, rounds: int) -> dict:
    from distributed import LocalCluster
    spec = _spec(scenario, points, ("full", "linear"))
    warm = {**spec, "samples": 1, "grid": {"u0": [0.0, 0.02]}}
    out = {}
    kw = dict(threads_per_worker=1, processes=True, dashboard_address=None,
              scheduler_kwargs={"dashboard_address": ":0"}, silence_logs=logging.ERROR)
    with LocalCluster(n_workers=1, **kw) as one, LocalCluster(n_workers=2, **kw) as two:
        engines = {"serial": {"jobs": 1}, "dask_1": {"scheduler": one.scheduler_address},
                   "dask_2": {"scheduler": two.scheduler_address}}
        for k in ("dask_1", "dask_2"):
            for _ in range(2):  # every worker has imported the project
                _timed(warm, **engines[k])
        # rounds in turn, the fastest of each kept: the other load of a shared machine
        # comes and goes, and it only ever slows a round down
        for _ in range(rounds):
            for k, e in engines.items():
                wall, own, runs = _timed(spec, **e)
                if k not in out or wall < out[k]["wall_s"]:
                    out[k] = {"wall_s": wall, "runs_s": own, "runs": runs}
    wall, own, runs = _timed(spec, jobs=2)
    out["cold_jobs_2"] = {"wall_s": wall, "runs_s": own, "runs": runs}
    for k, v in out.items():
        workers = 2 if k in ("dask_2", "cold_jobs_2") else 1
        # the runs' own time is spread over the workers; the rest is the engine's
        v["overhead_per_run_s"] = (v["wall_s"] - v["runs_s"] / workers) / v["runs"] * workers
    out["speedup_2_over_1"] = out["dask_1"]["wall_s"] / out["dask_2"]["wall_s"]
    out["speedup_2_over_serial"] = out["serial"]["wall_s"] / out["dask_2"]["wall_s"]
    # > 1: the runs themselves were slower side by side (cores shared with other work)
    out["run_time_2_over_1"] = out["dask_2"]["runs_s"] / out["dask_1"]["runs_s"]
    return out


def estimate(costs: list[dict], overhead_s: float, points: int = 10_000) -> dict:
    by = {r["plant"]: r for r in costs}
    per_point = sum(by[m].get("isolated_s", by[m]["run_s"]) for m in STUDY_MODELS) + \
        overhead_s * len(STUDY_MODELS)
    cpu_h = points * per_point / 3600.0
    return {"points": points, "models": list(STUDY_MODELS), "per_point_s": per_point,
            "worker_hours": cpu_h,
            "hours_with": {str(w): cpu_h / w for w in (1, 8, 16, 32, 64)}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--scenario", default="rentsch-lqr-sine", help="scenario (default "
                    "rentsch-lqr-sine, 10 s)")
    ap.add_argument("--points", type=int, default=40, help="points of the scaling sweep")
    ap.add_argument("--repeats", type=int, default=3, help="runs per plant for its cost")
    ap.add_argument("--rounds", type=int, default=2, help="rounds of the scaling sweeps (the "
                    "fastest of each kept)")
    ap.add_argument("--out", default="results/benchmarks", help="output folder")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()
    costs = per_run_cost(args.scenario, args.repeats)
    scale = scaling(args.scenario, args.points, args.rounds)
    est = estimate(costs, scale["serial"]["overhead_per_run_s"])
    load1 = os.getloadavg()
    stop = SCENARIOS[args.scenario].stop_time
    print(f"(a) one run of {args.scenario} ({stop:g} s simulated), build + run, median of "
          f"{args.repeats}")
    print(f"{'plant':<14}{'in process [s]':>16}{'isolated [s]':>14}")
    for r in costs:
        iso = f"{r['isolated_s']:.3f}" if "isolated_s" in r else "-"
        print(f"{r['plant']:<14}{r['run_s']:>16.3f}{iso:>14}")
    print(f"(b) a sweep of {scale['serial']['runs']} runs (full + linear)")
    print(f"{'engine':<14}{'wall [s]':>10}{'runs [s]':>10}{'overhead/run [ms]':>19}")
    for k in ("serial", "dask_1", "dask_2", "cold_jobs_2"):
        v = scale[k]
        print(f"{k:<14}{v['wall_s']:>10.2f}{v['runs_s']:>10.2f}"
              f"{v['overhead_per_run_s'] * 1e3:>19.1f}")
    print(f"speed-up, 2 workers over 1: {scale['speedup_2_over_1']:.2f} x "
          f"(over this process: {scale['speedup_2_over_serial']:.2f} x); a run's own time "
          f"with 2 workers over 1: {scale['run_time_2_over_1']:.2f}")
    print(f"(c) {est['points']} points on {', '.join(est['models'])}: {est['per_point_s']:.2f} s "
          f"a point, {est['worker_hours']:.1f} worker hours: " + ", ".join(
              f"{h:.2f} h on {w}" for w, h in est["hours_with"].items()))
    print(f"load average before {load0[0]:.2f}, after {load1[0]:.2f} on {os.cpu_count()} "
          "cores")
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "sweep.json"), "w") as fh:
        json.dump({"scenario": args.scenario, "per_run": costs, "scaling": scale,
                   "estimate": est, "load_average": [load0, load1],
                   "cores": os.cpu_count()}, fh, indent=2)


if __name__ == "__main__":
    main()
