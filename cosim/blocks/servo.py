"""The plate actuator: commanded angles -> smooth alpha, beta with derivatives.

A second-order servo per axis, stepped at the base step h:

    angle'' = wn^2 (clip(cmd, +-angle_max) - angle) - 2 zeta wn angle'

with the acceleration held over each tick, limited to +-accel_max (default: none), and
the rate limited to +-rate_max. The
angle and rate are integrated exactly for the held acceleration, so the plate moves
with the same piecewise-constant acceleration that the plant adapter assumes
(cosim.plants.analytic.ModelPlant): a zero-order-held command never reaches a plant as a
jump in the angle or its rate. Defaults: wn = 30 rad/s, zeta = 0.9, +-0.35 rad,
5.2 rad/s (about the 300 deg/s robot of Rentsch §5).

The servo has feedthrough: its acceleration at t_k depends on the command at t_k.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cosim.core.component import Component
from cosim.core.errors import ConfigurationError

__all__ = ["PlateServo", "ServoParams"]


@dataclass(frozen=True)
class ServoParams:
    """Servo parameters: ``wn`` (rad/s), ``zeta``, ``angle_max`` (rad), ``rate_max`` (rad/s)."""

    wn: float = 30.0         # rad/s
    zeta: float = 0.9
    angle_max: float = 0.35  # rad
    rate_max: float = 5.2    # rad/s
    accel_max: float = math.inf  # rad/s^2


class PlateServo(Component):
    """The plate actuator of the robot scenarios (see the module docstring).

    Parameters
    ----------
    name : str
        Component name (default ``"servo"``).
    params : ServoParams
        Natural frequency, damping, angle and rate limits.
    alpha0, beta0 : float
        Initial plate angles (rad), at rest.

    Raises
    ------
    ConfigurationError
        for a non-positive parameter.

    Examples
    --------
    >>> import cosim
    >>> servo = cosim.PlateServo(params=cosim.ServoParams(wn=20.0))
    >>> servo.inputs
    ('alpha_cmd', 'beta_cmd')
    """

    feedthrough = True
    inputs = ("alpha_cmd", "beta_cmd")
    outputs = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")

    def __init__(self, name: str = "servo", params: ServoParams = ServoParams(),
                 alpha0: float = 0.0, beta0: float = 0.0):
        self.name = name
        p = self.p = params
        if not (p.wn > 0 and p.zeta > 0 and p.angle_max > 0 and p.rate_max > 0
                and p.accel_max > 0):
            raise ConfigurationError(name, f"parameters {p}", variable="servo",
                                     expected="positive wn, zeta, angle_max, rate_max, "
                                     "accel_max")
        self._start = (float(alpha0), float(beta0))
        self.reset()

    def reset(self) -> None:
        """Back to rest at the initial angles."""
        a0, b0 = self._start
        self.state = [a0, 0.0, b0, 0.0]
        self.cmd = [a0, b0]
        self.w = list(self.cmd)
        self._y = [a0, 0.0, 0.0, b0, 0.0, 0.0]

    def setup(self, h: float) -> None:
        self.h = h
        self.reset()

    def set_inputs(self, values):
        self.cmd = list(values)

    def _accel(self, angle, rate, cmd):
        p, h = self.p, self.h
        target = min(p.angle_max, max(-p.angle_max, cmd))
        acc = p.wn * p.wn * (target - angle) - 2.0 * p.zeta * p.wn * rate
        if p.accel_max < math.inf:  # no limit by default: the default path is unchanged
            acc = min(p.accel_max, max(-p.accel_max, acc))
        # hold the rate inside +-rate_max at the end of the tick
        return min((p.rate_max - rate) / h, max((-p.rate_max - rate) / h, acc))

    def do_step(self, tick, n):
        h = self.h
        a, ad, b, bd = self.state
        if n == 1 and self.p.accel_max == math.inf:
            # the step of every tick, _accel inlined for both axes (the same operations
            # in the same order, so the same bits): the servo runs at every base step
            p = self.p
            wn2, damp, amax, rmax = p.wn * p.wn, 2.0 * p.zeta * p.wn, p.angle_max, p.rate_max
            ca, cb = self.cmd
            acc = wn2 * (min(amax, max(-amax, ca)) - a) - damp * ad
            add = min((rmax - ad) / h, max((-rmax - ad) / h, acc))
            acc = wn2 * (min(amax, max(-amax, cb)) - b) - damp * bd
            bdd = min((rmax - bd) / h, max((-rmax - bd) / h, acc))
            self._y = [a, ad, add, b, bd, bdd]
            self.state = [a + ad * h + 0.5 * add * h * h, ad + add * h,
                          b + bd * h + 0.5 * bdd * h * h, bd + bdd * h]
            return
        for i in range(n):
            add = self._accel(a, ad, self.cmd[0])
            bdd = self._accel(b, bd, self.cmd[1])
            if i == 0:
                self._y = [a, ad, add, b, bd, bdd]
            a, ad = a + ad * h + 0.5 * add * h * h, ad + add * h
            b, bd = b + bd * h + 0.5 * bdd * h * h, bd + bdd * h
        self.state = [a, ad, b, bd]

    def get_outputs(self):
        return self._y
