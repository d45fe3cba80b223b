"""``python -m cosim scenarios`` and ``python -m cosim plants``: what there is, one line
each."""

from __future__ import annotations

import argparse

__all__ = ["add_parsers"]


def _scenarios(args) -> int:
    from cosim.studies.scenarios import SCENARIOS
    for s in SCENARIOS.values():
        print(f"{s.name:<18} [{s.default_plant}] {s.description}")
    return 0


def _plants(args) -> int:
    from cosim.plants.registry import REGISTRY
    for e in REGISTRY.values():
        print(f"{e.name:<14} [{e.input_kind}] {e.description}")
    return 0


def add_parsers(subparsers) -> list[argparse.ArgumentParser]:
    """Register ``scenarios`` and ``plants``."""
    sc = subparsers.add_parser("scenarios", help="list the named scenarios",
                               description="List the named scenarios, one line each.")
    sc.set_defaults(func=_scenarios)
    pl = subparsers.add_parser("plants", help="list the plant names",
                               description="List the plants.")
    pl.set_defaults(func=_plants)
    return [sc, pl]
