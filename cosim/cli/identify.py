"""``python -m cosim identify``: the plant gain -c g estimated from closed-loop data
(Rentsch §4.6)."""

from __future__ import annotations

import argparse

import cosim.cli.options as options
from cosim.cli.options import EPILOG

__all__ = ["add_parser"]


def _cmd(args) -> int:
    from cosim.studies.identify import identify
    s = options.written(identify, args.out, args.scenario, args.plant, args.axis,
                        seed=args.seed, servo=not args.no_servo)
    print(f"{s['scenario']} on {s['plant']}, {s['axis']} axis: gain {s['gain']:.4f} "
          f"(std {s['gain_std']:.4f}) against -c g = {s['theory']:.4f} (theory): "
          f"{s['rel_error'] * 100:+.2f} %")
    print(f"paper: {s['paper']}")
    print(f"wrote {args.out}/summary.json, {args.out}/identify.png")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``identify``."""
    ident = subparsers.add_parser(
        "identify", help="estimate the plant gain -c g from closed-loop data (Rentsch §4.6)",
        parents=[options.seed()],
        description="Run a robot scenario and estimate the gain of the double integrator "
        "from the plate command and the ball position at the sample instants by the "
        "filtered regression of Rentsch eq 4.35. Writes DIR/summary.json and "
        "DIR/identify.png.", epilog=EPILOG)
    ident.add_argument("--scenario", default="rentsch-circle",
                       help="robot scenario giving the data (default rentsch-circle)")
    ident.add_argument("--plant", default=None, help="plant (default: the scenario's own)")
    ident.add_argument("--axis", default="v", choices=("u", "v"),
                       help="axis: v (input alpha, gain -c g) or u (input beta, +c g)")
    ident.add_argument("--no-servo", action="store_true",
                       help="ideal actuator (linear-di only)")
    ident.add_argument("--out", default="results/identify", metavar="DIR",
                       help="output folder (default ./results/identify)")
    ident.set_defaults(func=_cmd)
    return ident
