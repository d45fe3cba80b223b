"""The seeds' controllers by kind, as scenarios name them (``{"kind": "lqr", ...}``).

A maker is registered for each kind (:func:`register_controller`):
``maker(spec, start) -> factory``, with ``spec`` the scenario's controller dict and
``start`` the ball's start (u0, v0) (m); the factory is called when a system is built,
``factory(ball, period) -> component`` (python-control and the designs are imported
only then). Also the references of Ker's tests (:func:`ker_reference`).
"""

from __future__ import annotations

import math

from cosim.core.errors import ConfigurationError
from cosim.models import Ball

__all__ = ["CONTROLLERS", "register_controller", "controller_factory", "ker_reference",
           "FourPoints", "ROBOT_MEASURED", "ROBOT_COMMANDS", "KER_MEASURED", "KER_COMMANDS"]

#: kind -> maker(spec, start) -> factory(ball, period); the seeds' controllers
CONTROLLERS: dict = {}
#: what a robot scenario's controller may measure, and its commands
ROBOT_MEASURED = ("u", "v", "u_dot", "v_dot", "u_ref", "v_ref")
ROBOT_COMMANDS = ("alpha_cmd", "beta_cmd")
#: what a force-driven (Ker) scenario's controller may measure, and its commands
KER_MEASURED = ("u", "v", "theta_x", "theta_y", "u_ref", "v_ref")
KER_COMMANDS = ("F1", "F2")
def register_controller(kind: str):
    """Register ``maker(spec, start) -> factory`` as the controller ``kind`` of scenarios.

    ``spec`` is the scenario's controller dict, ``start`` the ball's start (u0, v0) (m);
    the factory it returns is called as ``factory(ball, period) -> component``.
    """
    def deco(maker):
        CONTROLLERS[kind] = maker
        return maker
    return deco
@register_controller("lqr")
def _lqr(spec, start):
    def factory(ball: Ball, period: float):
        from cosim import controllers as C  # python-control: only when a scenario is built
        du = C.lqr_axis(ball, spec.get("q", 10.0), spec.get("r", 1.0), axis="u")
        dv = C.lqr_axis(ball, spec.get("q", 10.0), spec.get("r", 1.0), axis="v")
        return C.StateFeedback(du.K, du.k0, dv.K, dv.k0)
    return factory
def _rentsch_discrete(which: str):
    def maker(spec, start):
        kw = {k: v for k, v in spec.items() if k != "kind"}

        def factory(ball: Ball, period: float):
            from cosim import controllers as C
            design = C.design_rentsch_44 if which == "4.4" else C.design_rentsch_45
            cls = C.Rentsch44Controller if which == "4.4" else C.Rentsch45Controller
            du = design(ball, T=period, axis="u", **kw)
            dv = design(ball, T=period, axis="v", **kw)
            return cls(du, dv, "controller", x_hat0_u=(start[0], 0.0),
                       x_hat0_v=(start[1], 0.0))
        return factory
    return maker
register_controller("rentsch-4.4")(_rentsch_discrete("4.4"))
register_controller("rentsch-4.5")(_rentsch_discrete("4.5"))
class FourPoints:
    """Ker eq 32/33: P = (A cos((2n+1) pi/4), A sin((2n+1) pi/4)), n = int(t / T_P)
    (the printed eq 32 divides by T_i; see docs/controllers.md)."""

    def __init__(self, amplitude: float = 0.1 * 2 ** 0.5, period: float = 20.0):
        self.amplitude, self.period = amplitude, period

    def __call__(self, t: float):
        n = int(t // self.period)
        a = (2 * n + 1) * math.pi / 4
        return ((self.amplitude * math.cos(a), 0.0, 0.0, 0.0, 0.0),
                (self.amplitude * math.sin(a), 0.0, 0.0, 0.0, 0.0))
def ker_reference(spec: dict):
    from cosim import controllers as C
    kind = spec["kind"]
    if kind == "setpoint":
        return C.SetPoint(spec.get("x", 0.0), spec.get("y", 0.0))
    if kind == "four-points":
        return FourPoints(spec.get("amplitude", 0.1 * 2 ** 0.5), spec.get("period", 20.0))
    if kind == "circle":
        return C.CircleReference(spec["radius"], spec["radius"], spec["omega"])
    raise ConfigurationError("reference", f"unknown reference {kind!r}", variable="reference",
                             expected="setpoint, four-points or circle")
@register_controller("ker-backstepping")
def _ker(spec, start):
    gx, gy = spec["gains"]
    ref_spec = spec["reference"]

    def factory(ball: Ball, period: float):
        from cosim import controllers as C
        return C.KerBackstepping(gx, gy, reference=ker_reference(ref_spec), dt=period)
    return factory
def controller_factory(spec: dict, start: tuple[float, float]):
    """The factory of a scenario's own controller: ``spec`` its controller dict (its
    ``kind`` one of :data:`CONTROLLERS`), ``start`` the ball's start (u0, v0) (m)."""
    kind = spec.get("kind")
    if kind not in CONTROLLERS:
        raise ConfigurationError("controller", f"unknown controller kind {kind!r}",
                                 variable="controller",
                                 expected="one of: " + ", ".join(CONTROLLERS))
    return CONTROLLERS[kind](spec, start)
