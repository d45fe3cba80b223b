"""Ker, Lin & Wang (2007) backstepping control of the ball and plate, per axis (§V).

Design model of one axis (eq 10/11, x = (x1, x2, x3, x4) = (x, x', theta_x, theta_x')):

    x1' = x2,  x2' = A (x1 x4^2 - g sin x3),  x3' = x4,  x4' = u'

with A = m/(m + J_b/R^2). Error variables (eq 21-23, derived anew; see
docs/controllers.md for the errata of the printed equations):

    e1 = x1 - yd
    e2 = x2 + c1 e1 - yd'
    e3 = sin x3 - (1/Ag) (c2 e2 + c1 e2 - c1^2 e1 + e1 - yd'')
    e4 = x4 cos x3 + c3 e3 - Ag e2
         - (1/Ag) [(c1 + c2)(-Ag e3 - c2 e2 - e1) + (1 - c1^2)(e2 - c1 e1) - yd''']

and the law (eq 24, condition 18: xi = -3/2 c4 e4) gives, with lambda = x1 x4^2 left
uncompensated as in the paper, the closed-loop error dynamics

    e1' = -c1 e1 + e2
    e2' = -e1 - c2 e2 - Ag e3 + A lambda
    e3' =  Ag e2 - c3 e3 + e4 - (c1 + c2)/g lambda
    e4' = -e3 - 3/2 c4 e4 - [A^2 g + (1 + c1 c2 + c1 c3 + c2 c3)/g] lambda

The plate acceleration u' is turned into the actuator force by eq 11/25:
F1 = [(J_px + J_b + m x1^2) u' + m g x1 cos x3 + 2 m x1 x2 x4] / (a1 cos x3), and F2 likewise
with b2 (eq 31). The controller's internal numbers are the paper's (eq 20-31: A = 0.7143,
Ag = 7.0073, 1/(Ag) = 0.1427, A^2 g^2 = 49.1036, J = 0.010324 / 0.016774 kg m^2,
m = 0.067 kg, m g = 0.65727 N, arms 0.225 / 0.185 m); :meth:`KerAxisConstants.from_physics`
gives the consistent numbers of a given ball and plate instead.

The component :class:`KerBackstepping` samples every 10 ms, forms the velocities by
first-order finite differences (eq 4; zero at the first sample) and holds F1, F2 until
the next sample. It keeps the plate inside its angle limits (+-0.089 rad, +-0.1083 rad:
+-20 mm of actuator travel at 225 mm and 185 mm, eq 3) with a soft wall: u' is clipped to
[kp (-theta_max - theta) - kd theta', kp (theta_max - theta) - kd theta'] with
kp = limit_wn^2, kd = 2 limit_wn (limit_wn = 20 rad/s), i.e. where the law would drive
the plate beyond a limit the plate instead settles critically damped onto it. The paper
only says that plate velocity and acceleration "are limited in the control algorithm";
this limiter is ours. (A one-step-ahead clip of the predicted angle chatters at 10 ms
with finite-difference rates and throws the ball off the plate in test 1.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cosim.core.component import Component
from cosim.core.errors import ConfigurationError
from cosim.models.ball import Ball, G


@dataclass(frozen=True)
class KerAxisConstants:
    """The numbers of the controller's model of one axis."""

    A: float        # m/(m + J_b/R^2)
    Ag: float       # A g, m/s^2
    inv_Ag: float   # 1/(A g), s^2/m
    A2g2: float     # (A g)^2
    J: float        # J_p + J_b, kg m^2
    m: float        # ball mass, kg
    mg: float       # m g, N
    arm: float      # lever arm of the actuator force, m

    @classmethod
    def consistent(cls, A: float, g: float, J: float, m: float, arm: float):
        """Numbers that agree with each other exactly (for checks and physics)."""
        Ag = A * g
        return cls(A, Ag, 1.0 / Ag, Ag * Ag, J, m, m * g, arm)

    @classmethod
    def from_physics(cls, ball: Ball, plate, axis: str, g: float = G):
        """From a ball and :class:`cosim.models.KerParams` (axis 'x' or 'y')."""
        if axis == "x":
            J, arm = plate.J_px + ball.J, plate.a1
        elif axis == "y":
            J, arm = plate.J_py + ball.J, plate.b2
        else:
            raise ConfigurationError("ker-constants", f"axis {axis!r}", variable="axis",
                                     expected="'x' or 'y'")
        return cls.consistent(ball.c, g, J, ball.m, arm)


#: eq 20-25 (X axis) and eq 26-31 (Y axis) as printed
PAPER_X = KerAxisConstants(0.7143, 7.0073, 0.1427, 49.1036, 0.010324, 0.067, 0.65727, 0.225)
PAPER_Y = KerAxisConstants(0.7143, 7.0073, 0.1427, 49.1036, 0.016774, 0.067, 0.65727, 0.185)

