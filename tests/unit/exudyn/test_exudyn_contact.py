"""Checks of the unilateral-contact multibody plant ``exudyn-contact`` (models/exudyn/contact.py).

Closed forms (the plant is driven tick by tick with exact plate motion):

* free flight: a ball at rest on a plate whose surface under it accelerates away at more
  than g follows the parabola; gap(t) = n(t).c(t) - r in closed form;
* sliding down a fixed incline steeper than the rolling limit tan(theta) > mu (1 + m r^2/J):
  u(t) = g (sin theta - mu cos theta) t^2 / 2, spin-up rate mu F_n r / J;
* rolling below the limit: u(t) = c g sin(theta) t^2 / 2 (Rentsch eq 3.50 on a fixed plate);
* bouncing on a level plate at rest: successive apex heights in the ratio e^2, no energy
  gained over 10 s, the ball at rest at the end;
* lift-off in the tick where the ``exudyn`` plant's normal force crosses zero;
* while it rolls, the same ball positions as the ``exudyn`` plant.
"""

from __future__ import annotations

import math

import pytest

pytest.importorskip("exudyn")

from cosim.core.errors import ConfigurationError  # noqa: E402
from cosim.models.plate import BallOffPlate  # noqa: E402
from cosim.models.ball import G, Ball  # noqa: E402
from cosim.models.contact import rolling_limit_tan  # noqa: E402
from cosim.models.rentsch_full import contact_forces_kinematic  # noqa: E402
from cosim.models.exudyn import make_exudyn_plant  # noqa: E402
from cosim.models.exudyn.contact import (CONTACT_OUTPUTS, FLY, ROLL, SLIDE,  # noqa: E402
                                         make_exudyn_contact_plant)

H = 1e-3
NAMES = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")
IX = {k: i for i, k in enumerate(CONTACT_OUTPUTS)}


def drive(plant, inputs, n, each=None):
    """Step ``plant`` n ticks with inputs(t) (the 6 kinematic inputs at t); rows of outputs
    at t = 0, h, ..., n h. ``each(k, plant)`` is called after every tick."""
    plant.setup(H)
    rows = []
    for k in range(n):
        plant.set_inputs(inputs(k * H))
        plant.do_step(k, 1)
        if k == 0:
            rows.append(None)          # outputs at t = 0 come from the rebuilt system
        rows.append(list(plant.get_outputs()))
        if each is not None:
            each(k, plant)
    plant.terminate()
    return rows


def init_inputs(inputs):
    return dict(zip(NAMES, inputs(0.0)))


def test_free_flight_follows_the_parabola():
    """alpha = A t^2/2 with A = -300 rad/s^2: at v = 0.1 m the surface drops at 30 m/s^2."""
    A, v0, r = -300.0, 0.1, Ball().r
    inputs = lambda t: (0.5 * A * t * t, A * t, A, 0.0, 0.0, 0.0)  # noqa: E731
    # the plate would have to pull at once: the full model's own contact force
    F_n0, _, _ = contact_forces_kinematic(Ball(), G, 0.0, (0, v0, 0, 0, 0), inputs(0.0))
    assert F_n0 < 0.0
    p = make_exudyn_contact_plant({"v0": v0}, initial_inputs=init_inputs(inputs))
    rows = drive(p, inputs, 60)
    worst = 0.0
    for k, y in enumerate(rows[1:], start=1):
        t = k * H
        a = 0.5 * A * t * t
        # centre at (0, v0, r) - g t^2/2 e_z; the plate normal (0, -sin a, cos a)
        gap = -math.sin(a) * v0 + math.cos(a) * (r - 0.5 * G * t * t) - r
        worst = max(worst, abs(y[IX["gap"]] - gap))
        assert y[IX["F_n"]] == 0.0
    assert p.phase == FLY and [e[2] for e in p.events] == [FLY]
    assert rows[-1][IX["gap"]] > 0.02
    assert worst <= 1e-6, worst


@pytest.mark.parametrize("ball", [Ball(), Ball(m=0.05, r=0.015, hollow=False)],
                         ids=["hollow", "solid"])
