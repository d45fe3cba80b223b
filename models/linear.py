"""Rentsch's linearised ball-on-plate models.

* :class:`RentschLinear` -- eq 3.53/3.54, the linearised full model, which keeps the
  r-alpha'' term of the contact-point offset:  u'' = c g beta - r beta'',
  v'' = -c g alpha + r alpha''.
* :class:`RentschDoubleIntegrator` -- eq 3.71, the linearised reduced model, two
  decoupled double integrators:  u'' = c g beta,  v'' = -c g alpha.

Inputs: alpha, alpha_dot, alpha_ddot, beta, beta_dot, beta_ddot. States: u, v, u_dot,
v_dot. Outputs: the states, then F_n and F_t (N): the full model's contact force
(Newton's law for the ball centre, Rentsch eq 3.31, models/contact.py; nonlinear, centre
r above the plate, offset d) evaluated on this model's state and its own u'', v''
-- what the plate must exert for the ball to move as this model says.
Initial state u0, v0, u_dot0, v_dot0 (default 0).
"""

from __future__ import annotations

from .ball import Ball, G
from .base import KINEMATIC_INPUTS, PlantModel
from .contact import contact_forces_given_accel, normal_and_tangential


class RentschLinear(PlantModel):
    name = "linear"
    inputs = KINEMATIC_INPUTS
    states = ("u", "v", "u_dot", "v_dot")
    outputs = states + ("F_n", "F_t")
    IC = ("u0", "v0", "u_dot0", "v_dot0")
    #: weight of the r * angle'' term: 1 for eq 3.53/3.54, 0 for eq 3.71
    r_term = 1.0

    def __init__(self, ball: Ball = Ball(), d: float = 0.0, g: float = G,
                 half_sizes: tuple[float, float] | None = None):
        # d does not enter the linearisation (it only multiplies second-order terms)
        self.ball, self.d, self.g, self.half_sizes = ball, float(d), float(g), half_sizes
        self._cg = ball.c * g
        self._rr = self.r_term * ball.r

    def initial_state(self, ic, w0):
        ic = self._ic(ic, self.IC, self.name)
        return [ic["u0"], ic["v0"], ic["u_dot0"], ic["v_dot0"]]

    def rhs(self, x, w):
        a, ad, add, b, bd, bdd = w
        return [x[2], x[3], self._cg * b - self._rr * bdd, -self._cg * a + self._rr * add]

    def output(self, x, w, F=None):
        """The state and (F_n, F_t); ``F``, the contact force where it is known (the
        compiled twin's, models/compiled.py: the same bits)."""
        if F is None:
            _, _, udd, vdd = self.rhs(x, w)
            F = contact_forces_given_accel(self.ball, self.g, self.d, x, w, udd, vdd)
        return list(x) + list(normal_and_tangential(F))


class RentschDoubleIntegrator(RentschLinear):
    name = "linear-di"
    r_term = 0.0
    needs_angle_derivatives = False
