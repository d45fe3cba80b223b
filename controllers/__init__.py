"""Controllers and their design (installed as ``cosim.controllers``)."""

from .design import AxisDesign, lqr_axis, plate_axis_plant
from .state_feedback import StateFeedback

__all__ = ["AxisDesign", "lqr_axis", "plate_axis_plant", "StateFeedback"]