def test_sliding_down_a_steep_incline(ball):
    mu = 0.1
    theta = math.atan(1.25 * rolling_limit_tan(ball, mu))      # 25 % past the limit
    inputs = lambda t: (0.0, 0.0, 0.0, theta, 0.0, 0.0)  # noqa: E731
    p = make_exudyn_contact_plant({"ball.m": ball.m, "ball.r": ball.r,
                                   "ball.hollow": ball.hollow, "contact.mu": mu},
                                  initial_inputs=init_inputs(inputs))
    n = 500
    rows = drive(p, inputs, n)
    F_n = ball.m * G * math.cos(theta)
    acc = G * (math.sin(theta) - mu * math.cos(theta))
    spin_rate = mu * F_n * ball.r / ball.J
    eu = es = ef = 0.0
    for k, y in enumerate(rows[1:], start=1):
        t = k * H
        eu = max(eu, abs(y[IX["u"]] - 0.5 * acc * t * t))
        es = max(es, abs(y[IX["omega_v"]] - spin_rate * t))
        ef = max(ef, abs(y[IX["F_n"]] - F_n), abs(y[IX["F_u"]] + mu * F_n))
        assert y[IX["slip_speed"]] > 0.0
    assert p.phase == SLIDE
    assert eu <= 1e-9 and es <= 1e-7 * spin_rate and ef <= 1e-9 * F_n, (eu, es, ef)


def test_rolling_below_the_limit():
    ball, mu = Ball(), 0.4
    theta = math.atan(0.8 * rolling_limit_tan(ball, mu))
    inputs = lambda t: (0.0, 0.0, 0.0, theta, 0.0, 0.0)  # noqa: E731
    p = make_exudyn_contact_plant({"contact.mu": mu}, initial_inputs=init_inputs(inputs))
    rows = drive(p, inputs, 500)
    acc = ball.c * G * math.sin(theta)
    eu = max(abs(y[IX["u"]] - 0.5 * acc * (k * H) ** 2) for k, y in enumerate(rows) if y)
    slip = max(y[IX["slip_speed"]] for y in rows if y)
    assert p.phase == ROLL and len(p.events) == 1
    assert eu <= 1e-9 and slip <= 1e-9, (eu, slip)


def test_bouncing_on_a_level_plate():
    ball, e, h0 = Ball(), 0.5, 0.05
    inputs = lambda t: (0.0,) * 6  # noqa: E731
    p = make_exudyn_contact_plant({"gap0": h0, "contact.restitution": e})
    samples = []     # (t, phase, apex estimate, energy)

    def each(k, plant):
        s = plant._sys
        z, vz = s.q[2] - ball.r, s.v[2]
        energy = (0.5 * ball.m * sum(x * x for x in s.v[:3])
                  + 0.5 * ball.J * sum(x * x for x in s.v[3:]) + ball.m * G * z)
        samples.append(((k + 1) * H, plant.phase, z + vz * vz / (2 * G), energy))

    drive(p, inputs, 10000, each)
    impacts = [t for t, a, b in p.events if b == "impact"]
    assert len(impacts) >= 4
    # apex of each flight: every sample between two impacts gives the same one
    apexes = []
    for lo, hi in zip([0.0] + impacts, impacts):
        seg = [a for t, ph, a, _ in samples if lo < t < hi and ph == FLY]
        if seg:
            assert max(seg) - min(seg) <= 1e-12
            apexes.append(seg[0])
    assert abs(apexes[0] - h0) <= 1e-12
    ratios = [b / a for a, b in zip(apexes, apexes[1:])]
    assert all(abs(q / e ** 2 - 1.0) <= 1e-9 for q in ratios), ratios
    E = [s[3] for s in samples]
    E0 = ball.m * G * h0
    assert max(E[i + 1] - E[i] for i in range(len(E) - 1)) <= 1e-12 * E0
    assert p.phase == ROLL and abs(E[-1]) <= 1e-9 * E0
    assert samples[-1][0] > impacts[-1] + 5.0        # at rest for the last seconds


