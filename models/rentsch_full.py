"""Rentsch's full ball-on-plate model with spin (Rentsch 1998, §3.2, eq 3.50/3.51).

Frames (Rentsch eq 3.16-3.19): the plate turns by alpha about the fixed x axis, then by
beta about the turned v axis, T = T_alpha T_beta. The ball centre sits at w = r above
the plate surface; the rotation centre lies in the plate surface at distance d from the
plate origin along v (so the centre is at rho = (u, v + d, r) in plate coordinates).

Derivation (redone here, not copied from the printed matrices; see docs/seed-errata.md):
in plate coordinates, with Omega = (alpha' cos b, beta', alpha' sin b) (eq 3.25),

* Newton (eq 3.31):  m (u'', v'', 0) + m A = m g_p + R,
  A = Omega' x rho + Omega x (Omega x rho) + 2 Omega x rho'_rel,  g_p = T^-1 (0, 0, -g);
* Euler  (eq 3.34):  J (omega' + Omega x omega) = -r e_w x R;
* no slip (eq 3.40): u' = r (omega_v - Omega_v),  v' = -r (omega_u - Omega_u).

Eliminating the reaction R (the step of eq 3.47-3.50) gives, with c = m r^2/(m r^2 + J),

    u'' = c (g_u - A_u) - (1 - c) r (Omega'_v + (Omega x omega)_v)
    v'' = c (g_v - A_v) + (1 - c) r (Omega'_u + (Omega x omega)_u)
    omega_w' = Omega_v omega_u - Omega_u omega_v            (eq 3.35; 3.36 misprinted)

omega_u, omega_v are not integrated: the no-slip constraint fixes them from u', v', so
the state is the minimal one, x = (u, v, u', v', omega_w), and the constraint cannot
drift. With beta = 0 the v equation is the beam eq 3.12 (Rentsch p. 23, eq 3.52).

Inputs: alpha, alpha_dot, alpha_ddot, beta, beta_dot, beta_ddot (rad, rad/s, rad/s^2).
Outputs: u, v (m), u_dot, v_dot (m/s), omega_u, omega_v, omega_w (rad/s, absolute
angular velocity of the ball in plate coordinates), F_n (N, normal force of the plate on
the ball, positive pressing) and F_t (N, magnitude of the tangential force): the reaction
R of Newton's law above, R = m (rho'' + A) - m g_p (eq 3.31 solved for R), with this
model's own u'', v'' -- an expression of state and input, computed in the same pass as the
derivatives (``rhs(x, w, forces=True)``, term for term models/contact.py's
``contact_forces_kinematic``; derived in tests/derivations.py, ``full_contact_forces``).
Initial state: u0, v0, u_dot0, v_dot0 relative to the plate (default 0) and
omega_w0, the spin relative to the plate's own normal rate (default 0): by default the
ball rests on the plate and turns with it.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Sequence

from .ball import Ball, G
from .base import KINEMATIC_INPUTS, PlantModel
from .contact import normal_and_tangential, reaction, state_tuple

__all__ = ["RentschFull", "contact_forces_kinematic", "kinematic_reaction"]


def plate_rates(a, ad, add, b, bd, bdd):
    """Omega and dOmega/dt of the plate in plate coordinates (Rentsch eq 3.25, 3.26)."""
    sb, cb = math.sin(b), math.cos(b)
    W = (ad * cb, bd, ad * sb)
    Wd = (add * cb - ad * bd * sb, bdd, add * sb + ad * bd * cb)
    return W, Wd


class RentschFull(PlantModel):
    name = "full"
    inputs = KINEMATIC_INPUTS
    states = ("u", "v", "u_dot", "v_dot", "omega_w")
    outputs = ("u", "v", "u_dot", "v_dot", "omega_u", "omega_v", "omega_w", "F_n", "F_t")
    IC = ("u0", "v0", "u_dot0", "v_dot0", "omega_w0")

    def __init__(self, ball: Ball = Ball(), d: float = 0.0, g: float = G,
                 half_sizes: tuple[float, float] | None = None):
        self.ball, self.d, self.g, self.half_sizes = ball, float(d), float(g), half_sizes
        self._c = ball.c

    def initial_state(self, ic, w0):
        ic = self._ic(ic, self.IC, self.name)
        (Wu, Wv, Ww), _ = plate_rates(*w0)
        return [ic["u0"], ic["v0"], ic["u_dot0"], ic["v_dot0"], Ww + ic["omega_w0"]]

    def rhs(self, x, w, forces: bool = False):
        """dx/dt; with ``forces``, also (omega_u, omega_v) and the reaction (F_n, F_u,
        F_v) from the same terms (what :meth:`output` reports, without a second pass)."""
        u, v, ud, vd, ow = x
        a, ad, add, b, bd, bdd = w
        r, g, c = self.ball.r, self.g, self._c
        sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
        Wu, Wv, Ww = ad * cb, bd, ad * sb
        Wdu, Wdv, Wdw = add * cb - ad * bd * sb, bdd, add * sb + ad * bd * cb
        py = v + self.d
        # Omega x rho, rho = (u, v + d, r)
        c1 = Wv * r - Ww * py
        c2 = Ww * u - Wu * r
        c3 = Wu * py - Wv * u
        Au = (Wdv * r - Wdw * py) + (Wv * c3 - Ww * c2) - 2.0 * Ww * vd
        Av = (Wdw * u - Wdu * r) + (Ww * c1 - Wu * c3) + 2.0 * Ww * ud
        ou = Wu - vd / r
        ov = Wv + ud / r
        Wxo_u = Wv * ow - Ww * ov
        Wxo_v = Ww * ou - Wu * ow
        gu, gv = g * ca * sb, -g * sa        # g_p = T^-1 (0, 0, -g)
        udd = c * (gu - Au) - (1.0 - c) * r * (Wdv + Wxo_v)
        vdd = c * (gv - Av) + (1.0 - c) * r * (Wdu + Wxo_u)
        dx = [ud, vd, udd, vdd, Wv * ou - Wu * ov]
        if not forces:
            return dx
        # the reaction (models/contact.py's contact_forces_given_accel) on the terms
        # above: A_w and g_w as _frame_terms and gravity_plate write them, the same bits
        Aw = (Wdu * py - Wdv * u) + (Wu * c2 - Wv * c1) + 2.0 * (Wu * vd - Wv * ud)
        return dx, ou, ov, reaction(self.ball.m, (Au, Av, Aw), (gu, gv, -g * ca * cb),
                                    udd, vdd)

    def output(self, x, w, F=None):
        """The state, (omega_u, omega_v) and (F_n, F_t); ``F``, the contact force where it
        is known (the compiled twin's, models/compiled.py: the same bits)."""
        if F is None:
            _, ou, ov, F = self.rhs(x, w, forces=True)
        else:   # eq 3.40 as rhs writes it: ou = Wu - v'/r, ov = Wv + u'/r
            r = self.ball.r
            ou, ov = w[1] * math.cos(w[3]) - x[3] / r, w[4] + x[2] / r
        F_n, F_t = normal_and_tangential(F)
        return [x[0], x[1], x[2], x[3], ou, ov, x[4], F_n, F_t]


@lru_cache(maxsize=64)
def _full(ball, d, g):
    # the model object is a few attributes; cached because the plant calls this per step
    return RentschFull(ball=ball, d=d, g=g)


def contact_forces_kinematic(ball: Ball, g: float = G, d: float = 0.0, state=(0, 0, 0, 0, 0),
                             inputs: Sequence[float] = (0, 0, 0, 0, 0, 0)):
    """(F_n, F_u, F_v) (N) of Rentsch's full model: the force of the plate on the rolling
    ball in plate axes, with u'', v'' from the model's own equations (eq 3.50/3.51 as
    derived in models/rentsch_full.py). ``state`` = (u, v, u_dot, v_dot, omega_w),
    omega_w the absolute spin in plate axes (as RentschFull's state)."""
    x = state_tuple(state)
    w = inputs
    if len(w) != 6:
        raise ValueError(f"inputs: expected the 6 kinematic inputs, got {len(w)}")
    # the model's derivatives and its reaction in one pass: contact_forces_given_accel on
    # its own u'', v'', term for term (RentschFull.rhs)
    return _full(ball, float(d), float(g)).rhs(x, w, forces=True)[3]


def kinematic_reaction(ball: Ball, g: float = G, d: float = 0.0):
    """:func:`contact_forces_kinematic` for one ball, g and d, bound once: a function
    (state, inputs) -> (F_n, F_u, F_v) for a plant that calls it every step, with
    ``state`` a tuple (u, v, u_dot, v_dot, omega_w) of floats and the 6 ``inputs`` (not
    checked). The same bits as contact_forces_kinematic."""
    rhs = _full(ball, float(d), float(g)).rhs
    return lambda state, inputs: rhs(state, inputs, True)[3]
