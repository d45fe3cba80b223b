"""Command line: ``python -m cosim COMMAND ...`` (see ``--help`` of each command).

One module per command, each registering itself with ``add_parser(subparsers)``; the
options several commands share are parent parsers of :mod:`cosim.cli.options`.
"""

from __future__ import annotations

import argparse
import sys

import cosim.cli.compare as compare
import cosim.cli.design as design
import cosim.cli.fmu as fmu
import cosim.cli.identify as identify
import cosim.cli.listing as listing
import cosim.cli.run as run
import cosim.cli.simulate as simulate
import cosim.cli.ssp as ssp
import cosim.cli.sweep as sweep
import cosim.cli.timing as timing
import cosim.cli.validity as validity
from cosim.cli.options import EPILOG
from cosim.core.errors import CosimError

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command."""
    from cosim.plants.registry import REGISTRY
    from cosim.studies.scenarios import SCENARIOS
    p = argparse.ArgumentParser(
        prog="python -m cosim",
        description="Co-simulation of the ball on a tilting plate: analytic, FMU and "
                    "multibody plants stepped at a 1 ms base step against discrete "
                    "controllers.", epilog=EPILOG)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    design.add_parser(sub)
    sweep.add_parser(sub)
    timing.add_parser(sub)
    ssp.add_parser(sub)
    simulate.add_parser(sub, REGISTRY)
    compare.add_parser(sub)
    run.add_parser(sub, SCENARIOS)
    validity.add_parser(sub)
    identify.add_parser(sub)
    listing.add_parsers(sub)
    fmu.add_parser(sub)
    return p


def main(argv=None) -> int:
    """Run one command; the exit status (0 done, 1 a failed simulation, 2 bad input)."""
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
