"""The contact demand of Rentsch's full model (models/contact.py).

* the plain-Python contact force against the symbolic one (tests/derivations.py,
  Newton's law for the ball centre with the full model's own u'', v''), and that against
  the reaction of the general Newton-Euler solution;
* the normal force against the estimate F_n / m = g cos a cos b - u b'' + v a'' (exact
  when the plate and the ball are at rest relative to each other and beta = 0);
* against the contact forces of the Exudyn multibody plant (its constraint multipliers,
  ``constraint_forces()``; its outputs are the expressions themselves) on smooth motion,
  to 1 % of the ball's weight;
* the rolling limit on a fixed incline: |F_t| = mu F_n exactly at tan(theta) =
  mu (1 + m r^2 / J).
"""

from __future__ import annotations

import math
import random

import pytest
import sympy as sp

import derivations as D
from cosim.models.ball import G, Ball
from cosim.models.contact import (contact_forces_given_accel, friction_demand, normal_force,
                                  rolling_limit_tan)
from cosim.models.rentsch_full import RentschFull, contact_forces_kinematic

BALLS = [Ball(), Ball(m=0.05, r=0.015, hollow=False), Ball(m=0.2, r=0.04, J_override=1.1e-4)]


@pytest.mark.parametrize("ball", BALLS, ids=["hollow", "solid", "J"])
@pytest.mark.parametrize("d", [0.0, 0.07])
def test_matches_the_symbolic_derivation(ball, d):
    f = D.full_contact_rhs(ball.m, ball.r, ball.J, G, d)
    rng = random.Random(7)
    worst = 0.0
    for _ in range(200):
        x = [rng.uniform(-0.2, 0.2) for _ in range(4)] + [rng.uniform(-5, 5)]
        w = [rng.uniform(-0.5, 0.5), rng.uniform(-2, 2), rng.uniform(-20, 20),
             rng.uniform(-0.5, 0.5), rng.uniform(-2, 2), rng.uniform(-20, 20)]
        a = f(x, w)
        b = contact_forces_kinematic(ball, G, d, x, w)
        scale = ball.m * G
        worst = max(worst, max(abs(p - q) for p, q in zip(a, b)) / scale)
        assert normal_force(ball, G, d, x, w) == b[0]
    assert worst <= 1e-12, worst


def test_newton_force_is_the_reaction_of_the_general_solution():
    C = D.full_contact_forces()
    for k, R in zip(("F_u", "F_v", "F_n"), C["R_general"]):
        assert sp.simplify(C[k] - R) == 0


def test_normal_force_has_no_tangential_acceleration():
    """F_n is the same for a rolling and a sliding ball: it contains no u'', v''."""
    ball, x, w = Ball(), (0.03, -0.05, 0.2, -0.1, 3.0), (0.1, 0.5, 4.0, -0.2, 0.3, -6.0)
    a = contact_forces_given_accel(ball, G, 0.0, x, w, 0.0, 0.0)
    b = contact_forces_given_accel(ball, G, 0.0, x, w, 5.0, -7.0)
    assert a[0] == b[0] and a[1] != b[1] and a[2] != b[2]


def test_estimate_of_the_issue():
    """F_n - m (g cos a cos b - u b'' + (v + d) a'') vanishes with all rates zero and
    beta = 0 (the estimate drops only velocity terms and a'' (v + d)(cos b - 1))."""
    C = D.full_contact_forces()
    diff = C["F_n"] - C["F_n_estimate"]
    zero_rates = {D.ad: 0, D.bd: 0, D.ud: 0, D.vd: 0}
    assert sp.simplify(diff.subs(zero_rates).subs(D.b, 0)) == 0
    assert sp.simplify(diff.subs(zero_rates)) != 0       # not exact for beta != 0
    # and numerically on the printed form with d = 0
    ball = Ball()
    x, w = (0.04, -0.06, 0.0, 0.0, 0.0), (0.2, 0.0, 3.0, 0.0, 0.0, -4.0)
    est = ball.m * (G * math.cos(0.2) - 0.04 * -4.0 + -0.06 * 3.0)
    assert abs(normal_force(ball, G, 0.0, x, w) - est) <= 1e-15


def test_rolling_limit_on_a_fixed_incline():
    for ball in BALLS:
        mu = 0.3
        theta = math.atan(rolling_limit_tan(ball, mu))
        w = (0.0, 0.0, 0.0, theta, 0.0, 0.0)
        F_n, F_u, F_v = contact_forces_kinematic(ball, G, 0.0, (0.01, 0.02, 0, 0, 0), w)
        assert abs(F_n - ball.m * G * math.cos(theta)) <= 1e-15
        assert abs(friction_demand(F_n, F_u, F_v) - mu) <= 1e-13
        assert F_u < 0.0 and F_v == 0.0          # friction holds the ball back, up the slope
    assert friction_demand(-1e-3, 0.0, 0.0) == math.inf


