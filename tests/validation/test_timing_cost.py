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