def sine_plate(A, f):
    w = 2 * math.pi * f
    return lambda t: (A * math.sin(w * t), A * w * math.cos(w * t), -A * w * w * math.sin(w * t),
                      0.0, 0.0, 0.0)


def test_lift_off_in_the_tick_where_the_constraint_force_crosses_zero():
    """A 8 Hz, 0.05 rad sine: at v = 0.1 m the plate's acceleration exceeds g."""
    inputs = sine_plate(0.05, 8.0)
    prm = {"v0": 0.1}
    glued = drive(make_exudyn_plant(prm, initial_inputs=init_inputs(inputs)), inputs, 60)

    def F_n(k):
        # the glued plant's normal force from its own motion at t_k, with the inputs
        # delivered at t_k (its multiplier rings from tick to tick here: +-0.1 N)
        y = glued[k]
        x = [y[IX[n]] for n in ("u", "v", "u_dot", "v_dot", "omega_w")]
        return contact_forces_kinematic(Ball(), G, 0.0, x, inputs(k * H))[0]
    k_cross = next(k for k in range(1, 61) if F_n(k) <= 0.0)
    assert F_n(k_cross - 1) > 0.0 and 10 < k_cross < 30
    p = make_exudyn_contact_plant({**prm, "contact.mu": "inf"},
                                  initial_inputs=init_inputs(inputs))
    rows = drive(p, inputs, 60)
    (t_lift,) = [t for t, a, b in p.events if b == FLY]
    assert (k_cross - 1) * H < t_lift <= k_cross * H, (t_lift, k_cross)
    # glued until then: the same ball as the constraint plant
    for y, z in zip(rows[1:k_cross], glued[1:k_cross]):
        assert abs(y[0] - z[0]) + abs(y[1] - z[1]) <= 1e-12
    assert rows[k_cross + 1][IX["gap"]] > 0.0 and rows[-1][IX["gap"]] > 1e-4
    # with the default mu (sliding possible) it is airborne in the same tick at the latest
    p = make_exudyn_contact_plant(prm, initial_inputs=init_inputs(inputs))
    drive(p, inputs, 60)
    t_fly = next(t for t, a, b in p.events if b == FLY)
    assert t_fly <= k_cross * H, p.events


def test_agrees_with_exudyn_while_it_rolls():
    """Smooth two-axis sines (0.05 rad at 0.5 and 0.65 Hz) for 3 s: the ball never needs
    more than mu F_n, and the two plants give the same ball."""
    A, wa, wb = 0.05, 2 * math.pi * 0.5, 2 * math.pi * 0.65

    def inputs(t):
        return (A * math.sin(wa * t), A * wa * math.cos(wa * t), -A * wa * wa * math.sin(wa * t),
                A * math.sin(wb * t), A * wb * math.cos(wb * t), -A * wb * wb * math.sin(wb * t))
    prm = {"u0": 0.02, "v0": -0.03}
    a = drive(make_exudyn_plant(prm, initial_inputs=init_inputs(inputs)), inputs, 3000)
    p = make_exudyn_contact_plant(prm, initial_inputs=init_inputs(inputs))
    b = drive(p, inputs, 3000)
    assert p.phase == ROLL and len(p.events) == 1
    pos = max(max(abs(y[0] - z[0]), abs(y[1] - z[1])) for y, z in zip(a[1:], b[1:]))
    # the contact force: both from their own motion (the full model's expression)
    force = max(abs(y[i] - z[i]) for y, z in zip(a[1:], b[1:]) for i in (7, 8, 9))
    assert pos <= 1e-5 and force <= 0.01 * Ball().m * G, (pos, force)
    assert max(y[IX["gap"]] for y in b[1:]) == 0.0


@pytest.mark.parametrize("key,value", [("contact.mu", -0.1), ("contact.restitution", 1.5),
                                       ("gap0", -1e-3), ("contact.mu", "x"),
                                       ("contact.frobnicate", 1)])
def test_settings_refused(key, value):
    with pytest.raises(ConfigurationError) as exc:
        make_exudyn_contact_plant({key: value})
    assert exc.value.variable == key


