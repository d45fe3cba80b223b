"""Ker's force-driven plate with the ball as a rolling sphere (the radius terms kept).

Ker, Lin & Wang (2007) §II/§IV: a plate on a central pivot, turned by the actuator forces
F1 at (a1, b1) = (0.225 m, 0) and F2 at (a2, b2) = (0, 0.185 m). Their kinetic energy
eq 5 puts the ball's centre in the plate plane and gives the ball's rotation as
(x'^2 + y'^2)/R^2 plus the plate's rate: it drops every term of order r (the centre is
r above the surface, and the ball's rotation couples with the plate's). This model keeps
them. It is the same physics as the multibody plant ``exudyn-ker`` (models/exudyn), so
that the two can be compared to the integrator's accuracy.

Frames (as models/exudyn, builder.py): the plate turns by theta_y about the fixed x axis,
then by -theta_x about the turned y axis -- Rentsch's gimbal T = T_alpha T_beta with
alpha = theta_y, beta = -theta_x, d = 0 (a positive theta_x lifts the +x edge). Plate
coordinates u = x, v = y, w along the normal; the ball's centre at rho = (x, y, r).

* Ball, Newton-Euler in plate coordinates (Rentsch eq 3.31, 3.34, 3.40; the derivation of
  models/rentsch_full.py with Omega, Omega' from the plate's own motion):
      m (rho'' + Omega' x rho + Omega x (Omega x rho) + 2 Omega x rho') = m g_p + R
      J (omega' + Omega x omega) = -r e_w x R
      x' = r (omega_v - Omega_v),  y' = -r (omega_u - Omega_u)
  with Omega = (alpha' cos b, beta', alpha' sin b) (eq 3.25) and R the force of the
  plate on the ball; omega_w' = Omega_v omega_u - Omega_u omega_v (eq 3.35).
* Plate, Euler's equations about the pivot projected on its two degrees of freedom (the
  pivot's reaction does no work on them):
      (J_p Omega' + Omega x J_p Omega - M) . dOmega/dq_j' = 0,   q = (alpha, beta),
  J_p = diag(J_py, J_px, J_pz) in plate axes (J_pz defaults to J_py, which makes the
  plate's kinetic energy exactly Ker's (J_px theta_x'^2 + J_py theta_y'^2)/2), and M the
  torque of -R at the contact point (x, y, 0) and of the vertical actuator forces.
  The plate's centre of mass is at the pivot (Ker: no plate weight term).

Omega' is affine in the plate's angular accelerations, and so are the ball's
accelerations and R; the plate's two equations are therefore a 2x2 linear system, which
:meth:`KerFull.rhs` builds from the residual at three values of (alpha'', beta'').
The equations are checked against an independent Lagrangian derivation in
tests/derivations.py (``ker_full_lagrange``).

State: Ker's X = (x, x', th_x, th_x', y, y', th_y, th_y') and omega_w, the ball's spin
(absolute angular velocity along the plate normal, rad/s): with the radius terms the spin
is a degree of freedom that feeds back on x'' and y'' through Omega x omega.
Inputs: F1, F2 (N), held over a step. Outputs: as :class:`~cosim.models.ker.KerCoupled`:
the ball and plate states, then F_n, F_t (N), the force R of the plate on the ball above
(Newton's law with this model's own accelerations, models/contact.py
``contact_forces_ker_full``), an expression of state and input.
Initial state: as KerCoupled plus ``omega_w0``, the spin relative to the plate's own
normal rate (default 0: the ball turns with the plate).
"""

from __future__ import annotations

import math

from .ball import Ball, G
from .base import FORCE_INPUTS, PlantModel
from .contact import contact_forces_ker_full, normal_and_tangential
from .ker import KER_BALL, KerParams


