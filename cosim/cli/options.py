"""What the commands share: the exit-status epilogue, the options several commands take
(as argparse parent parsers, declared once) and the parsing of their values."""

from __future__ import annotations

import argparse
import json

from cosim.core.errors import ConfigurationError, CosimError

__all__ = ["EPILOG", "REAL_TIME_HELP", "seed", "progress", "workers", "real_time", "loops",
           "settings", "mapping", "with_maps", "floats", "manipulations", "written",
           "pace_line"]

EPILOG = ("Exit status: 0 success, 1 a simulation that failed (NaN, failed step, ball off "
          "the plate; what was recorded is written), 2 bad input refused at set-up.")

REAL_TIME_HELP = ("pace the run to the wall clock at FACTOR times real time (default 1 "
                  "when given without a value); the loop sleeps between ticks, a late "
                  "tick is counted, never skipped (summary.json: real_time)")


def _parent() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(add_help=False)


# --- parent parsers: ``sub.add_parser(..., parents=[seed(), progress()])`` -------------
def seed() -> argparse.ArgumentParser:
    """``--seed N``."""
    p = _parent()
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    return p


def progress() -> argparse.ArgumentParser:
    """``--no-progress``."""
    p = _parent()
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def workers() -> argparse.ArgumentParser:
    """``--jobs N`` and ``--scheduler ADDRESS``: where a study's runs go."""
    p = _parent()
    p.add_argument("--jobs", type=int, default=0, help="parallel worker processes (default 0: "
                   "one a core; 1 runs in this process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the workers of this Dask scheduler (tcp://HOST:8786, or its "
                        "scheduler file) instead of --jobs local processes")
    return p


def loops() -> argparse.ArgumentParser:
    """``--loops METHOD``: algebraic loops solved instead of refused."""
    p = _parent()
    p.add_argument("--loops", choices=["fixed-point", "newton"], default=None,
                   help="solve an algebraic loop of components with feedthrough (an FMU "
                        "whose outputs depend on its inputs, closed by a controller) at "
                        "every tick, by fixed-point iteration or Newton's method, to 1e-12 "
                        "relative (summary.json: loops, the iterations); default: refuse "
                        "the loop, naming its connections")
    return p


def real_time() -> argparse.ArgumentParser:
    """``--real-time [FACTOR]``."""
    p = _parent()
    p.add_argument("--real-time", type=float, nargs="?", const=1.0, default=None,
                   metavar="FACTOR", help=REAL_TIME_HELP)
    return p


# --- values ------------------------------------------------------------------------
def settings(pairs: list[str] | None) -> dict[str, str]:
    """``--set KEY=VALUE`` flags -> a settings dict; each flag holds exactly one pair."""
    out = {}
    for p in pairs or []:
        key, sep, value = p.partition("=")
        if not sep or not key.strip() or "," in value and "=" in value:
            raise ConfigurationError("plant", f"--set {p!r}", variable=key or p,
                                     expected="one KEY=VALUE per --set flag")
        out[key.strip()] = value.strip()
    return out


def mapping(pairs: list[str] | None) -> dict[str, str] | None:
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


def with_maps(values: dict, args) -> dict:
    """``--map OURS=THEIRS`` pairs of an FMU plant, carried as settings ``map:OURS``."""
    if not getattr(args, "map", None):
        return values
    from cosim.fmi.naming import parse_maps
    from cosim.plants.fmu_plants import is_fmu_plant
    if not is_fmu_plant(args.plant):
        raise ConfigurationError(args.plant, "--map applies to FMU plants only",
                                 variable="--map", expected="--plant path/to/file.fmu, "
                                 "fmu:NAME, fmu3:NAME, fmu-me:NAME or fmu3-me:NAME")
    return {**values, **parse_maps(args.map)}


def floats(text: str, option: str, command: str) -> list[float]:
    """A comma-separated list of numbers, or refused naming ``option``."""
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ConfigurationError(command, f"{option} {text!r}", variable=option,
                                 expected="comma-separated numbers") from None


def manipulations(path: str | None):
    """``--manipulations FILE``: a JSON list of [tick, input, value], or a run's
    summary.json (its "manipulations")."""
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


def written(study, out_dir: str, *args, **kwargs):
    """``study(*args, **kwargs)``'s outcome, written into ``out_dir``; a run that failed
    has what it recorded written too (its error's ``outcome``) before the error goes on."""
    try:
        outcome = study(*args, **kwargs)
    except CosimError as exc:
        if getattr(exc, "outcome", None) is not None:
            exc.outcome.write(out_dir)
        raise
    outcome.write(out_dir)
    return outcome


def pace_line(rt: dict) -> str:
    """One line on a real-time run's pacing."""
    return (f"real time x{rt['factor']:g}: achieved x{rt['achieved_factor']:.3f}, "
            f"{rt['late_ticks']} late ticks (at most {rt['max_lateness_s'] * 1e3:.2f} ms)")
