"""``python -m cosim simulate``: replay an input file open loop through one plant."""

from __future__ import annotations

import argparse

import cosim.cli.options as options
from cosim.cli.options import EPILOG

__all__ = ["add_parser"]


def _cmd(args) -> int:
    from cosim.plants.fmu_plants import isolation_settings
    from cosim.studies.simulate import simulate
    settings = {**options.with_maps(options.settings(args.set), args),
                **isolation_settings(args.isolate, args.step_timeout)}
    summary = options.written(simulate, args.out, args.plant, args.input, args.stop_time,
                              None, settings, h=args.h, seed=args.seed,
                              record_every=args.record_every, real_time=args.real_time,
                              start_time=args.start_time)
    if summary["status"] == "ended":  # the FMU's own end of the run, said once
        print(summary["end_message"])
    if summary.get("real_time"):
        print(options.pace_line(summary["real_time"]))
    print(f"{args.plant}: {summary['t_end_s']:.3f} s simulated in {summary['wall_s']:.2f} s "
          f"({summary['real_time_factor']:.1f}x real time); wrote {args.out}/trajectory.csv, "
          f"{args.out}/summary.json")
    return 0


def add_parser(subparsers, plants) -> argparse.ArgumentParser:
    """Register ``simulate`` (``plants``: the plant names, for the help)."""
    s = subparsers.add_parser(
        "simulate", help="replay an input file open loop through one plant",
        parents=[options.seed(), options.real_time()],
        description="Replay FILE.csv (time and alpha/beta [+ derivatives] in rad, or F1/F2 "
        "in N) straight into a plant, no servo. Writes DIR/trajectory.csv every 1 ms and "
        "DIR/summary.json.", epilog=EPILOG)
    s.add_argument("--plant", required=True, metavar="NAME",
                   help="plant name: " + ", ".join(plants))
    s.add_argument("--input", required=True, metavar="FILE.csv", help="input table")
    s.add_argument("--record-every", type=int, default=1, metavar="N",
                   help="record every N-th tick (default 1; long records stream to disk, "
                        "memory stays bounded)")
    s.add_argument("--stop-time", required=True, type=float, metavar="T",
                   help="end time in s (the run's length a multiple of the base step)")
    s.add_argument("--start-time", type=float, default=None, metavar="T0",
                   help="start time in s (default: a user's FMU's DefaultExperiment "
                        "startTime, else 0); the input file starts at T0 or before")
    s.add_argument("--out", default="results/simulate", metavar="DIR",
                   help="output folder (default results/simulate)")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="plant setting, one per flag: ball.m, ball.r, ball.hollow, ball.J, "
                        "u0, v0, u_dot0, v_dot0, d, g, plate.half_u, plate.half_v, "
                        "substeps, ... (SI units)")
    s.add_argument("--h", type=float, default=1e-3, help="base step in s (default 0.001)")
    s.add_argument("--map", action="append", metavar="OURS=THEIRS",
                   help="FMU plants: signal OURS is the FMU's variable THEIRS, one pair per "
                        "flag (names that match need none), e.g. --map alpha=phi")
    s.add_argument("--isolate", action=argparse.BooleanOptionalAction, default=None,
                   help="FMU plants: run the FMU in a child process, so that its crash or "
                        "hang fails the run (default: a user's FMU isolated, ours not)")
    s.add_argument("--step-timeout", type=float, default=None, metavar="S",
                   help="isolated FMU plants: seconds of wall time per step (default 10)")
    s.set_defaults(func=_cmd)
    return s
