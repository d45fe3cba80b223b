"""``python -m cosim sweep SPEC.toml [options]``: a parameter sweep, here or on a cluster.

Wire it into the main parser with ``add_parser(subparsers)``.
"""

from __future__ import annotations

import argparse

import cosim.cli.options as options

__all__ = ["add_parser", "run_sweep"]

EPILOG = ("SPEC keys: scenario, models, reference, seed, samples, stop_time, [grid] (lists, "
          "Cartesian product), [random] (KEY = { uniform = [lo, hi] } | { normal = [mean, "
          "std] } | { loguniform = [lo, hi] }); swept keys are the plant's --set keys, seed, "
          "servo.omega, servo.zeta, servo.accel_limit, delay, sensor.sigma, timing.jitter, "
          "timing.latency and timing.drop (the controller's timing; a latency replaces the "
          "design's own output delay, rentsch-4.5's 70 ms; SI units). "
          "Exit status: 0 when the sweep ran (a failed run is a row with status failed), "
          "2 a SPEC or option refused at set-up, naming the key.")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``sweep`` command on an argparse subparsers object."""
    p = subparsers.add_parser(
        "sweep", help="run a scenario on several models over a grid and random draws of "
        "parameters, here or on a Dask cluster",
        description="Run the SPEC's scenario on its models at every point (grid x samples, "
        "with random draws) and measure each model against the reference as "
        "compare-models does. Writes DIR/results.csv (row by row, so that --resume picks up "
        "an interrupted sweep), DIR/results.parquet, DIR/summary.json (the SPEC, versions, "
        "commit, FMU hashes, engine) and plots of each metric against each swept key "
        "(a map with the tolerance contour for two keys).", epilog=EPILOG,
        parents=[options.progress()])
    p.add_argument("spec", metavar="SPEC.toml", help="the sweep's SPEC (TOML)")
    p.add_argument("--out", default="results/sweep", metavar="DIR",
                   help="output folder (default ./results/sweep)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run every run on the workers of this Dask scheduler "
                        "(tcp://HOST:8786, or its scheduler file); default: this machine")
    p.add_argument("--jobs", type=int, default=0, metavar="N",
                   help="local worker processes without --scheduler (default 0: one a "
                        "core; 1: this process)")
    p.add_argument("--resume", action="store_true",
                   help="skip the points already in DIR/results.csv")
    p.add_argument("--tol", type=float, default=1e-3, metavar="M",
                   help="tolerance in m for the maps and the fraction within it (default "
                        "0.001)")
    p.add_argument("--no-plots", action="store_true", help="write no plots")
    p.set_defaults(func=run_sweep)
    return p


def run_sweep(args) -> int:
    from cosim.studies.sweep import sweep
    res = sweep(args.spec, args.out, scheduler=args.scheduler, jobs=args.jobs,
                resume=args.resume, tol=args.tol, progress=not args.no_progress,
                plot=not args.no_plots)
    s = res.summary
    for m, block in s["per_model"].items():
        line = f"{m:<14} {block['runs']} runs, {block['failed']} failed"
        if "max_dev_m" in block and m != s["reference"]:
            line += (f", max dev median {block['max_dev_m']['median']:.3e} m, worst "
                     f"{block['max_dev_m']['max']:.3e} m")
        if "fraction_within_tol" in block:
            line += (f", within {s['tolerance_m'] * 1e3:g} mm of {s['reference']} at "
                     f"{block['fraction_within_tol'] * 100:.0f}%")
        print(line)
    eng = s["engine"]
    if eng["kind"] == "cluster":
        where = f"on the cluster at {eng['address']} ({eng['workers']} workers)"
    else:
        where = "in this process" if eng.get("in_process") else \
            f"on {eng['workers']} local workers"
    print(f"{s['points']} points ({s['resumed_points']} resumed), {s['status']['ok']} runs ok, "
          f"{s['status']['failed']} failed; wall time {s['wall_s']:.1f} s {where}; wrote "
          f"{args.out}/results.csv, results.parquet, summary.json"
          + ("" if args.no_plots else " and the plots"))
    return 0
