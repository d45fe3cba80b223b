"""The quadratic cost of a sampled loop with timing against the same loop computed
independently: a double integrator (linear-di, u'' = c g beta) under a state feedback
FunctionBlock at 10 ms, its samples and publications where cosim.Timing puts them."""

from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.models import Ball

H, PERIOD, STOP = 1e-3, 10, 3.0
K1, K2 = 1.3, 0.7          # beta = -(K1 u + K2 u'), as on the u axis of the README's PD
Q, R = np.diag([1.0, 0.1]), 0.5
U0 = 0.1


def _simulated(timing):
    m = cosim.Master(h=H)
    p = m.add(cosim.plant("linear-di", {"u0": U0, "ball.m": 0.1, "ball.hollow": False}))
    m.add(cosim.FunctionBlock("ctrl", lambda t, x: {"beta": -K1 * x["u"] - K2 * x["u_dot"]},
                              ["u", "u_dot"], ["beta"]), period=PERIOD * H, timing=timing)
    m.connect("plant.u", "ctrl.u")
    m.connect("plant.u_dot", "ctrl.u_dot")
    m.connect("ctrl.beta", "plant.beta")
    r = m.run(STOP, record=["plant.u", "plant.u_dot", "ctrl.beta"])
    x = np.column_stack([r["plant.u"], r["plant.u_dot"]])
    return _cost(x, r["ctrl.beta"]), p


def _independent(jitter: int, latency: int, drop: bool):
    """The same loop by the exact zero-order-hold map of the double integrator, tick by
    tick: sample j reads x at tick 10 j + jitter, its command acts from tick 10 j +
    jitter + latency on."""
    cg = Ball(m=0.1, hollow=False).c * 9.81
    Ad = np.array([[1.0, H], [0.0, 1.0]])
    Bd = np.array([cg * H * H / 2.0, cg * H])
    n = round(STOP / H)
    x = np.zeros((n + 1, 2))
    x[0] = (U0, 0.0)
    u = np.zeros(n + 1)
    held, waiting = 0.0, {}
    for k in range(n + 1):
        if k in waiting:
            held = waiting.pop(k)
        if not drop and k % PERIOD == jitter:
            cmd = -K1 * x[k, 0] - K2 * x[k, 1]
            if latency == 0:
                held = cmd
            else:
                waiting[k + latency] = cmd
        u[k] = held
        if k < n:
            x[k + 1] = Ad @ x[k] + Bd * held
    return _cost(x, u)


def _cost(x, u):
    """J = sum_n h (x_n' Q x_n + R u_n^2) over the recorded ticks."""
    return float(H * (np.einsum("ni,ij,nj->", x, Q, x) + R * np.sum(u * u)))


@pytest.mark.parametrize("jitter, latency, drop", [(0, 0, False), (3, 5, False),
                                                   (0, 0, True), (7, 12, False)])
def test_the_cost_with_timing_is_the_independent_loops(jitter, latency, drop):
    sim, _ = _simulated(cosim.Timing(jitter=jitter * H, latency=latency * H,
                                     drop=1.0 if drop else 0.0))
    exact = _independent(jitter, latency, drop)
    assert sim == pytest.approx(exact, rel=1e-9, abs=0.0)
    if drop:  # nothing ever acts: the ball stays where it started
        assert exact == pytest.approx(H * (round(STOP / H) + 1) * Q[0, 0] * U0 ** 2, rel=1e-12)


def _plant():
    cg = Ball(m=0.1, hollow=False).c * 9.81
    return np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [cg]])


def _exact(timing):
    from cosim.studies.timing_cost import expected_cost
    A, B = _plant()
    return expected_cost(A, B, [[K1, K2]], H, PERIOD, timing, Q, R, [U0, 0.0], STOP)


@pytest.mark.parametrize("timing", [cosim.Timing(), cosim.Timing(jitter=0.003, latency=0.005),
                                    cosim.Timing(drop=1.0), cosim.Timing(jitter=0.002,
                                                                         latency=0.0)])
def test_the_exact_expectation_of_a_fixed_timing_is_its_one_run(timing):
    sim, _ = _simulated(timing)
    assert _exact(timing) == pytest.approx(sim, rel=1e-9, abs=0.0)


def test_the_mean_cost_of_300_seeded_runs_is_the_exact_expectation():
    """Jitter {0: 0.5, 1 ms: 0.3, 3 ms: 0.2}, latency {2 ms: 0.7, 5 ms: 0.3}, 10 % of the
    samples lost: the Monte Carlo mean within 4 standard errors of the jump-linear
    expectation (and the spread is real: the standard error is not nothing)."""
    timing = cosim.Timing(jitter={0.0: 0.5, 0.001: 0.3, 0.003: 0.2},
                          latency={0.002: 0.7, 0.005: 0.3}, drop=0.1)
    costs = []
    for seed in range(300):
        m = cosim.Master(h=H, seed=seed)
        m.add(cosim.plant("linear-di", {"u0": U0, "ball.m": 0.1, "ball.hollow": False}))
        m.add(cosim.FunctionBlock("ctrl", lambda t, x: {"beta": -K1 * x["u"]
                                                        - K2 * x["u_dot"]},
                                  ["u", "u_dot"], ["beta"]), period=PERIOD * H, timing=timing)
        m.connect("plant.u", "ctrl.u")
        m.connect("plant.u_dot", "ctrl.u_dot")
        m.connect("ctrl.beta", "plant.beta")
        r = m.run(STOP, record=["plant.u", "plant.u_dot", "ctrl.beta"])
        costs.append(_cost(np.column_stack([r["plant.u"], r["plant.u_dot"]]),
                           r["ctrl.beta"]))
    costs = np.asarray(costs)
    mean, se = costs.mean(), costs.std(ddof=1) / np.sqrt(len(costs))
    exact = _exact(timing)
    assert se > 1e-6 * exact
    assert abs(mean - exact) < 4 * se, (mean, exact, se)
    assert exact != pytest.approx(_exact(cosim.Timing()), rel=1e-3)  # timing costs