def test_against_the_exudyn_constraint_forces():
    """Smooth two-axis sines for 3 s: Exudyn's multipliers against the expressions on its
    state, with the plate motion it integrated over the tick (the Taylor polynomial of
    the held inputs at the tick's end)."""
    pytest.importorskip("exudyn")
    from cosim.models.exudyn import make_exudyn_plant
    ball, H = Ball(), 1e-3
    A, wa, wb = 0.05, 2 * math.pi * 0.5, 2 * math.pi * 0.65

    def inputs(t):
        return [A * math.sin(wa * t), A * wa * math.cos(wa * t), -A * wa * wa * math.sin(wa * t),
                A * math.sin(wb * t), A * wb * math.cos(wb * t), -A * wb * wb * math.sin(wb * t)]
    names = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")
    p = make_exudyn_plant({"u0": 0.02, "v0": -0.03}, initial_inputs=dict(zip(names, inputs(0))))
    p.setup(H)
    o = {n: i for i, n in enumerate(p.outputs)}
    worst = 0.0
    for k in range(3000):
        w = inputs(k * H)
        p.set_inputs(w)
        p.do_step(k, 1)
        y = p.get_outputs()
        x = [y[o[n]] for n in ("u", "v", "u_dot", "v_dot", "omega_w")]
        we = [y[o["alpha"]], y[o["alpha_dot"]], w[2], y[o["beta"]], y[o["beta_dot"]], w[5]]
        F = contact_forces_kinematic(ball, G, 0.0, x, we)
        # the solver's multipliers (the plant's outputs are this very expression)
        worst = max(worst, max(abs(a - b) for a, b in zip(F, p.constraint_forces())))
    p.terminate()
    assert worst <= 0.01 * ball.m * G, worst


def test_simpler_models_on_their_own_accelerations():
    """given u'', v'' of the full model itself, the general form is the full model's."""
    ball, d = Ball(), 0.02
    x, w = (0.03, -0.05, 0.2, -0.1, 3.0), (0.1, 0.5, 4.0, -0.2, 0.3, -6.0)
    _, _, udd, vdd, _ = RentschFull(ball=ball, d=d).rhs(list(x), list(w))
    assert contact_forces_given_accel(ball, G, d, x, w, udd, vdd) == \
        contact_forces_kinematic(ball, G, d, x, w)


@pytest.mark.parametrize("height", [None, 0.0])
def test_given_accelerations_match_the_symbolic_newton_law(height):
    ball, d = Ball(m=0.085, r=0.025, hollow=False), 0.01
    f = D.contact_general_rhs(ball.m, ball.r if height is None else height, G, d)
    rng = random.Random(3)
    worst = 0.0
    for _ in range(100):
        x = [rng.uniform(-0.2, 0.2) for _ in range(4)]
        acc = [rng.uniform(-3, 3) for _ in range(2)]
        w = [rng.uniform(-0.5, 0.5), rng.uniform(-2, 2), rng.uniform(-20, 20),
             rng.uniform(-0.5, 0.5), rng.uniform(-2, 2), rng.uniform(-20, 20)]
        a = f(x, acc, w)
        b = contact_forces_given_accel(ball, G, d, x + [0.0], w, *acc, height=height)
        worst = max(worst, max(abs(p - q) for p, q in zip(a, b)) / (ball.m * G))
    assert worst <= 1e-12, worst


@pytest.mark.parametrize("r", [1e-3, 0.025])
def test_ker_type_against_the_force_driven_exudyn_plant(r):
    """Ker's coupled model's own accelerations at the multibody plant's state and forces
    (a PD law turning the plate on 0.02 rad sines, 3 s) against the plant's constraint
    forces: the O(r) terms Ker's eq 5 drops and its small angles stay below 1 % of the
    ball's weight."""
    pytest.importorskip("exudyn")
    from cosim.models.contact import contact_forces_ker
    from cosim.models.exudyn import make_exudyn_ker_plant
    from cosim.models.ker import KerCoupled, KerParams
    H, A, fx, fy = 1e-3, 0.02, 0.5, 0.35
    ball = Ball(m=0.085, r=r, hollow=False)
    c = ball.c
    ic = {"u0": -0.03, "v0": 0.02, "u_dot0": c * G * A / (2 * math.pi * fx),
          "v_dot0": c * G * A / (2 * math.pi * fy)}
    p = make_exudyn_ker_plant({"ball.m": ball.m, "ball.r": r, "ball.hollow": False, **ic})
    p.setup(H)
    o = {n: i for i, n in enumerate(p.outputs)}
    model, P = KerCoupled(ball=ball), KerParams()
    Jx, Jy, wn, z = P.J_px + ball.J, P.J_py + ball.J, 60.0, 0.7
    y = p.get_outputs()
    worst = 0.0
    for k in range(3000):
        rx, ry = A * math.sin(2 * math.pi * fx * k * H), A * math.sin(2 * math.pi * fy * k * H)
        tx, ty = y[o["theta_x"]], y[o["theta_y"]]
        txd, tyd = y[o["theta_x_dot"]], y[o["theta_y_dot"]]
        F = [Jx * (wn * wn * (rx - tx) - 2 * z * wn * txd) / P.a1,
             Jy * (wn * wn * (ry - ty) - 2 * z * wn * tyd) / P.b2]
        p.set_inputs(F)
        p.do_step(k, 1)
        y = p.get_outputs()
        X = [y[o[n]] for n in ("u", "u_dot", "theta_x", "theta_x_dot", "v", "v_dot",
                               "theta_y", "theta_y_dot")]
        Fk = contact_forces_ker(model, X, F)
        # against the solver's multipliers (the plant's outputs are KerFull's expression)
        worst = max(worst, max(abs(a - b) for a, b in zip(Fk, p.constraint_forces())))
    p.terminate()
    assert worst <= 0.01 * ball.m * G, worst
