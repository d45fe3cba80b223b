"""Analytic plant models (installed as ``cosim.models``).

Each model only describes equations: names of inputs, states and outputs, an
initial state, the right-hand side ``rhs(x, w)`` and the outputs ``output(x, w)``.
Integration, input hold and time belong to the master's plant adapter
(:class:`cosim.plants.analytic.ModelPlant`).
"""

from .ball import BILLIARD_BALL, KER_BALL, RENTSCH_BALL, Ball
from .base import KINEMATIC_INPUTS, FORCE_INPUTS, PlantModel
from .rentsch_full import RentschFull
from .rentsch_reduced import RentschReduced
from .linear import RentschLinear, RentschDoubleIntegrator
from .beam import BeamNonlinear, BeamLinear
from .ker import KerCoupled, KerDecoupled, KerParams
from .ker_full import KerFull

__all__ = [
    "Ball", "RENTSCH_BALL", "BILLIARD_BALL", "KER_BALL", "PlantModel", "KINEMATIC_INPUTS", "FORCE_INPUTS",
    "RentschFull", "RentschReduced", "RentschLinear", "RentschDoubleIntegrator",
    "BeamNonlinear", "BeamLinear", "KerCoupled", "KerDecoupled", "KerParams", "KerFull",
]