#: Ker §VI gains (c1..c4 | c5..c8)
TEST1_GAINS = ((3.5, 6.5, 25.0, 10.0), (3.5, 6.5, 25.0, 10.0))
TEST3_GAINS = ((3.5, 9.5, 35.0, 20.0), (2.5, 6.5, 25.0, 11.0))
#: plate angle limits (rad): arcsin(20/225), arcsin(20/185) (§III.2, eq 3a/3b)
THETA_LIMITS = (math.asin(20.0 / 225.0), math.asin(20.0 / 185.0))


def error_variables(gains, k: KerAxisConstants, x1, x2, x3, x4, yd):
    """(e1, e2, e3, e4) of eq 21-23 (eq 27-29), with yd = (yd, yd', yd'', yd''', yd'''')."""
    c1, c2, c3, _ = gains
    y0, y1, y2, y3 = yd[0], yd[1], yd[2], yd[3]
    Ag, iAg = k.Ag, k.inv_Ag
    e1 = x1 - y0
    e2 = x2 + c1 * e1 - y1
    e3 = math.sin(x3) - iAg * (c2 * e2 + c1 * e2 - c1 * c1 * e1 + e1 - y2)
    e4 = (x4 * math.cos(x3) + c3 * e3 - Ag * e2
          - iAg * ((c1 + c2) * (-Ag * e3 - c2 * e2 - e1)
                   + (1.0 - c1 * c1) * (e2 - c1 * e1) - y3))
    return e1, e2, e3, e4


def plate_acceleration(gains, k: KerAxisConstants, x1, x2, x3, x4, yd):
    """u' of eq 24 (eq 30) and the error variables."""
    c1, c2, c3, c4 = gains
    e1, e2, e3, e4 = error_variables(gains, k, x1, x2, x3, x4, yd)
    Ag, iAg = k.Ag, k.inv_Ag
    s, c = math.sin(x3), math.cos(x3)
    k4 = c1 + c2 + c3 + 1.5 * c4
    k3 = k.A2g2 + 2.0 - (c1 * c1 + c2 * c2 + c3 * c3 + c1 * c2 + c2 * c3 + c1 * c3)
    k2 = (Ag * (c1 + 2.0 * c2 + c3)
          + iAg * (2.0 * c1 + 2.0 * c2 - c1 * c1 * c2 - c1 * c2 * c2 - c2 ** 3 - c1 ** 3))
    k1 = Ag + iAg * (1.0 - 3.0 * c1 * c1 - 2.0 * c1 * c2 - c2 * c2 + c1 ** 4)
    up = (x4 * x4 * s - k4 * e4 - k3 * e3 - k2 * e2 - k1 * e1 - iAg * yd[4]) / c
    return up, (e1, e2, e3, e4)


def actuator_force(k: KerAxisConstants, up, x1, x2, x3, x4):
    """F of eq 25 (eq 31): the force that gives the plate acceleration u' (eq 11)."""
    c = math.cos(x3)
    return ((k.J + k.m * x1 * x1) * up + k.mg * x1 * c + 2.0 * k.m * x1 * x2 * x4) / (k.arm * c)


def error_dynamics_matrix(gains, Ag: float):
    """The intended linear part of the closed-loop error dynamics (lambda = 0)."""
    c1, c2, c3, c4 = gains
    return [[-c1, 1.0, 0.0, 0.0],
            [-1.0, -c2, -Ag, 0.0],
            [0.0, Ag, -c3, 1.0],
            [0.0, 0.0, -1.0, -1.5 * c4]]


def error_dynamics_lambda(gains, A: float, g: float):
    """Coefficients of lambda = x1 x4^2 in (e1', e2', e3', e4') (B_1, B_2 of §V)."""
    c1, c2, c3, _ = gains
    return [0.0, A, -(c1 + c2) / g, -(A * A * g + (1.0 + c1 * c2 + c1 * c3 + c2 * c3) / g)]


