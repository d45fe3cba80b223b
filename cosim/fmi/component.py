"""Former home of the FMU component, kept only so that the modules that still import from
here keep working (cosim.studies.compare, cosim.cli.commands, tests/test_compare.py,
benchmarks/performance/run.py); remove it when they import from the new places:
:mod:`cosim.plants.fmu_plants` and :mod:`cosim.fmi.naming`."""

from __future__ import annotations

import importlib

__all__ = ["make_fmu_plant", "is_fmu_plant", "parse_maps"]

_WHERE = {"make_fmu_plant": "cosim.plants.fmu_plants", "is_fmu_plant": "cosim.plants.fmu_plants",
          "parse_maps": "cosim.fmi.naming"}


def __getattr__(name):
    # resolved on use, not at import: this package does not depend on the plants above it
    if name not in _WHERE:
        raise AttributeError(name)
    return getattr(importlib.import_module(_WHERE[name]), name)