def test_sliding_ball_leaves_the_plate_edge():
    ball, mu = Ball(), 0.1
    theta = math.atan(2 * rolling_limit_tan(ball, mu))
    inputs = lambda t: (0.0, 0.0, 0.0, theta, 0.0, 0.0)  # noqa: E731
    p = make_exudyn_contact_plant({"contact.mu": mu, "plate.half_u": 0.01},
                                  initial_inputs=init_inputs(inputs))
    with pytest.raises(BallOffPlate) as exc:
        drive(p, inputs, 1000)
    assert exc.value.variable == "u"


def test_sliding_ball_stops_slipping_and_rolls():
    """Level plate at rest, a ball pushed at V0 without spin: friction slows it at mu g
    and spins it up at mu m g r / J until the slip is zero at t_s = V0 / (mu g (1 + m r^2/J)),
    then it rolls on at c V0 (angular momentum about the contact point is kept)."""
    ball, mu, V0 = Ball(), 0.4, 0.3
    p = make_exudyn_contact_plant({"contact.mu": mu})
    p.setup(H)
    p.set_ball_state((0.0, 0.0, ball.r), (V0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert p.phase == SLIDE
    t_s = V0 / (mu * G * (1 + ball.m * ball.r ** 2 / ball.J))
    n = 200
    eu = 0.0
    for k in range(n):
        p.set_inputs([0.0] * 6)
        p.do_step(k, 1)
        y = p.get_outputs()
        t = (k + 1) * H
        if t < t_s:
            u_exact = V0 * t - 0.5 * mu * G * t * t
        else:
            u_exact = V0 * t_s - 0.5 * mu * G * t_s ** 2 + ball.c * V0 * (t - t_s)
        eu = max(eu, abs(y[IX["u"]] - u_exact))
    (t_stick,) = [t for t, a, b in p.events if a == SLIDE and b == ROLL]
    assert abs(t_stick - t_s) <= 1e-9, (t_stick, t_s)
    assert p.phase == ROLL and abs(y[IX["u_dot"]] - ball.c * V0) <= 1e-9
    assert y[IX["slip_speed"]] <= 1e-9 and eu <= 1e-9, eu


def test_sliding_on_a_moving_plate_against_an_independent_integration():
    """A ball pushed sideways (0.3 m/s, no spin) on a plate tilted by 0.35 rad about v
    that turns about x with alpha = 0.3 t + t^2 (constant alpha'': the inputs' Taylor
    polynomial is exact, so both sides see the same plate). Reference: Newton-Euler in
    global coordinates with the normal force from n.c = r differentiated twice and Coulomb
    friction, DOP853. Second order in the solver step."""
    import numpy as np
    from scipy.integrate import solve_ivp

    from cosim.models.exudyn.kinematics import rot_xyz
    ball, mu, th, g = Ball(), 0.1, 0.35, G
    m, r, J = ball.m, ball.r, ball.J
    inputs = lambda t: (0.3 * t + t * t, 0.3 + 2 * t, 2.0, th, 0.0, 0.0)  # noqa: E731

    def plate(t):
        al, ad, add, be = inputs(t)[:4]
        A = np.array(rot_xyz(al, be, 0.0))
        sb, cb = math.sin(be), math.cos(be)
        return A, A @ np.array([ad * cb, 0.0, ad * sb]), A @ np.array([add * cb, 0.0, add * sb])

    def rhs(t, x):
        A, Om, Omd = plate(t)
        c, v, om = x[:3], x[3:6], x[6:]
        n = A[:, 2]
        nd = np.cross(Om, n)
        ndd = np.cross(Omd, n) + np.cross(Om, nd)
        F_n = m * (g * n[2] - ndd @ c - 2 * nd @ v)
        s = v + np.cross(om, -r * n) - np.cross(Om, c - r * n)
        s = s - (s @ n) * n
        f = -mu * F_n * s / np.linalg.norm(s)
        return np.r_[v, np.array([0, 0, -g]) + (F_n * n + f) / m, np.cross(-r * n, f) / J]

    A0, Om0, _ = plate(0.0)
    c0 = A0 @ np.array([0.0, 0.0, r])
    v0 = A0 @ np.array([0.0, 0.3, 0.0]) + np.cross(Om0, c0)
    n = 300
    ref = solve_ivp(rhs, (0, n * H), np.r_[c0, v0, np.zeros(3)], method="DOP853",
                    rtol=1e-12, atol=1e-15).y[:, -1]
    err = {}
    for sub in (1, 2):
        p = make_exudyn_contact_plant({"contact.mu": mu, "solver.substeps": sub},
                                      initial_inputs=init_inputs(inputs))
        p.setup(H)
        p.set_ball_state(c0, v0, (0.0, 0.0, 0.0))
        for k in range(n):
            p.set_inputs(inputs(k * H))
            p.do_step(k, 1)
        assert p.phase == SLIDE and len(p.events) == 1
        err[sub] = float(np.linalg.norm(np.array(p._sys.q[:3]) - ref[:3]))
    assert err[1] <= 1e-6 and err[2] <= err[1] / 3.0, err


def test_landing_inside_a_step_is_not_missed():
    """A ball 1 um above the plate, at rest, at v = 0.1 m, while the plate surface there
    comes up at 1 cm/s and turns back at 30 m/s^2 (alpha = 0.1 t - 150 t^2): the gap dips
    below zero and is positive again within the first 1 ms step. The impact must be found
    at the closed-form root of gap(t) = -0.1 sin(alpha) + cos(alpha) (r + 1e-6 - g t^2/2) - r."""
    from scipy.optimize import brentq
    ball, v0, g0 = Ball(), 0.1, 1e-6
    inputs = lambda t: (0.1 * t - 150 * t * t, 0.1 - 300 * t, -300.0, 0.0, 0.0, 0.0)  # noqa: E731

    def gap(t):
        a = inputs(t)[0]
        return -v0 * math.sin(a) + math.cos(a) * (ball.r + g0 - 0.5 * G * t * t) - ball.r
    assert gap(H) > 0.0 and gap(0.5 * H) < 0.0
    t_exact = brentq(gap, 0.0, 0.5 * H, xtol=1e-16)
    p = make_exudyn_contact_plant({"contact.restitution": 0.5},
                                  initial_inputs=init_inputs(inputs))
    p.setup(H)
    p.set_ball_state((0.0, v0, ball.r + g0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert p.phase == FLY
    p.set_inputs(inputs(0.0))
    p.do_step(0, 1)
    impacts = [t for t, a, b in p.events if b == "impact"]
    assert impacts and abs(impacts[0] - t_exact) <= 1e-12, (impacts, t_exact)
    assert p.get_outputs()[IX["gap"]] >= 0.0


def test_bouncing_with_substeps_and_long_communication_steps():
    """The bounce sequence does not depend on the solver step or the communication step:
    2 solver steps per tick and 10-tick communication steps give the same impact times
    (each located on the exact parabola) as the 1 ms default (to the root's tolerance)."""
    def impacts(params, n_comm):
        p = make_exudyn_contact_plant({"gap0": 0.05, **params})
        p.setup(H)
        for k in range(0, 1000, n_comm):
            p.set_inputs([0.0] * 6)
            p.do_step(k, n_comm)
        return [t for t, a, b in p.events if b == "impact"], p.phase
    ref, ph = impacts({}, 1)
    t0 = math.sqrt(2 * 0.05 / G)
    assert abs(ref[0] - t0) <= 1e-12 and ph == ROLL
    for params, n_comm in (({"solver.substeps": 2}, 1), ({}, 10)):
        other, ph = impacts(params, n_comm)
        # bounces that last longer than the rest threshold of both settings agree
        k = min(len(ref), len(other)) - 1
        assert k >= 4 and ph == ROLL
        assert max(abs(a - b) for a, b in zip(ref[:k], other[:k])) <= 1e-10


# --- the force-driven twin (models/exudyn/contact_ker.py) ------------------------------
def _ker_pd_run(plant, n=3000, A=0.02, fx=0.5, fy=0.35, wn=60.0, zeta=0.7):
    """The plant under a PD plate law on 0.02 rad sines (as tests/unit/exudyn/test_exudyn.py)."""
    from cosim.models.ker import KerParams
    P = KerParams()
    J_b = plant.spec.ball.J
    Jx, Jy = P.J_px + J_b, P.J_py + J_b
    plant.setup(H)
    o = {nm: i for i, nm in enumerate(plant.outputs)}
    y, rows = plant.get_outputs(), []
    for k in range(n):
        rx, ry = A * math.sin(2 * math.pi * fx * k * H), A * math.sin(2 * math.pi * fy * k * H)
        F = [Jx * (wn * wn * (rx - y[o["theta_x"]]) - 2 * zeta * wn * y[o["theta_x_dot"]]) / P.a1,
             Jy * (wn * wn * (ry - y[o["theta_y"]]) - 2 * zeta * wn * y[o["theta_y_dot"]]) / P.b2]
        plant.set_inputs(F)
        plant.do_step(k, 1)
        y = list(plant.get_outputs())
        rows.append(y)
    plant.terminate()
    return rows


def _ker_ic(ball, A=0.02, fx=0.5, fy=0.35):
    c = ball.c
    return {"ball.m": ball.m, "ball.r": ball.r, "ball.hollow": ball.hollow, "u0": -0.03,
            "v0": 0.02, "u_dot0": c * G * A / (2 * math.pi * fx),
            "v_dot0": c * G * A / (2 * math.pi * fy)}


def test_force_driven_twin_agrees_with_exudyn_ker_while_it_rolls():
    """Same positions as ``exudyn-ker``; its contact force of the coupled system (plate
    equations closed with the ball's force, affine in the plate's accelerations) against
    exudyn-ker's constraint multipliers."""
    from cosim.models.exudyn import make_exudyn_ker_plant
    from cosim.models.exudyn.contact_ker import make_exudyn_contact_ker_plant
    ball = Ball(m=0.085, r=0.025, hollow=False)
    a = _ker_pd_run(make_exudyn_ker_plant(_ker_ic(ball)))
    p = make_exudyn_contact_ker_plant(_ker_ic(ball))
    b = _ker_pd_run(p)
    assert p.phase == ROLL and len(p.events) == 1
    pos = max(max(abs(y[0] - z[0]), abs(y[1] - z[1])) for y, z in zip(a, b))
    force = max(abs(y[i] - z[i]) for y, z in zip(a, b) for i in (11, 12, 13))
    assert pos <= 1e-5 and force <= 0.01 * ball.m * G, (pos, force)


def _ker_drop(params, n):
    from cosim.models.exudyn.contact_ker import make_exudyn_contact_ker_plant
    p = make_exudyn_contact_ker_plant({"gap0": 0.02, **params})
    p.setup(H)
    E = [p.energy()]
    apex = []
    for k in range(n):
        p.set_inputs([0.0, 0.0])
        p.do_step(k, 1)
        E.append(p.energy())
        s = p._sys
        apex.append((p.phase, (k + 1) * H, s.q[8] - p.spec.ball.r + s.v[8] ** 2 / (2 * G)))
    return p, E, apex


def test_force_driven_twin_elastic_frictionless_impacts_keep_the_energy():
    """Dropped 2 cm off-centre onto the free plate (no actuator force), e = 1, mu = 0: the
    impacts turn the plate (its inertia in the impulse) and the total energy stays."""
    p, E, _ = _ker_drop({"u0": 0.05, "v0": 0.025, "contact.mu": 0.0,
                         "contact.restitution": 1.0}, 400)
    impacts = [t for t, a, b in p.events if b == "impact"]
    assert len(impacts) >= 2
    assert abs(p.get_outputs()[4]) > 0.05          # theta_x: the plate was knocked over
    assert max(abs(x - E[0]) for x in E) <= 1e-12 * E[0]


def test_force_driven_twin_impacts_with_friction_and_restitution_dissipate():
    p, E, _ = _ker_drop({"u0": 0.05, "v0": 0.025}, 400)
    impacts = [t for t, a, b in p.events if b == "impact"]
    assert len(impacts) >= 3 and p.phase == ROLL
    # the rolling integrator's own energy error is O(h^2) (about 1e-9 E0 per step here)
    assert max(E[i + 1] - E[i] for i in range(len(E) - 1)) <= 1e-8 * E[0]
    assert E[-1] < 0.7 * E[0]


def test_force_driven_twin_bounces_at_the_pivot():
    """At the pivot the impacts put no torque on the plate: apex heights in the ratio e^2,
    and at rest the energy is that of the ball lying on the plate, m g r."""
    p, E, apex = _ker_drop({"contact.restitution": 0.5}, 2000)
    impacts = [t for t, a, b in p.events if b == "impact"]
    heights = []
    for lo, hi in zip([0.0] + impacts, impacts):
        seg = [a for ph, t, a in apex if lo < t < hi and ph == FLY]
        if seg:
            heights.append(seg[0])
    ratios = [b / a for a, b in zip(heights, heights[1:])]
    assert len(ratios) >= 3 and all(abs(q / 0.25 - 1) <= 1e-9 for q in ratios), ratios
    m, r = p.spec.ball.m, p.spec.ball.r
    assert p.phase == ROLL and abs(E[-1] - m * G * r) <= 1e-9 * E[0]
    assert max(abs(x) for x in p.get_outputs()[4:8]) <= 1e-12     # the plate never moved


@pytest.mark.parametrize("key,value", [("contact.mu", -1), ("contact.restitution", -0.1),
                                       ("gap0", "high"), ("d", 0.1)])
def test_force_driven_twin_settings_refused(key, value):
    from cosim.models.exudyn.contact_ker import make_exudyn_contact_ker_plant
    with pytest.raises(ConfigurationError) as exc:
        make_exudyn_contact_ker_plant({key: value})
    assert exc.value.variable == key


@pytest.mark.parametrize("scenario", ["lqr-step", "rentsch-lqr-sine"])
def test_scenarios_agree_with_exudyn_while_in_contact(scenario, monkeypatch):
    """The issue's acceptance: in the closed-loop scenarios, where the contact holds, the
    same ball as ``exudyn`` to 1e-5 m (the plant is registered for this test only)."""
    import numpy as np

    from cosim.plants.registry import REGISTRY, PlantEntry
    from cosim.studies import scenarios as S
    from cosim.studies.systems import build

    def factory(settings, name="plant", initial_inputs=None):
        return make_exudyn_contact_plant(settings, name=name, initial_inputs=initial_inputs)
    monkeypatch.setitem(REGISTRY, "exudyn-contact",
                        PlantEntry("exudyn-contact", "test", factory, "kinematic"))
    scn = S.SCENARIOS[scenario]
    out = {}
    for plant in ("exudyn", "exudyn-contact"):
        m, rec = build(scn, plant=plant)
        res = m.run(scn.stop_time)
        assert res.error is None
        out[plant] = (rec.column("u"), rec.column("v"), m.components["plant"])
    a, b = out["exudyn"], out["exudyn-contact"]
    assert b[2].phase == ROLL and len(b[2].events) == 1
    err = max(np.max(np.abs(a[0] - b[0])), np.max(np.abs(a[1] - b[1])))
    assert np.max(np.abs(a[1])) > 0.05 and err <= 1e-5, err


def test_the_contact_plants_phase_changes_are_in_the_results_events():
    """The ball's lift-off and landing come back in Result.events, by the master, as any
    component's events do: (component, time, "phase before -> phase after")."""
    from cosim.studies.run import run_scenario
    r = run_scenario("rentsch-sync", "exudyn-contact", raise_on_failure=False)
    phases = [(t, kind) for comp, t, kind in r.events if comp == "plant"]
    assert phases[0] == (0.0, "None -> roll")          # the phase it starts in
    assert phases[1][1] == "roll -> fly" and 0.499 <= phases[1][0] <= 0.501
    assert sum(kind == "fly -> impact" for _, kind in phases) >= 3   # it bounces
    assert [t for t, _ in phases] == sorted(t for t, _ in phases)
