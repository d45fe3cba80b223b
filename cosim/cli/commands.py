"""Command line: ``python -m cosim COMMAND ...`` (see ``--help`` of each command)."""

from __future__ import annotations

import argparse
import sys
import warnings

from cosim.core.errors import ConfigurationError, CosimError

EPILOG = ("Exit status: 0 success, 1 a simulation that failed (NaN, failed step, ball off "
          "the plate; what was recorded is written), 2 bad input refused at set-up.")


def _cmd_simulate(args) -> int:
    from cosim.studies.simulate import simulate
    from cosim.plants.fmu_plants import isolation_settings
    settings = {**_with_maps(_settings(args.set), args),
                **isolation_settings(args.isolate, args.step_timeout)}
    summary = simulate(args.plant, args.input, args.stop_time, args.out, settings, h=args.h,
                       seed=args.seed, record_every=args.record_every,
                       real_time=args.real_time, start_time=args.start_time)
    if summary["status"] == "ended":  # the FMU's own end of the run, said once
        print(summary["end_message"])
    if summary.get("real_time"):
        print(_pace_line(summary["real_time"]))
    print(f"{args.plant}: {summary['t_end_s']:.3f} s simulated in {summary['wall_s']:.2f} s "
          f"({summary['real_time_factor']:.1f}x real time); wrote {args.out}/trajectory.csv, "
          f"{args.out}/summary.json")
    return 0


def _cmd_compare(args) -> int:
    from cosim.studies.compare import compare_models
    from cosim.studies.report import format_claims, format_table
    comparison = compare_models(args.scenario,
                                args.models.split(",") if args.models else None,
                                args.reference, jobs=args.jobs, settings=_settings(args.set),
                                seed=args.seed, progress=not args.no_progress,
                                mapping=_mapping(args.map), tol=args.tol,
                                scheduler=args.scheduler, physical=not args.no_physical,
                                out_dir=args.out, coupling=args.coupling)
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


def _cmd_scenarios(args) -> int:
    from cosim.studies.scenarios import SCENARIOS
    for s in SCENARIOS.values():
        print(f"{s.name:<18} [{s.default_plant}] {s.description}")
    return 0


def _manipulations(path: str | None):
    """``--manipulations FILE``: a JSON list of [tick, input, value], or a run's
    summary.json (its "manipulations")."""
    import json
    if path is None:
        return None
    try:
        with open(path) as fh:
            data = json.load(fh)
    except (OSError, ValueError) as exc:
        raise ConfigurationError("run", f"--manipulations {path}: {exc}",
                                 variable="--manipulations",
                                 expected="a JSON list of [tick, input, value] or a "
                                 "summary.json") from None
    return data.get("manipulations", []) if isinstance(data, dict) else data


def _cmd_run(args) -> int:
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
        s = run_named(args.name, args.out, plant=args.plant, seed=args.seed,
                      animate=args.animate, servo=not args.no_servo,
                      settings=_settings(args.set), coupling=args.coupling,
                      real_time=args.real_time, stop_time=args.stop_time,
                      manipulations=_manipulations(args.manipulations), live=live)
    if s["status"] == "stopped":
        print(f"stopped at t = {s.get('status_at_s', 0.0) or 0.0:.3f} s")
    keys = ("settling_time_s", "max_error_after_2s_m", "rms_error_m", "max_abs_angle_rad",
            "saturated", "amplitude_ratio")
    print(f"{s['scenario']} on {s['plant']}: " + ", ".join(
        f"{k}={s[k]:.4g}" if isinstance(s[k], float) else f"{k}={s[k]}" for k in keys if k in s))
    print(f"paper: {s['paper_claim']}")
    if s.get("real_time"):
        print(_pace_line(s["real_time"]))
    print(f"wrote {args.out}/trajectory.csv, {args.out}/summary.json, {args.out}/run.png"
          + (f", {args.out}/animation.gif" if args.animate else ""))
    return 0


def _pace_line(rt: dict) -> str:
    return (f"real time x{rt['factor']:g}: achieved x{rt['achieved_factor']:.3f}, "
            f"{rt['late_ticks']} late ticks (at most {rt['max_lateness_s'] * 1e3:.2f} ms)")


REAL_TIME_HELP = ("pace the run to the wall clock at FACTOR times real time (default 1 "
                  "when given without a value); the loop sleeps between ticks, a late "
                  "tick is counted, never skipped (summary.json: real_time)")


