"""``python -m cosim fmu build|list``: the project's own FMUs, built from models/fmu."""

from __future__ import annotations

import argparse
import json

from cosim.cli.options import EPILOG

__all__ = ["add_parser"]


def _build(args) -> int:
    from cosim.models.fmu.build import build_all
    for f in build_all(args.out, force=args.force):
        print(f.path)
    return 0


def _list(args) -> int:
    from cosim.models.fmu.build import build_all
    fmus = build_all(args.out)
    if args.json:
        print(json.dumps([f.as_dict() for f in fmus], indent=2))
    else:
        for f in fmus:
            print(f"{f.name:<9} FMI {f.fmi_version}  {', '.join(f.kinds):<28} {f.path}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``fmu`` with its actions ``build`` and ``list``."""
    fm = subparsers.add_parser(
        "fmu", help="build or list the plants' FMUs",
        description="The lightweight plants (reduced, linear, ker) as FMUs (FMI 2.0 and "
        "3.0, Co-Simulation and Model Exchange) and the seeds' discrete blocks (servo, "
        "state_feedback, ref_step, ref_sine, ref_circle; Co-Simulation), compiled from "
        "models/fmu with the system C compiler; cached and rebuilt when a source changes.",
        epilog=EPILOG)
    fsub = fm.add_subparsers(dest="fmu_command", required=True, metavar="ACTION")
    fb = fsub.add_parser("build", help="build the FMUs and print their paths")
    fb.add_argument("--out", metavar="DIR", help="output folder (default: the build cache, "
                    "build/fmu of the checkout or $COSIM_FMU_DIR)")
    fb.add_argument("--force", action="store_true", help="rebuild even if up to date")
    fb.set_defaults(func=_build)
    fli = fsub.add_parser("list", help="list the FMUs (building them if needed)")
    fli.add_argument("--json", action="store_true", help="print a JSON list of "
                     "{name, path, fmi_version, kinds}")
    fli.add_argument("--out", metavar="DIR", help="the folder they are built in")
    fli.set_defaults(func=_list)
    return fm
