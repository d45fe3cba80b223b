"""Ball and beam (Rentsch 1998, §3.1), the 1-D plant of the experiments of §4.1.

* :class:`BeamNonlinear` -- eq 3.12 (= 3.15, = 4.1):
  (1 + J/(m r^2)) (u'' - r alpha'') - (u + d) alpha'^2 + g sin(alpha) = 0, i.e.
  u'' = c ((u + d) alpha'^2 - g sin alpha) + r alpha''.
* :class:`BeamLinear` -- eq 3.13 (= 4.2): u'' = -c g alpha + r alpha''.

d (m), default 0, is the distance of the rotation centre from the coordinate origin
along the beam, as in eq 3.70; Rentsch's eq 3.12 is d = 0.
Inputs: alpha, alpha_dot, alpha_ddot. States: u (m), u_dot (m/s). Outputs: the states,
then F_n and F_t (N): the full model's contact force (Newton's law for the ball centre,
Rentsch eq 3.31, models/contact.py) evaluated on the beam's own state and u'' -- the
beam is the full model's v equation at beta = 0 (Rentsch eq 3.52), so its u is the
plate's v, its alpha the plate's alpha, and the plate's u, u', u'' are 0 (then F_u = 0
and F_t = |F_v|).
"""

from __future__ import annotations

import math

from .ball import Ball, G
from .base import BEAM_INPUTS, PlantModel
from .contact import contact_forces_given_accel, normal_and_tangential


class BeamNonlinear(PlantModel):
    name = "beam"
    inputs = BEAM_INPUTS
    states = ("u", "u_dot")
    outputs = states + ("F_n", "F_t")
    position = ("u",)
    IC = ("u0", "u_dot0")
    linear = False

    def __init__(self, ball: Ball = Ball(), d: float = 0.0, g: float = G,
                 half_sizes: tuple[float] | None = None):
        self.ball, self.d, self.g, self.half_sizes = ball, float(d), float(g), half_sizes
        self._c = ball.c

    def initial_state(self, ic, w0):
        ic = self._ic(ic, self.IC, self.name)
        return [ic["u0"], ic["u_dot0"]]

    def rhs(self, x, w):
        u, ud = x
        a, ad, add = w
        c, g, r = self._c, self.g, self.ball.r
        if self.linear:
            return [ud, -c * g * a + r * add]
        return [ud, c * ((u + self.d) * ad * ad - g * math.sin(a)) + r * add]

    def output(self, x, w):
        u, ud = x
        a, ad, add = w
        udd = self.rhs(x, w)[1]
        # the beam on the plate: v = u, beta = 0 (Rentsch eq 3.52)
        F = contact_forces_given_accel(self.ball, self.g, self.d, (0.0, u, 0.0, ud, 0.0),
                                       (a, ad, add, 0.0, 0.0, 0.0), 0.0, udd)
        return [u, ud] + list(normal_and_tangential(F))


class BeamLinear(BeamNonlinear):
    name = "beam-linear"
    linear = True
