"""Co-simulation of the ball on a tilting plate, as a library.

A :class:`Master` steps components on an integer tick grid (1 ms by default) with
zero-order hold, whole-tick delays and seeded noise on the connections; what a run
records comes back as a :class:`Result`. Plants come from :func:`plant` (Rentsch's model
hierarchy, Ker's force-driven plant, the Exudyn multibody reference, the FMUs built from
``models/fmu``) or :func:`fmu` (any FMI 2.0/3.0 FMU, in any role); a controller, a
reference or a sensor of your own is a :class:`FunctionBlock`. The papers' experiments
run with :func:`run_scenario`, and :func:`compare_models` measures models against the
reference.

Examples
--------
>>> import cosim
>>> m = cosim.Master(h=0.001)
>>> p = m.add(cosim.plant("full", {"u0": 0.05}))
>>> ctrl = m.add(cosim.FunctionBlock("ctrl", lambda t, x: {"beta_cmd": -0.5 * x["u"],
...                                  "alpha_cmd": 0.0}, ["u"], ["alpha_cmd", "beta_cmd"]),
...              period=0.01)
>>> servo = m.add(cosim.PlateServo())
>>> _ = m.connect("plant.u", "ctrl.u")
>>> for c in ("alpha_cmd", "beta_cmd"):
...     _ = m.connect(f"ctrl.{c}", f"servo.{c}")
>>> for s in p.inputs:
...     _ = m.connect(f"servo.{s}", f"plant.{s}")
>>> r = m.run(1.0, record=["plant.u", "servo.beta"])
>>> r.signals
['plant.u', 'servo.beta']

Heavy parts load on first use: ``import cosim`` imports neither Exudyn nor
python-control nor matplotlib.
"""

from __future__ import annotations

import importlib

from cosim.blocks.sensors import Sampler, camera, touch_panel
from cosim.blocks.servo import PlateServo, ServoParams
from cosim.blocks.sources import Constant, FunctionBlock, Signal
from cosim.core.component import Component
from cosim.core.coupling import Coupling, Feedthrough, Jacobi
from cosim.core.connection import GaussianNoise, Modifier, Quantize, Saturate
from cosim.core.errors import ConfigurationError, CosimError, SimulationError, SimulationFailed
from cosim.models.plate import BallOffPlate
from cosim.core.master import Master
from cosim.core.result import Result
from cosim.core.timing import Timing

__version__ = "0.2.0"

# name -> module that defines it, imported on first access (PEP 562)
_LAZY = {
    "plant": "cosim.plants.registry",
    "PLANTS": ("cosim.plants.registry", "REGISTRY"),
    "fmu": "cosim.fmi",
    "load_ssp": "cosim.ssp",
    "run_ssp": "cosim.ssp",
    "to_ssp": "cosim.ssp",
    "run_scenario": "cosim.studies.run",
    "SCENARIOS": "cosim.studies.scenarios",
    "compare_models": "cosim.studies.compare",
    "Comparison": "cosim.studies.compare",
    "sweep": "cosim.studies.sweep",
    "SweepResult": "cosim.studies.sweep",
    "timing_study": "cosim.studies.timing_study",
    "controllers": None,
    "models": None,
}

__all__ = [
    # core
    "Master", "Result", "Timing", "Component", "Coupling", "Feedthrough", "Jacobi", "Modifier", "GaussianNoise", "Quantize", "Saturate",
    "CosimError", "ConfigurationError", "SimulationError", "SimulationFailed",
    "BallOffPlate",
    # blocks
    "FunctionBlock", "Signal", "Constant", "PlateServo", "ServoParams", "Sampler",
    "camera", "touch_panel",
    # plants and FMUs
    "plant", "PLANTS", "fmu", "load_ssp", "run_ssp", "to_ssp",
    # studies
    "run_scenario", "SCENARIOS", "compare_models", "Comparison", "sweep", "SweepResult",
    "timing_study",
    # subpackages
    "controllers", "models",
]


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module 'cosim' has no attribute {name!r}")
    where = _LAZY[name]
    if where is None:
        value = importlib.import_module(f"cosim.{name}")
    elif isinstance(where, tuple):
        value = getattr(importlib.import_module(where[0]), where[1])
    else:
        value = getattr(importlib.import_module(where), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
