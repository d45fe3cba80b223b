"""Analytic plant models (installed as ``cosim.models``).

Each model only describes equations: names of inputs, states and outputs, an
initial state, the right-hand side ``rhs(x, w)`` and the outputs ``output(x, w)``.
Integration, input hold and time belong to the master's plant adapter
(:class:`cosim.component.ModelPlant`).
"""

from .ball import Ball
from .base import KINEMATIC_INPUTS, FORCE_INPUTS, PlantModel
from .rentsch_full import RentschFull
from .rentsch_reduced import RentschReduced
from .linear import RentschLinear, RentschDoubleIntegrator
from .beam import BeamNonlinear, BeamLinear
from .ker import KerCoupled, KerDecoupled, KerParams
from .ker_full import KerFull

__all__ = [
    "Ball", "PlantModel", "KINEMATIC_INPUTS", "FORCE_INPUTS",
    "RentschFull", "RentschReduced", "RentschLinear", "RentschDoubleIntegrator",
    "BeamNonlinear", "BeamLinear", "KerCoupled", "KerDecoupled", "KerParams", "KerFull",
]
