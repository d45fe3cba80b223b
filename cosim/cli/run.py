"""``python -m cosim run NAME``: one named scenario, its figures of merit next to the
paper's claim, optionally live in the browser."""

from __future__ import annotations

import argparse
import sys
import warnings

import cosim.cli.options as options
from cosim.cli.options import EPILOG
from cosim.core.coupling import COUPLINGS
from cosim.studies.timings import PRESETS, preset

__all__ = ["add_parser"]

FIGURES = ("settling_time_s", "max_error_after_2s_m", "rms_error_m", "max_abs_angle_rad",
           "saturated", "amplitude_ratio")


def _cmd(args) -> int:
    from cosim.live import LiveViewWarning
    from cosim.live.server import is_loopback
    from cosim.studies.run import run_named
    args.out = args.out or f"results/run/{args.name}"
    live = None
    if args.live:
        live = {"host": args.host, "port": args.port,
                "on_url": lambda url: print(f"live view: {url}", flush=True)}
    with warnings.catch_warnings():
        if args.live and not is_loopback(args.host):  # said once, in one line
            warnings.simplefilter("ignore", LiveViewWarning)
            print(f"warning: the live view listens on {args.host}: anyone who can reach it "
                  "and has the printed URL can watch and steer the run", file=sys.stderr,
                  flush=True)
        s = options.written(run_named, args.out, args.name, plant=args.plant,
                            seed=args.seed, animate=args.animate, servo=not args.no_servo,
                            settings=options.settings(args.set), coupling=args.coupling,
                            real_time=args.real_time, stop_time=args.stop_time,
                            manipulations=options.manipulations(args.manipulations),
                            live=live, timing=preset(args.timing) if args.timing else None,
                            loops=args.loops)
    if s["status"] == "stopped":
        print(f"stopped at t = {s.get('status_at_s', 0.0) or 0.0:.3f} s")
    print(f"{s['scenario']} on {s['plant']}: " + ", ".join(
        f"{k}={s[k]:.4g}" if isinstance(s[k], float) else f"{k}={s[k]}"
        for k in FIGURES if k in s))
    print(f"paper: {s['paper_claim']}")
    if s.get("real_time"):
        print(options.pace_line(s["real_time"]))
    print(f"wrote {args.out}/trajectory.csv, {args.out}/summary.json, {args.out}/run.png"
          + (f", {args.out}/animation.gif" if args.animate else ""))
    return 0


def add_parser(subparsers, scenarios) -> argparse.ArgumentParser:
    """Register ``run`` (``scenarios``: the scenario names, for the help)."""
    r = subparsers.add_parser(
        "run", help="run one named scenario",
        parents=[options.seed(), options.real_time(), options.loops()],
        description="Run a named scenario and report its figures of merit next to the "
        "paper's claim. Writes DIR/trajectory.csv, DIR/summary.json and DIR/run.png.",
        epilog=EPILOG)
    r.add_argument("name", metavar="NAME", help="scenario: " + ", ".join(scenarios))
    r.add_argument("--plant", default=None, metavar="NAME",
                   help="plant (default: the scenario's own)")
    r.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default results/run/NAME)")
    r.add_argument("--animate", action="store_true",
                   help="also write DIR/animation.gif: the plate from above with the ball, "
                        "its path, the reference and the tilt")
    r.add_argument("--no-servo", action="store_true",
                   help="ideal actuator: the controller's angle goes straight to the plant "
                        "(Rentsch §4.2 simulations; only for plants that need no angle "
                        "derivatives, i.e. linear-di)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="plant setting, one per flag")
    r.add_argument("--coupling", choices=list(COUPLINGS), default=None,
                   help="feedthrough (default): reference, sensor, controller and servo "
                        "pass their values on within the tick (docs/semantics.md); jacobi: "
                        "libcosim's fixed-step algorithm, each component on the values of "
                        "the tick before (one step more per component in the loop); "
                        "implicit: a loop of one rate through a plant iterated with state "
                        "rollback until the held input equals the output at the step's end; "
                        "strong: the Model Exchange FMUs integrated together as one ODE")
    r.add_argument("--timing", default=None, metavar="PRESET[:SPREAD]",
                   help="the controller's timing on a real computer, a preset: "
                        + "; ".join(f"{k}: {v[0]}" for k, v in PRESETS.items())
                        + " (SPREAD in s, default 0.02; its latency replaces the design's "
                        "own output delay). Jitter, latency and drops of your own: "
                        "python -m cosim timing")
    r.add_argument("--stop-time", type=float, default=None, metavar="T",
                   help="end time in s (default: the scenario's own)")
    r.add_argument("--live", action="store_true",
                   help="serve the run in the browser while it goes and print the page's "
                        "address: the plate from above, strip charts, pause/resume/stop; "
                        "a click on the plate moves the set-point (recorded in "
                        "summary.json as manipulations). The printed URL carries the "
                        "run's token; only that page may connect. Best with --real-time")
    r.add_argument("--port", type=int, default=0, help="--live: port (default 0: a free one)")
    r.add_argument("--host", default="127.0.0.1",
                   help="--live: address to listen on (default 127.0.0.1, this machine "
                        "only; another one warns: anyone with the printed URL, which "
                        "carries the run's token, can then steer the run)")
    r.add_argument("--manipulations", default=None, metavar="FILE",
                   help="replay set-point changes: a JSON list of [tick, input, value] or a "
                        "live run's summary.json; the run gives the same bits")
    r.set_defaults(func=_cmd)
    return r
