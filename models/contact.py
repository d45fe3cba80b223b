"""Contact demand: the force the plate must exert on a ball that rolls without slip.

Every model of the hierarchy keeps the ball on the plate and rolling. Whether that is
physically possible follows from the force the contact has to carry, which is an
expression of the model's state and inputs (no Lagrange multiplier, so nothing rings
after an acceleration jump of the inputs):

    F = m a_centre - m g_vec                      (Newton for the ball centre; Rentsch eq 3.31)

in plate axes (u, v, w), with the centre at rho = (u, v + d, r) and (Rentsch eq 3.28)

    a_centre = rho'' + Omega' x rho + Omega x (Omega x rho) + 2 Omega x rho',
    g_p = T^-1 (0, 0, -g) = g (cos a sin b, -sin a, -cos a cos b),

Omega = (alpha' cos b, beta', alpha' sin b) (eq 3.25). The normal component F_n = F_w
(positive: the plate pushes the ball) contains no u'', v'':

    F_n / m = g cos a cos b + (Omega' x rho + Omega x (Omega x rho) + 2 Omega x rho')_w
            = g cos a cos b - u beta'' + (v + d) alpha'' cos b + ...   (velocity terms)

so it is the normal force of a sliding ball as well. The tangential components use the
model's own u'', v''. The ball lifts off where F_n < 0 and slides where
|F_t| = sqrt(F_u^2 + F_v^2) > mu F_n. The expressions are checked against the symbolic
derivation ``full_contact_forces`` of tests/derivations.py and against the Exudyn constraint
multipliers (tests/unit/models/test_contact_demand.py).

Functions (plain floats; ``state`` is a dict with the keys u, v, u_dot, v_dot and
omega_w, or a sequence in that order; ``inputs`` are the six kinematic inputs alpha,
alpha_dot, alpha_ddot, beta, beta_dot, beta_ddot):

* :func:`cosim.models.rentsch_full.contact_forces_kinematic` -- Rentsch's full model
  (rolling, spin included), which lives with the model it evaluates;
  :func:`~cosim.models.rentsch_full.kinematic_reaction` binds it to one ball for a
  plant's step loop;
* :func:`contact_forces_given_accel` -- the same Newton law with u'', v'' supplied, for a
  simpler model to evaluate on its own state and accelerations (the reduced and beam
  models: pass their u'', v''; the ball is then still assumed at height r, as in the full
  model -- say so where used);
* :func:`contact_forces_ker` -- Ker's force-driven models (KerCoupled, KerDecoupled) on
  their own state and forces: their accelerations in the same Newton law, the centre in
  the plate plane as in Ker's eq 5;
* :func:`contact_forces_ker_full` -- the same for :class:`~cosim.models.ker_full.KerFull`
  (the centre r above the plate, the spin in its state);
* :func:`friction_demand` -- |F_t| / F_n while F_n > 0, else inf.

Every plant outputs F_n and F_t = |(F_u, F_v)| from these (the models' ``output``, the
FMUs' C twins in models/fmu/common/model.h, the Exudyn plants on their own state).
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

from cosim.core.errors import ConfigurationError
from cosim.core.settings import parse_float

from .ball import Ball

STATE_KEYS = ("u", "v", "u_dot", "v_dot", "omega_w")

#: default Coulomb friction coefficient of the contact (issue "contact": contact.mu)
MU_DEFAULT = 0.4
#: default coefficient of restitution (contact.restitution)
RESTITUTION_DEFAULT = 0.5


#: the settings key of the friction coefficient, taken by every registered plant
MU_KEY = "contact.mu"


def parse_contact_mu(value, component: str = "plant") -> float:
    """The Coulomb coefficient of ``contact.mu`` (a number or its text, >= 0; ``inf``:
    the ball never slides). Every plant takes it: ``exudyn-contact`` slides with it, the
    others expose it as ``contact_mu`` for the run summaries' slip time.

    Raises
    ------
    ConfigurationError
        for a value that is not a number or is negative.
    """
    mu = parse_float(MU_KEY, value, component)
    if not mu >= 0.0:
        raise ConfigurationError(component, f"{MU_KEY}={mu!r}", variable=MU_KEY,
                                 expected="a friction coefficient >= 0 (inf: no sliding)")
    return mu


def state_tuple(state):
    """``state`` (a dict with STATE_KEYS, or 4 or 5 numbers) as (u, v, u_dot, v_dot,
    omega_w)."""
    # the fast paths: a plant calls this every step, with its own state (the models of
    # four states have no spin)
    if type(state) in (list, tuple):
        n = len(state)
        if n == 5:
            return state
        if n == 4:
            return float(state[0]), float(state[1]), float(state[2]), float(state[3]), 0.0
    if isinstance(state, Mapping):
        return tuple(float(state.get(k, 0.0)) for k in STATE_KEYS)
    s = tuple(float(x) for x in state)
    if len(s) == 4:
        return s + (0.0,)
    if len(s) != 5:
        raise ValueError(f"state: expected (u, v, u_dot, v_dot[, omega_w]), got {len(s)} values")
    return s


def _frame_terms(u, v, ud, vd, w, r, d):
    """(a_u, a_v, a_w) = Omega' x rho + Omega x (Omega x rho) + 2 Omega x rho' (eq 3.28
    without rho''), and the plate rates (Omega, Omega')."""
    a, ad, add, b, bd, bdd = w
    sb, cb = math.sin(b), math.cos(b)
    Wu, Wv, Ww = ad * cb, bd, ad * sb
    Wdu, Wdv, Wdw = add * cb - ad * bd * sb, bdd, add * sb + ad * bd * cb
    py = v + d
    c1 = Wv * r - Ww * py          # Omega x rho
    c2 = Ww * u - Wu * r
    c3 = Wu * py - Wv * u
    Au = (Wdv * r - Wdw * py) + (Wv * c3 - Ww * c2) - 2.0 * Ww * vd
    Av = (Wdw * u - Wdu * r) + (Ww * c1 - Wu * c3) + 2.0 * Ww * ud
    Aw = (Wdu * py - Wdv * u) + (Wu * c2 - Wv * c1) + 2.0 * (Wu * vd - Wv * ud)
    return Au, Av, Aw


def gravity_plate(g, w):
    """g_p = T^-1 (0, 0, -g) in plate axes (Rentsch eq 3.31's gravity term)."""
    a, b = w[0], w[3]
    ca = math.cos(a)
    return (g * ca * math.sin(b), -g * math.sin(a), -g * ca * math.cos(b))


def normal_force(ball: Ball, g: float, d: float, state, inputs: Sequence[float]) -> float:
    """F_n = m (a_centre - g_p)_w (N), the normal force a ball at height r needs to stay on
    the plate, rolling or sliding (it does not depend on u'', v'')."""
    u, v, ud, vd, _ = state_tuple(state)
    _, _, Aw = _frame_terms(u, v, ud, vd, inputs, ball.r, d)
    return ball.m * (Aw - gravity_plate(g, inputs)[2])


def contact_forces_given_accel(ball: Ball, g: float, d: float, state, inputs: Sequence[float],
                               u_ddot: float, v_ddot: float, height: float | None = None):
    """(F_n, F_u, F_v) = m (a_centre - g_p) in plate axes for given u'', v'' (N).
    ``height``: of the centre above the plate surface (default r; 0 for models that put
    the centre in the plate plane, as Ker's eq 5)."""
    u, v, ud, vd, _ = state_tuple(state)
    A = _frame_terms(u, v, ud, vd, inputs, ball.r if height is None else height, d)
    return reaction(ball.m, A, gravity_plate(g, inputs), u_ddot, v_ddot)


def reaction(m: float, A, g_p, u_ddot: float, v_ddot: float):
    """(F_n, F_u, F_v) = m (rho'' + A) - m g_p (Rentsch eq 3.31 solved for the reaction)
    from the frame terms ``A`` = (A_u, A_v, A_w) and gravity ``g_p`` in plate axes."""
    Au, Av, Aw = A
    gu, gv, gw = g_p
    return m * (Aw - gw), m * (u_ddot + Au - gu), m * (v_ddot + Av - gv)


def ker_plate_inputs(X, accel):
    """Ker's plate angles as Rentsch's gimbal: theta_y about the fixed x axis is alpha,
    theta_x about the turned y axis is -beta (the plate height at (x, y) is then
    x sin(theta_x) cos(theta_y) + y sin(theta_y), Ker's x sin th_x + y sin th_y to second
    order; the convention of the force-driven Exudyn plant)."""
    x, xd, tx, txd, y, yd, ty, tyd = X
    txdd, tydd = accel
    return (ty, tyd, tydd, -tx, -txd, -txdd)


def contact_forces_ker(model, X: Sequence[float], forces: Sequence[float]):
    """(F_n, F_u, F_v) (N, plate axes u = x, v = y) that Ker's plant model ``model``
    (``KerCoupled`` or ``KerDecoupled``) implies at state X = (x, x', th_x, th_x', y, y',
    th_y, th_y') under the actuator forces (F1, F2): its own x'', y'', th_x'', th_y''
    (eq 7-11) in Newton's law for the ball centre, which Ker's eq 5 puts in the plate
    plane (centre height 0, as the model's kinetic energy does)."""
    d = model.rhs(list(X), list(forces))
    w = ker_plate_inputs(X, (d[3], d[7]))
    state = (X[0], X[4], X[1], X[5], 0.0)
    return contact_forces_given_accel(model.ball, model.g, 0.0, state, w, d[1], d[5],
                                      height=0.0)


def contact_forces_ker_full(model, X: Sequence[float], forces: Sequence[float]):
    """(F_n, F_u, F_v) (N, plate axes u = x, v = y) of :class:`~cosim.models.ker_full.KerFull`
    at state X = (x, x', th_x, th_x', y, y', th_y, th_y', omega_w) under (F1, F2): the
    coupled system's own x'', y'', th_x'', th_y'' (its rhs) in Newton's law for the ball
    centre r above the plate (Rentsch eq 3.31; the force ``KerFull._residual`` puts on the
    plate), alpha = th_y, beta = -th_x."""
    d = model.rhs(list(X), list(forces))
    w = ker_plate_inputs(X[:8], (d[3], d[7]))
    state = (X[0], X[4], X[1], X[5], X[8])
    return contact_forces_given_accel(model.ball, model.g, 0.0, state, w, d[1], d[5])


def normal_and_tangential(F) -> tuple[float, float]:
    """(F_n, |F_t|) of a force (F_n, F_u, F_v): the two contact outputs every plant has."""
    return F[0], math.hypot(F[1], F[2])


def tangential_magnitude(F_u: float, F_v: float) -> float:
    return math.hypot(F_u, F_v)


def friction_demand(F_n: float, F_u: float, F_v: float) -> float:
    """|F_t| / F_n while the plate pushes (F_n > 0); inf where it would have to pull."""
    if not F_n > 0.0:
        return math.inf
    return math.hypot(F_u, F_v) / F_n


def rolling_limit_tan(ball: Ball, mu: float) -> float:
    """tan(theta) of the steepest fixed incline on which the ball still rolls:
    mu (1 + m r^2 / J) (rolling needs F_t = m g sin(theta) J / (J + m r^2) <= mu m g cos)."""
    return mu * (1.0 + ball.m * ball.r ** 2 / ball.J)


__all__ = ["contact_forces_given_accel",
           "normal_force", "contact_forces_ker", "contact_forces_ker_full", "ker_plate_inputs",
           "normal_and_tangential", "reaction", "state_tuple",
           "gravity_plate", "friction_demand", "tangential_magnitude", "rolling_limit_tan",
           "MU_DEFAULT", "MU_KEY", "parse_contact_mu", "RESTITUTION_DEFAULT", "STATE_KEYS"]