def _floats(text: str, option: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ConfigurationError("validity-map", f"{option} {text!r}", variable=option,
                                 expected="comma-separated numbers") from None


def _cmd_validity(args) -> int:
    import math
    from cosim.studies.validity import validity_map
    s = validity_map([math.radians(a) for a in _floats(args.amplitudes_deg, "--amplitudes-deg")],
                     _floats(args.frequencies, "--frequencies"),
                     _floats(args.distances, "--distances"), args.models.split(","),
                     args.reference, args.horizon, args.tol, args.out, args.jobs,
                     _settings(args.set), progress=not args.no_progress,
                     scheduler=args.scheduler)
    for m, frac in s["fraction_within_tol"].items():
        print(f"{m:<10} within {args.tol * 1e3:g} mm of {args.reference} over {args.horizon:g} s "
              f"at {frac * 100:.0f}% of {s['points']} grid points")
    print(f"wall time {s['wall_s']:.1f} s ({s['runs']} runs, {s['jobs']} job(s)); wrote "
          f"{args.out}/validity.csv, {args.out}/summary.json and the heat maps")
    return 0


def _cmd_identify(args) -> int:
    from cosim.studies.identify import identify
    s = identify(args.scenario, args.plant, args.axis, args.out, seed=args.seed,
                 servo=not args.no_servo)
    print(f"{s['scenario']} on {s['plant']}, {s['axis']} axis: gain {s['gain']:.4f} "
          f"(std {s['gain_std']:.4f}) against -c g = {s['theory']:.4f} (theory): "
          f"{s['rel_error'] * 100:+.2f} %")
    print(f"paper: {s['paper']}")
    print(f"wrote {args.out}/summary.json, {args.out}/identify.png")
    return 0


def _cmd_plants(args) -> int:
    from cosim.plants.registry import REGISTRY
    for e in REGISTRY.values():
        print(f"{e.name:<14} [{e.input_kind}] {e.description}")
    return 0


def _settings(pairs: list[str] | None) -> dict[str, str]:
    """``--set KEY=VALUE`` flags -> a settings dict; each flag holds exactly one pair."""
    out = {}
    for p in pairs or []:
        key, sep, value = p.partition("=")
        if not sep or not key.strip() or "," in value and "=" in value:
            raise ConfigurationError("plant", f"--set {p!r}", variable=key or p,
                                     expected="one KEY=VALUE per --set flag")
        out[key.strip()] = value.strip()
    return out


def _mapping(pairs: list[str] | None) -> dict[str, str] | None:
    """``--map OURS=THEIRS`` flags -> ``{ours: theirs}`` (None without flags)."""
    if not pairs:
        return None
    out = {}
    for p in pairs:
        ours, sep, theirs = p.partition("=")
        ours, theirs = ours.strip(), theirs.strip()
        if not sep or not ours or not theirs or "=" in theirs:
            raise ConfigurationError("plant", f"--map {p!r}", variable=p,
                                     expected="one OURS=THEIRS per --map flag")
        if ours in out:
            raise ConfigurationError("plant", f"--map {p!r}: '{ours}' is mapped twice",
                                     variable=ours, expected="one --map per signal")
        out[ours] = theirs
    return out


def _with_maps(settings: dict, args) -> dict:
    """``--map OURS=THEIRS`` pairs of an FMU plant, carried as settings ``map:OURS``."""
    if not getattr(args, "map", None):
        return settings
    from cosim.fmi.naming import parse_maps
    from cosim.plants.fmu_plants import is_fmu_plant
    if not is_fmu_plant(args.plant):
        raise ConfigurationError(args.plant, "--map applies to FMU plants only",
                                 variable="--map", expected="--plant path/to/file.fmu, "
                                 "fmu:NAME, fmu3:NAME, fmu-me:NAME or fmu3-me:NAME")
    return {**settings, **parse_maps(args.map)}


def _cmd_fmu_build(args) -> int:
    from cosim.fmi.build import build_all
    for f in build_all(args.out, force=args.force):
        print(f.path)
    return 0


def _cmd_fmu_list(args) -> int:
    import json
    from cosim.fmi.build import build_all
    fmus = build_all(args.out)
    if args.json:
        print(json.dumps([f.as_dict() for f in fmus], indent=2))
    else:
        for f in fmus:
            print(f"{f.name:<9} FMI {f.fmi_version}  {', '.join(f.kinds):<28} {f.path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from cosim.plants.registry import REGISTRY
    from cosim.studies.scenarios import SCENARIOS
    p = argparse.ArgumentParser(
        prog="python -m cosim",
        description="Co-simulation of the ball on a tilting plate: analytic, FMU and "
                    "multibody plants stepped at a 1 ms base step against discrete "
                    "controllers.", epilog=EPILOG)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    from cosim.cli.design import add_parser as add_design_parser
    add_design_parser(sub)
    from cosim.cli.sweep import add_parser as add_sweep_parser
    add_sweep_parser(sub)
    from cosim.cli.ssp import add_parser as add_ssp_parser
    add_ssp_parser(sub)

    s = sub.add_parser("simulate", help="replay an input file open loop through one plant",
                       description="Replay FILE.csv (time and alpha/beta [+ derivatives] in "
                       "rad, or F1/F2 in N) straight into a plant, no servo. Writes "
                       "DIR/trajectory.csv every 1 ms and DIR/summary.json.", epilog=EPILOG)
    s.add_argument("--plant", required=True, metavar="NAME",
                   help="plant name: " + ", ".join(REGISTRY))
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
    s.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    s.add_argument("--map", action="append", metavar="OURS=THEIRS",
                   help="FMU plants: signal OURS is the FMU's variable THEIRS, one pair per "
                        "flag (names that match need none), e.g. --map alpha=phi")
    s.add_argument("--isolate", action=argparse.BooleanOptionalAction, default=None,
                   help="FMU plants: run the FMU in a child process, so that its crash or "
                        "hang fails the run (default: a user's FMU isolated, ours not)")
    s.add_argument("--step-timeout", type=float, default=None, metavar="S",
                   help="isolated FMU plants: seconds of wall time per step (default 10)")
    s.add_argument("--real-time", type=float, nargs="?", const=1.0, default=None,
                   metavar="FACTOR", help=REAL_TIME_HELP)
    s.set_defaults(func=_cmd_simulate)

    c = sub.add_parser("compare-models", help="run scenarios on several models and report "
                       "their deviation from the reference",
                       description="Run the built-in suite (the LQR loops, Rentsch's "
                       "§4.1 open-loop experiments on the beam and on the plate, his camera "
                       "loops and Ker's tests) or the given scenarios on each model. Per "
                       "scenario and model: max_dev_m, the largest distance of the ball from "
                       "the rolling reference's over the window in which the reference's "
                       "ball rolls and both are on the plate (closed loop, or on the "
                       "reference's recorded plate motion for the camera loops); whether "
                       "that is resolved (at least twice the reference's own numerical "
                       "error over the same window); and physical_max_dev_m, the distance "
                       "from the physical ball, which may lift off and slide. Writes "
                       "DIR/report.md, DIR/summary.json, DIR/summary.png, DIR/<scenario>.png "
                       "and DIR/trajectories/<scenario>.csv.",
                       epilog=EPILOG)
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
    c.add_argument("--jobs", type=int, default=0, help="parallel worker processes (default 0: "
                   "one a core; 1 runs in this process)")
    c.add_argument("--no-physical", action="store_true",
                   help="leave out the physical ball (unilateral contact) of the plate and "
                        "Ker scenarios")
    c.add_argument("--animate", action="append", metavar="SCENARIO",
                   help="write DIR/animation-SCENARIO.gif with every model's ball overlaid "
                        "(one scenario per flag)")
    c.add_argument("--tol", type=float, default=1e-3, metavar="M",
                   help="tolerance of the verdicts and the summary heat map (default 1e-3 m)")
    c.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the workers of this Dask scheduler (tcp://HOST:8786, or its "
                        "scheduler file) instead of --jobs local processes")
    c.add_argument("--map", action="append", metavar="OURS=THEIRS",
                   help="for a model given as path/to/your.fmu: signal OURS is the FMU's "
                        "variable THEIRS, one pair per flag (names that match need none)")
    c.add_argument("--out", default="results/compare-models", metavar="DIR",
                   help="output folder (default: ./results/compare-models)")
    c.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="plant setting applied to every model, one per flag")
    c.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    c.add_argument("--no-progress", action="store_true", help="no progress bar")
    c.add_argument("--coupling", choices=("feedthrough", "jacobi"), default=None,
                   help="every run's coupling (default feedthrough, as the scenarios are "
                        "designed; jacobi: libcosim's fixed-step algorithm)")
    c.set_defaults(func=_cmd_compare)

    sc = sub.add_parser("scenarios", help="list the named scenarios",
                        description="List the named scenarios, one line each.")
    sc.set_defaults(func=_cmd_scenarios)

    r = sub.add_parser("run", help="run one named scenario",
                       description="Run a named scenario and report its figures of merit next "
                       "to the paper's claim. Writes DIR/trajectory.csv, DIR/summary.json and "
                       "DIR/run.png.", epilog=EPILOG)
    r.add_argument("name", metavar="NAME", help="scenario: " + ", ".join(SCENARIOS))
    r.add_argument("--plant", default=None, metavar="NAME",
                   help="plant (default: the scenario's own)")
    r.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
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
    r.add_argument("--coupling", choices=("feedthrough", "jacobi"), default=None,
                   help="feedthrough (default): reference, sensor, controller and servo "
                        "pass their values on within the tick (docs/semantics.md); jacobi: "
                        "libcosim's fixed-step algorithm, each component on the values of "
                        "the tick before (one step more per component in the loop)")
    r.add_argument("--real-time", type=float, nargs="?", const=1.0, default=None,
                   metavar="FACTOR", help=REAL_TIME_HELP)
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
    r.set_defaults(func=_cmd_run)

    v = sub.add_parser("validity-map", help="deviation of the simpler models over a grid of "
                       "tilt amplitude, frequency and ball distance",
                       description="Open loop: beta = A sin(2 pi f t), ball at rest at u(0) = "
                       "distance. For every grid point, the largest distance of each model's "
                       "ball position from the reference over the horizon. Writes "
                       "DIR/validity.csv, DIR/summary.json and a heat map per model with the "
                       "tolerance contour.", epilog=EPILOG)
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
    v.add_argument("--jobs", type=int, default=0, help="parallel worker processes (default 0: "
                   "one a core; 1 runs in this process)")
    v.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the workers of this Dask scheduler (tcp://HOST:8786, or its "
                        "scheduler file) instead of --jobs local processes")
    v.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="plant setting for every model, one per flag (default ball: hollow, "
                        "10 g, 20 mm)")
    v.add_argument("--out", default="results/validity-map", metavar="DIR",
                   help="output folder (default ./results/validity-map)")
    v.add_argument("--no-progress", action="store_true", help="no progress bar")
    v.set_defaults(func=_cmd_validity)

    ident = sub.add_parser("identify", help="estimate the plant gain -c g from closed-loop "
                           "data (Rentsch §4.6)",
                           description="Run a robot scenario and estimate the gain of the "
                           "double integrator from the plate command and the ball position "
                           "at the sample instants by the filtered regression of Rentsch eq "
                           "4.35. Writes DIR/summary.json and DIR/identify.png.",
                           epilog=EPILOG)
    ident.add_argument("--scenario", default="rentsch-circle",
                       help="robot scenario giving the data (default rentsch-circle)")
    ident.add_argument("--plant", default=None, help="plant (default: the scenario's own)")
    ident.add_argument("--axis", default="v", choices=("u", "v"),
                       help="axis: v (input alpha, gain -c g) or u (input beta, +c g)")
    ident.add_argument("--no-servo", action="store_true",
                       help="ideal actuator (linear-di only)")
    ident.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    ident.add_argument("--out", default="results/identify", metavar="DIR",
                       help="output folder (default ./results/identify)")
    ident.set_defaults(func=_cmd_identify)

    pl = sub.add_parser("plants", help="list the plant names", description="List the plants.")
    pl.set_defaults(func=_cmd_plants)

    fm = sub.add_parser("fmu", help="build or list the plants' FMUs",
                        description="The lightweight plants (reduced, linear, ker) as FMUs "
                        "(FMI 2.0 and 3.0, Co-Simulation and Model Exchange) and the seeds' "
                        "discrete blocks (servo, state_feedback, ref_step, ref_sine, "
                        "ref_circle; Co-Simulation), compiled from models/fmu with the "
                        "system C compiler; cached and rebuilt when a source changes.",
                        epilog=EPILOG)
    fsub = fm.add_subparsers(dest="fmu_command", required=True, metavar="ACTION")
    fb = fsub.add_parser("build", help="build the FMUs and print their paths")
    fb.add_argument("--out", metavar="DIR", help="output folder (default: the build cache, "
                    "build/fmu of the checkout or $COSIM_FMU_DIR)")
    fb.add_argument("--force", action="store_true", help="rebuild even if up to date")
    fb.set_defaults(func=_cmd_fmu_build)
    fli = fsub.add_parser("list", help="list the FMUs (building them if needed)")
    fli.add_argument("--json", action="store_true", help="print a JSON list of "
                     "{name, path, fmi_version, kinds}")
    fli.add_argument("--out", metavar="DIR", help="the folder they are built in")
    fli.set_defaults(func=_cmd_fmu_list)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except CosimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:  # outside a run (between the runs of a study)
        print("error: interrupted by the user", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
