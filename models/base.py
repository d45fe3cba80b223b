"""The description every analytic plant model gives.

A model is a set of equations dx/dt = rhs(x, w) with inputs w, states x and
outputs y = output(x, w). Kinematically driven plate models take the plate angles
and their first and second derivatives; force-driven ones take actuator forces.
"""

from __future__ import annotations

import math

from cosim.core.errors import ConfigurationError

__all__ = ["PlantModel", "KINEMATIC_INPUTS", "BEAM_INPUTS", "FORCE_INPUTS",
           "finite"]

KINEMATIC_INPUTS = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")
BEAM_INPUTS = ("alpha", "alpha_dot", "alpha_ddot")
FORCE_INPUTS = ("F1", "F2")


class PlantModel:
    """Base of the analytic models; subclasses fill in the class attributes and methods.

    Attributes
    ----------
    name: registry name of the model (``full``, ``reduced``, ...).
    inputs, states, outputs: variable names, in the order of the vectors.
    input_kind: ``"kinematic"`` (angles with derivatives; the adapter extrapolates
        them within a step by their Taylor polynomial) or ``"force"`` (held).
    position: names of the two outputs that are the ball position on the plate.
    half_sizes: plate half-sizes (m) along the two position outputs, or None
        for an unbounded plate.
    needs_angle_derivatives: whether rhs uses the angle rates and accelerations.
    """

    name = "model"
    inputs: tuple[str, ...] = KINEMATIC_INPUTS
    states: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    input_kind = "kinematic"
    position: tuple[str, ...] = ("u", "v")
    half_sizes: tuple[float, float] | None = None
    #: False for models whose equations use the angles only (an ideal actuator may
    #: then feed them a zero-order-held angle)
    needs_angle_derivatives = True

    def initial_state(self, ic: dict, w0) -> list[float]:
        raise NotImplementedError

    def rhs(self, x, w) -> list[float]:
        raise NotImplementedError

    def output(self, x, w) -> list[float]:
        raise NotImplementedError

    # Helpers shared by the models -------------------------------------------------
    @staticmethod
    def _ic(ic: dict, allowed: tuple[str, ...], model: str) -> dict:
        unknown = sorted(set(ic) - set(allowed))
        if unknown:
            raise ConfigurationError(model, f"unknown initial condition '{unknown[0]}'",
                                     variable=unknown[0],
                                     expected="one of: " + ", ".join(allowed))
        return {k: float(ic.get(k, 0.0)) for k in allowed}


def finite(values) -> bool:
    return all(math.isfinite(v) for v in values)
