"""Former home of the FMU component, kept so that old imports keep working; it goes once
no module imports it (use :func:`cosim.fmi.fmu`, :mod:`cosim.plants.fmu_plants`)."""

from __future__ import annotations

import importlib

__all__ = ["FMUComponent", "make_fmu_plant", "is_fmu_plant", "parse_maps", "split_settings"]

_WHERE = {"make_fmu_plant": "cosim.plants.fmu_plants", "is_fmu_plant": "cosim.plants.fmu_plants",
          "fmu_factory": "cosim.plants.fmu_plants", "BUILT": "cosim.plants.fmu_plants",
          "PREFIXES": "cosim.plants.fmu_plants", "SIGNAL_UNITS": "cosim.plants.fmu_plants",
          "parse_maps": "cosim.fmi.naming", "split_settings": "cosim.fmi.naming",
          "FMUFile": "cosim.fmi.archive", "FMUComponent": "cosim.fmi.cosim_slave"}


def __getattr__(name):
    # resolved on use, not at import: this package does not depend on the plants above it
    if name not in _WHERE:
        raise AttributeError(name)
    attr = "CoSimulationFMU" if name == "FMUComponent" else name
    return getattr(importlib.import_module(_WHERE[name]), attr)
