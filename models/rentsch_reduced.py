"""Rentsch's reduced ball-on-plate model (Rentsch 1998, §3.3, eq 3.69 = eq 3.73).

Assumptions: contact point and centre coincide (r_C ~ r_B, eq 3.58) and the spin normal
to the plate is neglected (omega_w ~ 0, eq 3.61), which allows the Lagrange equations
with the rolling constraint omega = u'/r (eq 3.64). With c = m r^2/(m r^2 + J):

    u'' = c [u beta'^2 + g cos(alpha) sin(beta) + u alpha'^2 sin^2(beta)
             + (v + d) alpha'' sin(beta) + 2 v' alpha' sin(beta)]
    v'' = c [(v + d) alpha'^2 - g sin(alpha) - u alpha'' sin(beta)
             - 2 u alpha' beta' cos(beta) - 2 u' alpha' sin(beta)]

d (m) is the offset of the rotation centre along v (Rentsch Fig 3.2), default 0.
Inputs: alpha, alpha_dot, alpha_ddot, beta, beta_dot, beta_ddot. States: u, v (m),
u_dot, v_dot (m/s). Outputs: the states, then F_n and F_t (N): the full model's contact
force (Newton's law for the ball centre, Rentsch eq 3.31, models/contact.py) evaluated on
this model's state and its own u'', v'' (eq 3.69), with the centre r above the plate as
in the full model (this model itself puts it in the plate, r_C ~ r_B) and no spin term
(F_n holds none; F_t only through u'', v''). Not the reduced model's own reaction, which
its Lagrange derivation never forms. Initial state u0, v0, u_dot0, v_dot0 (default 0).
"""

from __future__ import annotations

import math

from .ball import Ball, G
from .base import KINEMATIC_INPUTS, PlantModel
from .contact import contact_forces_given_accel, normal_and_tangential


class RentschReduced(PlantModel):
    name = "reduced"
    inputs = KINEMATIC_INPUTS
    states = ("u", "v", "u_dot", "v_dot")
    outputs = states + ("F_n", "F_t")
    IC = ("u0", "v0", "u_dot0", "v_dot0")

    def __init__(self, ball: Ball = Ball(), d: float = 0.0, g: float = G,
                 half_sizes: tuple[float, float] | None = None):
        self.ball, self.d, self.g, self.half_sizes = ball, float(d), float(g), half_sizes
        self._c = ball.c

    def initial_state(self, ic, w0):
        ic = self._ic(ic, self.IC, self.name)
        return [ic["u0"], ic["v0"], ic["u_dot0"], ic["v_dot0"]]

    def rhs(self, x, w):
        u, v, ud, vd = x
        a, ad, add, b, bd, bdd = w
        c, g, vd_ = self._c, self.g, v + self.d
        sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
        udd = c * (u * bd * bd + g * ca * sb + u * ad * ad * sb * sb
                   + vd_ * add * sb + 2.0 * vd * ad * sb)
        vdd = c * (vd_ * ad * ad - g * sa - u * add * sb
                   - 2.0 * u * ad * bd * cb - 2.0 * ud * ad * sb)
        return [ud, vd, udd, vdd]

    def output(self, x, w, F=None):
        """The state and (F_n, F_t); ``F``, the contact force where it is known (the
        compiled twin's, models/compiled.py: the same bits)."""
        if F is not None:
            return list(x) + list(normal_and_tangential(F))
        _, _, udd, vdd = self.rhs(x, w)
        return list(x) + list(normal_and_tangential(
            contact_forces_given_accel(self.ball, self.g, self.d, x, w, udd, vdd)))
