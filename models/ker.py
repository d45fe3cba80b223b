"""Ker, Lin & Wang (2007): ball and plate driven by two actuator forces.

The plate turns about a central pivot by theta_x and theta_y; actuator force F1 acts at
P1 = (a1, b1) = (0.225 m, 0) and F2 at P2 = (a2, b2) = (0, 0.185 m) (Ker §II, Table 1).

:class:`KerCoupled` -- the Euler-Lagrange equations of the kinetic energy eq 5 and the
potential of eq 6 (with its sign corrected, see docs/seed-errata.md), eq 7-9:

    (m + J/R^2) x'' - m (x th_x' + y th_y') th_x' = -m g sin th_x
    (m + J/R^2) y'' - m (x th_x' + y th_y') th_y' = -m g sin th_y
    M(x, y) (th_x'', th_y'') = (Q_x, Q_y),   M = [[Jx + m x^2, m x y], [m x y, Jy + m y^2]]
    Q_x = (F1 a1 + F2 a2 - m g x) cos th_x - m (2 x x' th_x' + x y' th_y' + y x' th_y')
    Q_y = (F1 b1 + F2 b2 - m g y) cos th_y - m (2 y y' th_y' + y x' th_x' + x y' th_x')

with Jx = J_px + J_b, Jy = J_py + J_b. The 2x2 system is solved directly instead of
using the printed closed forms eq 8/9 (eq 9 prints cos x3 where cos x7 belongs).

:class:`KerDecoupled` -- eq 10-11, two independent ball-and-beam systems:
    x'' = A (x th_x'^2 - g sin th_x),
    th_x'' = [(F1 a1 + F2 a2 - m g x) cos th_x - 2 m x x' th_x'] / (Jx + m x^2)
and likewise for y, with A = m / (m + J/R^2).

The ball is physics: J follows from mass, radius and solid/hollow (Table 1's J_b =
4.3226e-6 kg m^2 is not that of an 85 g, 25 mm solid ball, 2.125e-5; pass
``Ball(J_override=...)`` to use it).
State order is the paper's X = (x, x', th_x, th_x', y, y', th_y, th_y').
Inputs: F1, F2 (N). Outputs: u = x, v = y (m), u_dot, v_dot (m/s), theta_x, theta_y
(rad), theta_x_dot, theta_y_dot (rad/s), F_n and F_t (N): the force of the plate on the
ball that this model's own x'', y'', th_x'', th_y'' (eq 7-11) imply in Newton's law for
the ball centre, which eq 5 puts in the plate plane (models/contact.py,
``contact_forces_ker``; ``contact_force_general`` of tests/derivations.py with r = 0); plate
angles as Rentsch's gimbal alpha = th_y, beta = -th_x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .ball import KER_BALL, Ball, G
from .base import FORCE_INPUTS, PlantModel
from .contact import contact_forces_ker, normal_and_tangential



@dataclass(frozen=True)
class KerParams:
    """Plate and actuator parameters of Ker et al. Table 1 and §II."""

    J_px: float = 1.032e-2   # kg m^2
    J_py: float = 1.677e-2   # kg m^2
    a1: float = 0.225        # m, F1 acts at (a1, b1)
    b1: float = 0.0
    a2: float = 0.0          # m, F2 acts at (a2, b2)
    b2: float = 0.185
    half_x: float = 0.192    # m, plate length 384 mm
    half_y: float = 0.1515   # m, plate width 303 mm


class KerCoupled(PlantModel):
    name = "ker"
    inputs = FORCE_INPUTS
    input_kind = "force"
    states = ("x", "x_dot", "theta_x", "theta_x_dot", "y", "y_dot", "theta_y", "theta_y_dot")
    outputs = ("u", "v", "u_dot", "v_dot", "theta_x", "theta_y", "theta_x_dot", "theta_y_dot",
               "F_n", "F_t")
    IC = ("u0", "v0", "u_dot0", "v_dot0", "theta_x0", "theta_y0", "theta_x_dot0", "theta_y_dot0")
    coupled = True

    def __init__(self, ball: Ball = KER_BALL, plate: KerParams = KerParams(), g: float = G,
                 half_sizes: tuple[float, float] | None = "table"):
        self.ball, self.plate, self.g = ball, plate, float(g)
        self.half_sizes = (plate.half_x, plate.half_y) if half_sizes == "table" else half_sizes
        self._A = ball.c
        self._Jx = plate.J_px + ball.J
        self._Jy = plate.J_py + ball.J

    def initial_state(self, ic, w0):
        ic = self._ic(ic, self.IC, self.name)
        return [ic["u0"], ic["u_dot0"], ic["theta_x0"], ic["theta_x_dot0"],
                ic["v0"], ic["v_dot0"], ic["theta_y0"], ic["theta_y_dot0"]]

    def rhs(self, X, w):
        x, xd, tx, txd, y, yd, ty, tyd = X
        F1, F2 = w
        m, g, A, p = self.ball.m, self.g, self._A, self.plate
        ctx, cty = math.cos(tx), math.cos(ty)
        if self.coupled:
            s = x * txd + y * tyd
            xdd = A * (s * txd - g * math.sin(tx))
            ydd = A * (s * tyd - g * math.sin(ty))
            Qx = (F1 * p.a1 + F2 * p.a2 - m * g * x) * ctx \
                - m * (2 * x * xd * txd + x * yd * tyd + y * xd * tyd)
            Qy = (F1 * p.b1 + F2 * p.b2 - m * g * y) * cty \
                - m * (2 * y * yd * tyd + y * xd * txd + x * yd * txd)
            Mxx, Mxy, Myy = self._Jx + m * x * x, m * x * y, self._Jy + m * y * y
            det = Mxx * Myy - Mxy * Mxy
            txdd = (Myy * Qx - Mxy * Qy) / det
            tydd = (Mxx * Qy - Mxy * Qx) / det
        else:
            xdd = A * (x * txd * txd - g * math.sin(tx))
            ydd = A * (y * tyd * tyd - g * math.sin(ty))
            txdd = ((F1 * p.a1 + F2 * p.a2 - m * g * x) * ctx - 2 * m * x * xd * txd) \
                / (self._Jx + m * x * x)
            tydd = ((F1 * p.b1 + F2 * p.b2 - m * g * y) * cty - 2 * m * y * yd * tyd) \
                / (self._Jy + m * y * y)
        return [xd, xdd, txd, txdd, yd, ydd, tyd, tydd]

    def output(self, X, w):
        x, xd, tx, txd, y, yd, ty, tyd = X
        F_n, F_t = normal_and_tangential(contact_forces_ker(self, X, w))
        return [x, y, xd, yd, tx, ty, txd, tyd, F_n, F_t]


class KerDecoupled(KerCoupled):
    name = "ker-decoupled"
    coupled = False
