"""Controllers and their design (installed as ``cosim.controllers``)."""

from .design import AxisDesign, lqr_axis, plate_axis_plant
from .state_feedback import StateFeedback
from .design import (DesignError, bandwidth, bessel_axis, closed_loop, gain_at, itae_axis,
                     place_axis, prefilter, rise_time_axis, rise_time_natural_frequency)
from .discrete import (Rentsch44Controller, Rentsch44Design, Rentsch45Controller,
                       Rentsch45Design, delayed_zoh_plant, design_rentsch_44,
                       design_rentsch_45, zoh_plant)
from .backstepping import (CircleReference, KerAxisConstants, KerBackstepping, SetPoint)

__all__ = ["AxisDesign", "lqr_axis", "plate_axis_plant", "StateFeedback"]
__all__ += ["DesignError", "bandwidth", "bessel_axis", "closed_loop", "gain_at", "itae_axis",
            "place_axis", "prefilter", "rise_time_axis", "rise_time_natural_frequency",
            "Rentsch44Controller", "Rentsch44Design", "Rentsch45Controller",
            "Rentsch45Design", "delayed_zoh_plant", "design_rentsch_44", "design_rentsch_45",
            "zoh_plant", "CircleReference", "KerAxisConstants", "KerBackstepping", "SetPoint"]
