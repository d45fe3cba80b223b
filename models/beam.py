"""Ball and beam (Rentsch 1998, §3.1), the 1-D plant of the experiments of §4.1.

* :class:`BeamNonlinear` -- eq 3.12 (= 3.15, = 4.1):
  (1 + J/(m r^2)) (u'' - r alpha'') - (u + d) alpha'^2 + g sin(alpha) = 0, i.e.
  u'' = c ((u + d) alpha'^2 - g sin alpha) + r alpha''.
* :class:`BeamLinear` -- eq 3.13 (= 4.2): u'' = -c g alpha + r alpha''.

d (m), default 0, is the distance of the rotation centre from the coordinate origin
along the beam, as in eq 3.70; Rentsch's eq 3.12 is d = 0.
Inputs: alpha, alpha_dot, alpha_ddot. States and outputs: u (m), u_dot (m/s).
"""

from __future__ import annotations

import math

from .ball import Ball, G
from .base import BEAM_INPUTS, PlantModel


class BeamNonlinear(PlantModel):
    name = "beam"
    inputs = BEAM_INPUTS
    states = ("u", "u_dot")
    outputs = states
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
        return list(x)


class BeamLinear(BeamNonlinear):
    name = "beam-linear"
    linear = True
