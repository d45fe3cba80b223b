"""``python -m cosim ssp run FILE`` and ``ssp export SCENARIO``: systems in and out as SSP.

Wire it into the main parser with ``add_parser(subparsers)``.
"""

from __future__ import annotations

import argparse

import cosim.cli.options as options
from cosim.core.coupling import COUPLINGS

__all__ = ["add_parser"]

EPILOG = ("Exit status: 0 success, 1 a simulation that failed (what was recorded is "
          "written), 2 an SSP refused before any step, naming the file and the element.")


def _cmd_run(args) -> int:
    from cosim.ssp import run_ssp
    s = options.written(run_ssp, args.out, args.file, stop_time=args.stop_time, h=args.h,
                        coupling=args.coupling, record_every=args.record_every,
                        settings=options.settings(args.set), isolate=args.isolate,
                        progress=not args.no_progress, real_time=args.real_time,
                        loops=args.loops)
    simulated = s["t_end_s"] - s["start_time_s"]
    print(f"{s['file']}: {len(s['components'])} FMUs, coupling {s['coupling']}, "
          f"h = {s['h_s']:g} s, {simulated:.3f} s simulated in {s['wall_s']:.2f} s; wrote "
          f"{args.out}/trajectory.csv, {args.out}/summary.json")
    for lp in s.get("loops", []):
        print(f"{lp['loop']}: solved at {lp['ticks']} ticks by {lp['method']}, at most "
              f"{lp['iterations_max']} iterations (mean {lp['iterations_mean']:.2f})")
    return 0


def _cmd_export(args) -> int:
    from cosim.studies.export import export_scenario
    path = export_scenario(args.scenario, args.out, plant=args.plant,
                           settings=options.settings(args.set), coupling=args.coupling)
    print(f"wrote {path}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``ssp`` command on an argparse subparsers object."""
    p = subparsers.add_parser(
        "ssp", help="run an SSP system, or export a scenario as one",
        description="Systems of FMUs as SSP 1.0 (an .ssp archive holding "
        "SystemStructure.ssd, the FMUs and .ssv parameter sets).", epilog=EPILOG)
    sub = p.add_subparsers(dest="ssp_command", required=True, metavar="ACTION")
    r = sub.add_parser(
        "run", help="run an .ssp archive or an .ssd file",
        parents=[options.progress(), options.real_time(), options.loops()],
        description="Run the system: components named as in the SSD (sub/comp in nested "
        "systems), connections with their transformations and unit conversions, "
        "parameters from inline bindings and .ssv files, the DefaultExperiment's start "
        "and stop, the OSP base step and step size hints. Writes DIR/trajectory.csv "
        "(time and every output as Component.connector) and DIR/summary.json (coupling, "
        "the FMUs' hashes, periods).", epilog=EPILOG)
    r.add_argument("file", metavar="FILE", help="an .ssp archive, an .ssd file or a folder "
                   "holding SystemStructure.ssd")
    r.add_argument("--stop-time", type=float, default=None, metavar="T",
                   help="end time in s (default: the DefaultExperiment's stopTime)")
    r.add_argument("--h", type=float, default=None, metavar="H",
                   help="base step in s (default: osp:FixedStepAlgorithm baseStepSize, "
                        "else 0.001)")
    r.add_argument("--coupling", choices=list(COUPLINGS), default=None,
                   help="jacobi: libcosim's fixed-step algorithm (every FMU steps on the "
                        "values of the step before; a value passes one step later per "
                        "FMU); feedthrough: this master's own (an FMU whose outputs depend "
                        "on its inputs passes them within the step); implicit: as "
                        "feedthrough, a loop through an FMU without feedthrough iterated "
                        "each step with state rollback until the input held over the step "
                        "equals the coupled output at its end; strong: the Model Exchange "
                        "FMUs integrated together as one ODE, their loops solved at every "
                        "evaluation. Default: the SSD's "
                        "own annotation, else jacobi for an SSD with the OSP algorithm "
                        "annotation, else feedthrough")
    r.add_argument("--record-every", type=int, default=1, metavar="N",
                   help="record every N-th base step (default 1)")
    r.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="a system's input or parameter connector by its path (root.u, or u "
                        "for the top-level system; sub.in) or COMPONENT.PARAMETER, one per "
                        "flag")
    r.add_argument("--isolate", action=argparse.BooleanOptionalAction, default=None,
                   help="run each FMU in a child process (default: yes, except the "
                        "project's own FMUs)")
    r.add_argument("--out", default="results/ssp", metavar="DIR",
                   help="output folder (default results/ssp)")
    r.set_defaults(func=_cmd_run)
    e = sub.add_parser(
        "export", help="write a scenario's closed loop as an .ssp archive",
        description="The scenario's system (plant, controller, servo, reference), every "
        "component an FMU, as an SSP: the FMUs inside, settings as .ssv bindings, "
        "periods as osp:StepSizeHint, the base step as osp:FixedStepAlgorithm, the "
        "coupling in an annotation of this project's.", epilog=EPILOG)
    e.add_argument("scenario", metavar="SCENARIO", help="a named scenario")
    e.add_argument("--plant", default=None, metavar="NAME",
                   help="the plant, an FMU one (default: the scenario's own)")
    e.add_argument("--coupling", choices=list(COUPLINGS), default="feedthrough",
                   help="the coupling written into the SSD (default feedthrough, the "
                        "semantics the scenario runs with here)")
    e.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="plant setting, one per flag")
    e.add_argument("--out", required=True, metavar="FILE.ssp", help="the archive to write")
    e.set_defaults(func=_cmd_export)
    return p
