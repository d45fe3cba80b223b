"""``python -m cosim timing SCENARIO [options]``: Monte Carlo runs of a scenario under a
controller timing (jitter, latency, dropped samples), the exact expected cost where the
loop is linear."""

from __future__ import annotations

import argparse

import cosim.cli.options as options
from cosim.cli.options import EPILOG

__all__ = ["add_parser"]

SPEC = ("SPEC: seconds (0.002), a distribution SECONDS:PROBABILITY,... "
        "(0:0.5,0.001:0.3,0.003:0.2) or uniform:LO:HI (every whole 1 ms tick from LO to "
        "HI, equally likely)")


def _cmd(args) -> int:
    from cosim.studies.timing_study import timing_study
    from cosim.studies.timings import parse_timing
    out = args.out or f"results/timing/{args.scenario}"
    timing = parse_timing(args.jitter, args.latency, args.drop, args.timing)
    if args.trace:  # with --jitter, --latency, --drop or --timing: refused by Timing
        timing["trace"] = args.trace
    weights = None if args.q is None and args.r is None else (args.q, args.r)
    s = options.written(timing_study, out, args.scenario, plant=args.plant,
                        servo=not args.no_servo, component=args.component, timing=timing,
                        runs=args.runs, seed=args.seed, jobs=args.jobs,
                        scheduler=args.scheduler, weights=weights,
                        progress=not args.no_progress, plot=not args.no_plots)
    print(f"{s['scenario']} on {s['plant']}, timing of {s['component']} {s['timing']}: "
          f"{s['ok']} of {s['runs']} runs ok")
    c = s["cost"]
    if c:
        print(f"cost J (q={s['weights']['q']:g}, r={s['weights']['r']:g}): mean "
              f"{c['mean']:.6g} +- {c['se'] or 0.0:.2g} (standard error), 5/50/95 % "
              f"{c['q05']:.4g} / {c['q50']:.4g} / {c['q95']:.4g}")
    if s["expected_cost"] is not None:
        line = f"expected cost (exact) {s['expected_cost']:.6g}"
        if s.get("expected_cost_in_se") is not None:
            line += f", the mean {s['expected_cost_in_se']:+.2f} standard errors from it"
        print(line)
    else:
        print(f"expected cost {s['expected_cost_note']}")
    st = s["settling_time_s"]
    if st:
        print(f"settling time: mean {st['mean']:.3f} s, 5/50/95 % {st['q05']:.3f} / "
              f"{st['q50']:.3f} / {st['q95']:.3f} s ({st['n']} runs settled)")
    print(f"wrote {out}/runs.csv, {out}/summary.json"
          + ("" if args.no_plots else f", {out}/timing.png"))
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``timing`` on an argparse subparsers object."""
    from cosim.studies.timings import PRESETS
    p = subparsers.add_parser(
        "timing", help="Monte Carlo runs of a scenario under a controller's jitter, "
        "latency and dropped samples; the exact expected cost of a linear loop",
        parents=[options.seed(), options.workers(), options.progress()],
        description="Run SCENARIO --runs times with seeds SEED, SEED+1, ..., each with "
        "its own draws of the timing of one sampled component (default the controller): "
        "a sample taken JITTER after its nominal tick, its outputs published LATENCY "
        "after that, lost with probability DROP (docs/semantics.md, 'Timing'). Reports "
        "each metric's mean, standard error and 5/50/95 % quantiles and the quadratic "
        "cost J = sum h (x'Qx + u'Ru) with the controller's design weights; where the "
        "loop is linear (linear-di, --no-servo, the LQR, the true state) also the exact "
        "expected cost (jump-linear analysis). Writes DIR/runs.csv, DIR/summary.json, "
        "DIR/timing.png.", epilog=SPEC + ". " + EPILOG)
    p.add_argument("scenario", metavar="SCENARIO", help="a closed-loop scenario")
    p.add_argument("--plant", default=None, metavar="NAME",
                   help="plant (default: the scenario's own)")
    p.add_argument("--no-servo", action="store_true",
                   help="the controller's angle straight to the plant (linear-di)")
    p.add_argument("--component", default=None, metavar="NAME",
                   help="the sampled component with the timing (default the controller; "
                        "camera, touch, reference)")
    p.add_argument("--jitter", default="0", metavar="SPEC",
                   help="when a sample is taken after its nominal tick (default 0)")
    p.add_argument("--latency", default="0", metavar="SPEC",
                   help="when its outputs are published after the sample (default 0; it "
                        "replaces a design's own output delay, rentsch-4.5's 70 ms)")
    p.add_argument("--drop", default="0", metavar="P",
                   help="probability that a sample is lost (default 0)")
    p.add_argument("--timing", default=None, metavar="PRESET[:SPREAD]",
                   help="a preset: " + "; ".join(f"{k}: {v[0]}" for k, v in PRESETS.items())
                        + " (SPREAD in s, default 0.02); --jitter, --latency and --drop "
                        "given apply over it")
    p.add_argument("--trace", default=None, metavar="FILE",
                   help="replay a measured timing instead: a CSV with the columns sample, "
                        "jitter_s, latency_s, dropped (a row a sample, from 0); every run "
                        "then has the same timing")
    p.add_argument("--runs", type=int, default=100, metavar="N",
                   help="Monte Carlo runs (default 100)")
    p.add_argument("--q", type=float, default=None,
                   help="the cost's weight on the squared position error (default the "
                        "controller's design: the LQR's q; 1 for other controllers)")
    p.add_argument("--r", type=float, default=None,
                   help="the cost's weight on the squared commands (default the LQR's r; "
                        "0 for other controllers)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default results/timing/SCENARIO)")
    p.add_argument("--no-plots", action="store_true", help="write no timing.png")
    p.set_defaults(func=_cmd)
    return p