class KerFull(PlantModel):
    name = "ker-full"
    inputs = FORCE_INPUTS
    input_kind = "force"
    states = ("x", "x_dot", "theta_x", "theta_x_dot", "y", "y_dot", "theta_y", "theta_y_dot",
              "omega_w")
    outputs = ("u", "v", "u_dot", "v_dot", "theta_x", "theta_y", "theta_x_dot", "theta_y_dot",
               "F_n", "F_t")
    IC = ("u0", "v0", "u_dot0", "v_dot0", "theta_x0", "theta_y0", "theta_x_dot0",
          "theta_y_dot0", "omega_w0")

    def __init__(self, ball: Ball = KER_BALL, plate: KerParams = KerParams(), g: float = G,
                 half_sizes: tuple[float, float] | None = "table", J_pz: float | None = None):
        self.ball, self.plate, self.g = ball, plate, float(g)
        self.half_sizes = (plate.half_x, plate.half_y) if half_sizes == "table" else half_sizes
        self.J_pz = plate.J_py if J_pz is None else float(J_pz)
        self._c = ball.c

    def initial_state(self, ic, w0):
        ic = self._ic(ic, self.IC, self.name)
        # the ball turns with the plate: omega_w = Omega_w + relative spin
        Ww = ic["theta_y_dot0"] * math.sin(-ic["theta_x0"])
        return [ic["u0"], ic["u_dot0"], ic["theta_x0"], ic["theta_x_dot0"],
                ic["v0"], ic["v_dot0"], ic["theta_y0"], ic["theta_y_dot0"],
                Ww + ic["omega_w0"]]

    def _terms(self, X, F):
        """What the plate residual below needs and does not depend on the plate's
        angular accelerations: computed once per rhs for its three evaluations."""
        x, xd, tx, txd, y, yd, ty, tyd, ow = X
        F1, F2 = F
        m, r, c, g, p = self.ball.m, self.ball.r, self._c, self.g, self.plate
        a, ad, b, bd = ty, tyd, -tx, -txd            # Rentsch's gimbal angles
        sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
        Wu, Wv, Ww = ad * cb, bd, ad * sb                                  # eq 3.25
        # centre acceleration terms: Omega' x rho + Omega x (Omega x rho) + 2 Omega x rho'
        c1 = Wv * r - Ww * y
        c2 = Ww * x - Wu * r
        c3 = Wu * y - Wv * x
        gu, gv, gw = g * ca * sb, -g * sa, -g * ca * cb                    # T^-1 (0, 0, -g)
        ou, ov = Wu - yd / r, Wv + xd / r                                  # rolling, eq 3.40
        # torque on the plate about the pivot: -R at (x, y, 0), F_i e_z at (a_i, b_i, 0);
        # e_z in plate coordinates is the third row of T
        ez = (-ca * sb, sa, ca * cb)
        fx, fy = F1 * p.a1 + F2 * p.a2, F1 * p.b1 + F2 * p.b2   # sum F_i (a_i, b_i)
        Ju, Jv, Jw = p.J_py, p.J_px, self.J_pz
        return (x, y, m, r, c, sb, cb, ad * bd * sb, ad * bd * cb,
                Wv * c3 - Ww * c2, 2.0 * Ww * yd, Ww * c1 - Wu * c3, 2.0 * Ww * xd,
                Wu * c2 - Wv * c1, 2.0 * (Wu * yd - Wv * xd), gu, gv, gw,
                Wv * ow - Ww * ov, Ww * ou - Wu * ow, Wv * ou - Wu * ov,
                fy * ez[2], fx * ez[2], fx * ez[1], fy * ez[0], Ju, Jv, Jw,
                (Jw - Jv) * Wv * Ww, (Ju - Jw) * Ww * Wu, (Jv - Ju) * Wu * Wv)

    @staticmethod
    def _residual(T, add, bdd):
        """Plate residuals (alpha, beta) and the ball's x'', y'' for given plate
        accelerations alpha'' = add, beta'' = bdd (all affine in them), from the terms
        of :meth:`_terms`; the products grouped as Python groups them in the written-out
        form, so the split changes no bit."""
        (x, y, m, r, c, sb, cb, adbd_sb, adbd_cb, Au_rot, Au_cor, Av_rot, Av_cor,
         Aw_rot, Aw_cor, gu, gv, gw, Wxo_u, Wxo_v, _, fy_ez2, fx_ez2, fx_ez1, fy_ez0,
         Ju, Jv, Jw, Gu, Gv, Gw) = T
        Wdu, Wdv, Wdw = add * cb - adbd_sb, bdd, add * sb + adbd_cb
        Au = (Wdv * r - Wdw * y) + Au_rot - Au_cor
        Av = (Wdw * x - Wdu * r) + Av_rot + Av_cor
        Aw = (Wdu * y - Wdv * x) + Aw_rot + Aw_cor
        xdd = c * (gu - Au) - (1.0 - c) * r * (Wdv + Wxo_v)
        ydd = c * (gv - Av) + (1.0 - c) * r * (Wdu + Wxo_u)
        # force of the plate on the ball (Newton), plate coordinates
        Ru, Rv, Rw = m * (xdd + Au - gu), m * (ydd + Av - gv), m * (Aw - gw)
        Mu = -(y * Rw) + fy_ez2
        Mv = x * Rw - fx_ez2
        Mw = -(x * Rv - y * Ru) + fx_ez1 - fy_ez0
        Eu = Ju * Wdu + Gu - Mu
        Ev = Jv * Wdv + Gv - Mv
        Ew = Jw * Wdw + Gw - Mw
        # dOmega/dalpha' = (cos b, 0, sin b), dOmega/dbeta' = (0, 1, 0)
        return Eu * cb + Ew * sb, Ev, xdd, ydd

    def rhs(self, X, w):
        T = self._terms(X, w)
        r0 = self._residual(T, 0.0, 0.0)
        r1 = self._residual(T, 1.0, 0.0)
        r2 = self._residual(T, 0.0, 1.0)
        # the plate residual is affine in (alpha'', beta''): solve the 2x2 system
        m11, m21 = r1[0] - r0[0], r1[1] - r0[1]
        m12, m22 = r2[0] - r0[0], r2[1] - r0[1]
        det = m11 * m22 - m12 * m21
        add = (-r0[0] * m22 + r0[1] * m12) / det
        bdd = (-r0[1] * m11 + r0[0] * m21) / det
        xdd = r0[2] + add * (r1[2] - r0[2]) + bdd * (r2[2] - r0[2])
        ydd = r0[3] + add * (r1[3] - r0[3]) + bdd * (r2[3] - r0[3])
        # omega_w' (eq 3.35) holds no accelerations; theta_x = -beta, theta_y = alpha
        return [X[1], xdd, X[3], -bdd, X[5], ydd, X[7], add, T[20]]

    def output(self, X, w):
        x, xd, tx, txd, y, yd, ty, tyd, _ = X
        F_n, F_t = normal_and_tangential(contact_forces_ker_full(self, X, w))
        return [x, y, xd, yd, tx, ty, txd, tyd, F_n, F_t]


__all__ = ["KerFull"]
