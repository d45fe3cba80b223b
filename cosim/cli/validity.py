"""``python -m cosim validity-map``: the simpler models' deviation over a grid of tilt
amplitude, frequency and ball distance."""

from __future__ import annotations

import argparse
import math

import cosim.cli.options as options
from cosim.cli.options import EPILOG

__all__ = ["add_parser"]


def _cmd(args) -> int:
    from cosim.studies.validity import validity_map
    amplitudes = options.floats(args.amplitudes_deg, "--amplitudes-deg", "validity-map")
    frequencies = options.floats(args.frequencies, "--frequencies", "validity-map")
    distances = options.floats(args.distances, "--distances", "validity-map")
    s = options.written(validity_map, args.out, [math.radians(a) for a in amplitudes],
                        frequencies, distances, args.models.split(","), args.reference,
                        args.horizon, args.tol, None, args.jobs, options.settings(args.set),
                        progress=not args.no_progress, scheduler=args.scheduler)
    for m, frac in s["fraction_within_tol"].items():
        print(f"{m:<10} within {args.tol * 1e3:g} mm of {args.reference} over {args.horizon:g} s "
              f"at {frac * 100:.0f}% of {s['points']} grid points")
    print(f"wall time {s['wall_s']:.1f} s ({s['runs']} runs, {s['jobs']} job(s)); wrote "
          f"{args.out}/validity.csv, {args.out}/summary.json and the heat maps")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``validity-map``."""
    v = subparsers.add_parser(
        "validity-map", help="deviation of the simpler models over a grid of tilt "
        "amplitude, frequency and ball distance",
        parents=[options.workers(), options.progress()],
        description="Open loop: beta = A sin(2 pi f t), ball at rest at u(0) = distance. "
        "For every grid point, the largest distance of each model's ball position from "
        "the reference over the horizon. Writes DIR/validity.csv, DIR/summary.json and a "
        "heat map per model with the tolerance contour.", epilog=EPILOG)
    v.add_argument("--amplitudes-deg", default="1,2,5,10,20",
                   help="tilt amplitudes in degrees (default 1,2,5,10,20)")
    v.add_argument("--frequencies", default="0.2,0.5,1,2",
                   help="excitation frequencies in Hz (default 0.2,0.5,1,2)")
    v.add_argument("--distances", default="0,0.1,0.2,0.4",
                   help="initial ball distances from the pivot in m (default 0,0.1,0.2,0.4)")
    v.add_argument("--models", default="reduced,linear,linear-di",
                   help="models to map (default reduced,linear,linear-di)")
    v.add_argument("--reference", default="full", help="reference model (default full)")
    v.add_argument("--horizon", type=float, default=5.0, help="horizon in s (default 5)")
    v.add_argument("--tol", type=float, default=1e-3, help="tolerance in m (default 0.001)")
    v.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="plant setting for every model, one per flag (default ball: hollow, "
                        "10 g, 20 mm)")
    v.add_argument("--out", default="results/validity-map", metavar="DIR",
                   help="output folder (default ./results/validity-map)")
    v.set_defaults(func=_cmd)
    return v
