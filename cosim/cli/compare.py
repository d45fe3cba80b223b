"""``python -m cosim compare-models``: the scenarios on several models, each measured
against the reference."""

from __future__ import annotations

import argparse

import cosim.cli.options as options
from cosim.cli.options import EPILOG
from cosim.core.coupling import COUPLINGS

__all__ = ["add_parser"]


def _cmd(args) -> int:
    from cosim.studies.compare import compare_models
    from cosim.studies.report import format_claims, format_table
    comparison = compare_models(args.scenario,
                                args.models.split(",") if args.models else None,
                                args.reference, jobs=args.jobs,
                                settings=options.settings(args.set), seed=args.seed,
                                progress=not args.no_progress,
                                mapping=options.mapping(args.map), tol=args.tol,
                                scheduler=args.scheduler, physical=not args.no_physical,
                                out_dir=args.out, coupling=args.coupling,
                                coupling_error=not args.no_coupling_error, loops=args.loops,
                                cache=not args.no_cache)
    for s in args.animate or ():
        comparison.animate(s, f"{args.out}/animation-{s}.gif")
    summary = comparison.summary()
    for name, block in summary["scenarios"].items():
        print(format_table(block, name))
        print()
    if summary["claims"]:
        print(format_claims(summary["claims"]))
        print()
    for verdict in summary["verdicts"].values():
        print(verdict)
    print(f"wall time {summary['wall_s']:.2f} s; wrote {args.out}/report.md, "
          f"{args.out}/summary.json and the plots")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``compare-models``."""
    c = subparsers.add_parser(
        "compare-models", help="run scenarios on several models and report their deviation "
        "from the reference", parents=[options.workers(), options.seed(), options.progress(),
                                       options.loops()],
        description="Run the built-in suite (the LQR loops, Rentsch's §4.1 open-loop "
        "experiments on the beam and on the plate, his camera loops and Ker's tests) or "
        "the given scenarios on each model. Per scenario and model: max_dev_m, the "
        "largest distance of the ball from the rolling reference's over the window in "
        "which the reference's ball rolls and both are on the plate (closed loop, or on "
        "the reference's recorded plate motion for the camera loops); whether that is "
        "resolved (at least twice the reference's own numerical error over the same "
        "window); and physical_max_dev_m, the distance from the physical ball, which may "
        "lift off and slide. Writes DIR/report.md, DIR/summary.json, DIR/summary.png, "
        "DIR/<scenario>.png and DIR/trajectories/<scenario>.csv.", epilog=EPILOG)
    c.add_argument("--scenario", default=None, action="append",
                   help="scenario to run (repeatable; default: the built-in suite); see "
                        "`python -m cosim scenarios`")
    c.add_argument("--models", default=None,
                   help="comma-separated plant names or FMU paths (default: each scenario's "
                        "own list, e.g. exudyn,full,reduced,linear,linear-di)")
    c.add_argument("--reference", default=None,
                   help="rolling reference model (default: exudyn when listed, else full; "
                        "exudyn-ker, else ker, in Ker's scenarios; beam for the beam "
                        "experiments); exudyn-contact makes the physical ball the reference")
    c.add_argument("--no-physical", action="store_true",
                   help="leave out the physical ball (unilateral contact) of the plate and "
                        "Ker scenarios")
    c.add_argument("--no-cache", action="store_true",
                   help="run everything again instead of reusing the runs a comparison made "
                        "before with the same code, scenario, settings, seed, FMU files and "
                        "coupling (the numbers are the same either way). The cache is "
                        "$COSIM_CACHE_DIR, else $XDG_CACHE_HOME/ballplate-cosim/runs "
                        "(~/.cache/ballplate-cosim/runs), about 90 MB for the default "
                        "suite; delete it to empty it")
    c.add_argument("--no-coupling-error", action="store_true",
                   help="do not measure the coupling's own error (coupling_uncertainty_m: "
                        "each scenario's loop on the reference's analytic twin at 1 ms and "
                        "2 ms), which enters 'resolved' beside the reference's own error")
    c.add_argument("--animate", action="append", metavar="SCENARIO",
                   help="write DIR/animation-SCENARIO.gif with every model's ball overlaid "
                        "(one scenario per flag)")
    c.add_argument("--tol", type=float, default=1e-3, metavar="M",
                   help="tolerance of the verdicts and the summary heat map (default 1e-3 m)")
    c.add_argument("--map", action="append", metavar="OURS=THEIRS",
                   help="for a model given as path/to/your.fmu: signal OURS is the FMU's "
                        "variable THEIRS, one pair per flag (names that match need none)")
    c.add_argument("--out", default="results/compare-models", metavar="DIR",
                   help="output folder (default: ./results/compare-models)")
    c.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="plant setting applied to every model, one per flag")
    c.add_argument("--coupling", choices=list(COUPLINGS), default=None,
                   help="every run's coupling (default feedthrough, as the scenarios are "
                        "designed; jacobi: libcosim's fixed-step algorithm)")
    c.set_defaults(func=_cmd)
    return c
