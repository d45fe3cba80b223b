"""The one per-tick rule for sources that know the plate motion (cosim.models.motion).

A kinematic plant moves the plate over a tick on the quadratic a + r tau + c tau^2 / 2 of
the held triple. ``tick_triple`` chooses the quadratic through the motion's angles at
both tick ends with the tick-mean acceleration. The tests pin what that buys against
the continuous-input solution of Rentsch's full model (eq 3.50/3.51, DOP853), and what
it cannot buy: the multibody plant's own discretisation at one solver step per tick,
which is the same under any rule. Each test runs in a few seconds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim.models.motion import extrapolate, tick_motion, tick_triple
from cosim.models import RENTSCH_BALL, RentschFull
from cosim.plants import registry
from cosim.studies import excitations

H = 1e-3
U0 = 0.6                      # m from the pivot, Rentsch §4.1
WAVE = {"kind": "wave", "amplitude_rad": math.radians(20.0), "rise": 0.1, "sdur": 1.0}
T_RAMP = 0.4                  # s: the first ramp (0..0.1 s) and 0.3 s of its aftermath


def _wave():
    f = excitations.excitation(WAVE)
    # plate plants are tilted by beta = -alpha (cosim/studies/scenarios.py)
    return (lambda t: -f(t)[0]), (lambda t: -f(t)[1]), (lambda t: -f(t)[2])


def _end_rate_exact(angle, rate, h):
    """The alternative: rate exact at both tick ends (start rate, tick-mean acceleration)."""
    return angle, rate, (lambda t: (rate(t + h) - rate(t)) / h)


def _continuous(angle, rate, acc, T, h=H):
    model = RentschFull(RENTSCH_BALL)
    x0 = model.initial_state({"u0": U0}, [0.0] * 6)
    n = int(round(T / h))
    sol = solve_ivp(lambda t, x: model.rhs(x, [0, 0, 0, angle(t), rate(t), acc(t)]), (0, T),
                    x0, method="DOP853", rtol=1e-12, atol=1e-14, max_step=h,
                    t_eval=np.arange(n + 1) * h)
    return sol.y[0]


def _drive(plant, triples, settings=None, h=H):
    """u at every tick of a plant stepped tick by tick on the given (a, r, c) triples."""
    p = registry.plant(plant, {**RENTSCH_BALL.settings(), "u0": U0, "v0": 0.0,
                               **(settings or {})})
    ib = p.inputs.index("beta")
    iu = p.outputs.index("u")
    p.setup(h)
    out = [p.get_outputs()[iu]]
    for k, tr in enumerate(triples):
        w = [0.0] * len(p.inputs)
        w[ib:ib + 3] = tr
        p.set_inputs(w)
        p.do_step(k, 1)
        out.append(p.get_outputs()[iu])
    return np.array(out), p


def _triples(fns, T, h=H):
    return [tuple(f(k * h) for f in fns) for k in range(int(round(T / h)))]


# --- the rule itself ---------------------------------------------------------------------
def test_rule_meets_the_angle_at_both_ends_and_the_rate_in_the_mean():
    """For a smooth motion: the tick's quadratic ends on the next tick's angle (the plate
    never jumps in angle), its rate integrates to the angle change, its Simpson-weighted
    rate (RK4's stages) matches the motion's to O(h^4), and its end rate misses the
    motion's by the least-squares line's h^2 a''' / 12."""
    w = 7.0
    angle, rate = (lambda t: 0.3 * math.sin(w * t)), (lambda t: 0.3 * w * math.cos(w * t))
    jerk = lambda t: -0.3 * w ** 3 * math.cos(w * t)  # noqa: E731
    for t in np.linspace(0.0, 1.0, 17):
        a, r, c = tick_triple(angle(t), angle(t + H), rate(t), rate(t + H), H)
        end = extrapolate([a, r, c], [(0, 1, 2)], H)
        assert end[0] == pytest.approx(angle(t + H), abs=1e-15)
        mid = extrapolate([a, r, c], [(0, 1, 2)], 0.5 * H)[1]
        simpson = (r + 4.0 * mid + end[1]) / 6.0
        exact_mean = (rate(t) + 4.0 * rate(t + 0.5 * H) + rate(t + H)) / 6.0
        assert abs(simpson - exact_mean) < 1e-3 * H ** 2 * 0.3 * w ** 3
        assert end[1] - rate(t + H) == pytest.approx(-H ** 2 * jerk(t) / 12.0,
                                                     abs=0.02 * H ** 2 * 0.3 * w ** 3)


def test_rule_is_the_same_on_arrays_and_in_the_source_functions():
    """One rule: the file replay's table (numpy arrays) and a Signal source's functions
    (tick_motion) give the same triple, bit for bit."""
    angle, rate, _ = _wave()
    t = np.arange(0, 300) * H
    a0 = np.array([angle(x) for x in t])
    a1 = np.array([angle(x + H) for x in t])
    r0 = np.array([rate(x) for x in t])
    r1 = np.array([rate(x + H) for x in t])
    arr = tick_triple(a0, a1, r0, r1, H)
    fns = tick_motion(angle, rate, H)
    for i, f in enumerate(fns):
        assert np.array_equal(arr[i], [f(x) for x in t])


def test_open_loop_scenarios_and_fidelity_motion_use_the_rule():
    """The §4.1 scenarios' plate source and the fidelity benchmark's sines hand the plant
    the quadratic of the rule: each tick starts on the angle the last one ended on."""
    from benchmarks.fidelity.run import plate_motion
    from cosim.studies.scenarios import SCENARIOS
    from cosim.studies.systems import build

    m, _ = build(SCENARIOS["plate-wave"], "full")
    r = m.run(0.3, record=["plate.angle", "plate.rate", "plate.acc"])
    a, ad, add = (np.asarray(r[k]) for k in ("plate.angle", "plate.rate", "plate.acc"))
    ends = a[:-1] + ad[:-1] * H + 0.5 * add[:-1] * H * H
    assert np.abs(ends - a[1:]).max() < 1e-15
    assert np.abs(add).max() > 100.0               # the wave's ramp was in the window
    mo = plate_motion(H)
    for s in ("alpha", "beta"):
        for k in range(0, 2000, 37):
            t = k * H
            end = mo[s](t) + mo[s + "_dot"](t) * H + 0.5 * mo[s + "_ddot"](t) * H * H
            assert end == pytest.approx(mo[s]((k + 1) * H), abs=1e-16)


# --- what it buys the analytic plants ----------------------------------------------------
def test_analytic_plant_lands_on_the_continuous_solution_under_the_rule():
    """Rentsch's 20 deg wave, ball 0.6 m from the pivot: under the rule the full model
    (RK4 on each tick's quadratic) stays within a few um of the continuous-input solution
    and converges as h^2; holding the rate exact at both ends instead biases the
    tick's mean rate by h^2 a''' / 12, which the centripetal term c u Omega^2 turns
    into a drift well over ten times larger."""
    angle, rate, acc = _wave()
    dev = {}
    for h in (H, H / 2):
        ref = _continuous(angle, rate, acc, T_RAMP, h)
        u, _ = _drive("full", _triples(tick_motion(angle, rate, h), T_RAMP, h), h=h)
        dev[h] = np.abs(u - ref).max()
        if h == H:
            alt, _ = _drive("full", _triples(_end_rate_exact(angle, rate, h), T_RAMP, h), h=h)
            dev_alt = np.abs(alt - ref).max()
    assert dev[H] < 5e-6
    assert dev_alt > 20 * dev[H]
    assert 3.5 < dev[H] / dev[H / 2] < 4.5


# --- what it cannot buy: the multibody plant's own discretisation ------------------------
pytest.importorskip("exudyn")


def test_exudyn_gap_to_the_full_model_is_its_integrator_not_the_rule():
    """The multibody plant (generalized-alpha, one solver step per tick) against the full
    model on the same per-tick quadratics. Its deviation is

    * the same under the rule, under the end-rate-exact alternative (whose angle jumps
      at every tick and is carried over) and for a jump-free motion (the tick-mean
      accelerations integrated exactly from tick to tick, as a servo does): not the rule
      and not the carry-over;
    * a quarter with half the solver step: generalized-alpha's O(h_s^2);
    * equal and opposite to what the alternative rule does to the full model (so
      under that rule -- at one solver step per tick -- the multibody plant happened to
      land on the continuous solution while the analytic plants missed it).
    """
    angle, rate, acc = _wave()
    rule = _triples(tick_motion(angle, rate, H), T_RAMP)
    alt = _triples(_end_rate_exact(angle, rate, H), T_RAMP)
    servo, a, r = [], angle(0.0), rate(0.0)
    for (_, _, c) in alt:
        servo.append((a, r, c))
        a, r = a + r * H + 0.5 * c * H * H, r + c * H
    full = {k: _drive("full", tr)[0] for k, tr in (("rule", rule), ("alt", alt),
                                                   ("servo", servo))}
    exu = {}
    for k, tr in (("rule", rule), ("alt", alt), ("servo", servo)):
        exu[k], p = _drive("exudyn", tr)
        if k == "servo":
            assert p.jumps == 0
        elif k == "alt":
            assert p.jumps > 50
    dev = {k: exu[k] - full[k] for k in exu}
    big = np.abs(dev["rule"]).max()
    assert big > 2e-5                                  # the gap is there and resolved
    for k in ("alt", "servo"):
        assert np.abs(dev[k] - dev["rule"]).max() < 0.05 * big
    half, _ = _drive("exudyn", rule, {"solver.substeps": 2})
    assert 3.5 < big / np.abs(half - full["rule"]).max() < 4.5
    # the alternative rule moves both plants alike, by the multibody plant's own error
    shift_full = full["alt"] - full["rule"]
    shift_exu = exu["alt"] - exu["rule"]
    assert np.abs(shift_full - shift_exu).max() < 0.02 * big
    # ... and cancels it: in the integral over the ramp (by parts, the alternative's
    # c u Omega h^2 a''' / 6 against the integrator's error), to 7 % in the ramp itself
    assert np.abs(shift_full + dev["rule"]).max() < 0.1 * big
    assert np.abs(shift_full + dev["rule"])[-1] < 0.03 * big