# --- references ------------------------------------------------------------------------
@dataclass(frozen=True)
class SetPoint:
    """A fixed ball position (m); all derivatives zero."""

    x: float = 0.0
    y: float = 0.0

    def __call__(self, t: float):
        return (self.x, 0.0, 0.0, 0.0, 0.0), (self.y, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class CircleReference:
    """Ker eq 34: yd = (A_m sin n t, B_m cos n t) with its derivatives up to the 4th."""

    radius_x: float = 0.1
    radius_y: float = 0.1
    omega: float = 0.1 * math.pi   # rad/s (period 20 s)

    def __call__(self, t: float):
        w, p = self.omega, self.omega * t
        s, c = math.sin(p), math.cos(p)
        ax, ay = self.radius_x, self.radius_y
        x = (ax * s, ax * w * c, -ax * w ** 2 * s, -ax * w ** 3 * c, ax * w ** 4 * s)
        y = (ay * c, -ay * w * s, -ay * w ** 2 * c, ay * w ** 3 * s, ay * w ** 4 * c)
        return x, y


REF_SUFFIXES = ("", "_d1", "_d2", "_d3", "_d4")


class KerBackstepping(Component):
    """Ker's backstepping law for both axes as a discrete component (default 10 ms).

    Inputs: measured ``u`` (= x, m), ``v`` (= y, m), ``theta_x``, ``theta_y`` (rad); with
    ``reference=None`` also ``u_ref``, ``u_ref_d1`` ... ``u_ref_d4`` and the same for v
    (m, m/s, ..., m/s^4); otherwise ``reference(t)`` gives both 5-tuples from t = tick*h.
    Outputs: ``F1``, ``F2`` (N), held until the next sample.
    """

    feedthrough = True
    outputs = ("F1", "F2")

    def __init__(self, gains_x=TEST1_GAINS[0], gains_y=TEST1_GAINS[1], reference=None,
                 constants_x: KerAxisConstants = PAPER_X,
                 constants_y: KerAxisConstants = PAPER_Y, dt: float = 0.01,
                 theta_limits=THETA_LIMITS, limit_wn: float = 20.0, name: str = "controller"):
        self.name = name
        for label, gains in (("gains_x", gains_x), ("gains_y", gains_y)):
            if len(gains) != 4 or not all(float(g) > 0 for g in gains):
                raise ConfigurationError(name, f"{label}={tuple(gains)!r}", variable=label,
                                         expected="four positive gains (c1, c2, c3, c4)")
        if not (dt > 0 and math.isfinite(dt)):
            raise ConfigurationError(name, f"sample period {dt!r}", variable="dt",
                                     expected="a positive number of seconds")
        if theta_limits is not None and not all(0 < v < math.pi / 2 for v in theta_limits):
            raise ConfigurationError(name, f"theta_limits={theta_limits!r}",
                                     variable="theta_limits",
                                     expected="two angles in (0, pi/2) rad, or None")
        self.gains = (tuple(map(float, gains_x)), tuple(map(float, gains_y)))
        self.constants = (constants_x, constants_y)
        self.dt = float(dt)
        self.theta_limits = None if theta_limits is None else tuple(map(float, theta_limits))
        self.reference = reference
        if not (limit_wn > 0 and math.isfinite(limit_wn)):
            raise ConfigurationError(name, f"limit_wn={limit_wn!r}", variable="limit_wn",
                                     expected="a positive number of rad/s")
        self._servo = (limit_wn * limit_wn, 2.0 * limit_wn)
        ins = ["u", "v", "theta_x", "theta_y"]
        if reference is None:
            ins += ["u_ref" + s for s in REF_SUFFIXES] + ["v_ref" + s for s in REF_SUFFIXES]
        self.inputs = tuple(ins)
        self.reset()

    def reset(self) -> None:
        self.w = [0.0] * len(self.inputs)
        self._y = [0.0, 0.0]
        self._prev = None
        self.errors = ((0.0,) * 4, (0.0,) * 4)   # last error variables, per axis
        self.limit_hits = 0                       # samples where the angle limit clipped u'

    def setup(self, h):
        self.h = h
        self.reset()

    def set_inputs(self, values):
        self.w = list(values)

    def _limit(self, up, theta, theta_dot, limit):
        if limit is None:
            return up
        kp, kd = self._servo
        hi = kp * (limit - theta) - kd * theta_dot
        lo = kp * (-limit - theta) - kd * theta_dot
        if up > hi:
            self.limit_hits += 1
            return hi
        if up < lo:
            self.limit_hits += 1
            return lo
        return up

    def axis_law(self, axis: int, x1, x2, x3, x4, yd):
        """(u', errors) of axis 0 (X: c1..c4) or 1 (Y: c5..c8); eq 24 / eq 30."""
        return plate_acceleration(self.gains[axis], self.constants[axis], x1, x2, x3, x4, yd)

    def do_step(self, tick, n):
        if abs(n * self.h - self.dt) > 1e-9 * self.dt:
            raise ConfigurationError(self.name, f"stepped every {n * self.h:g} s",
                                     variable="period",
                                     expected=f"the sample period dt = {self.dt:g} s")
        w = self.w
        x, y, tx, ty = w[0], w[1], w[2], w[3]
        if self.reference is None:
            ydx, ydy = tuple(w[4:9]), tuple(w[9:14])
        else:
            ydx, ydy = self.reference(tick * self.h)
        prev = self._prev if self._prev is not None else (x, y, tx, ty)
        dt = self.dt
        xd, yd_, txd, tyd = ((x - prev[0]) / dt, (y - prev[1]) / dt,
                             (tx - prev[2]) / dt, (ty - prev[3]) / dt)   # eq 4
        self._prev = (x, y, tx, ty)
        lim = self.theta_limits or (None, None)
        kx, ky = self.constants
        upx, ex = self.axis_law(0, x, xd, tx, txd, ydx)
        upy, ey = self.axis_law(1, y, yd_, ty, tyd, ydy)
        upx = self._limit(upx, tx, txd, lim[0])
        upy = self._limit(upy, ty, tyd, lim[1])
        self.errors = (ex, ey)
        self._y = [actuator_force(kx, upx, x, xd, tx, txd),
                   actuator_force(ky, upy, y, yd_, ty, tyd)]

    def get_outputs(self):
        return self._y
