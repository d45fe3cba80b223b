"""The plate servo: second-order response, limits, and consistency with the plant adapter."""

import math

import numpy as np
import pytest

from cosim.blocks.sources import Constant
from cosim.core.master import Master
from cosim.core.observers import Recorder
from cosim.blocks.servo import PlateServo, ServoParams


def _run(cmd_alpha, cmd_beta=0.0, params=ServoParams(), stop=1.0, alpha0=0.0):
    m = Master()
    m.add(Constant("cmd", {"a": cmd_alpha, "b": cmd_beta}))
    m.add(PlateServo(params=params, alpha0=alpha0))
    m.connect("cmd.a", "servo.alpha_cmd")
    m.connect("cmd.b", "servo.beta_cmd")
    rec = Recorder([f"servo.{n}" for n in PlateServo.outputs], names=list(PlateServo.outputs))
    m.observe(rec)
    m.run(stop)
    return rec


def test_small_step_follows_the_continuous_second_order_response():
    wn, z = 30.0, 0.9
    rec = _run(0.01)
    t = rec.time
    wd = wn * math.sqrt(1 - z * z)
    phi = math.acos(z)
    exact = 0.01 * (1 - np.exp(-z * wn * t) * np.sin(wd * t + phi) / math.sqrt(1 - z * z))
    assert np.abs(rec.column("alpha") - exact).max() < 0.01 * 0.02   # O(h) of a 1 ms grid
    assert rec.column("alpha")[-1] == pytest.approx(0.01, abs=1e-9)
    assert np.all(rec.column("beta") == 0.0)


def test_angle_and_rate_limits():
    rec = _run(1.0, -1.0)
    assert rec.column("alpha")[-1] == pytest.approx(0.35, abs=1e-6)
    assert rec.column("beta")[-1] == pytest.approx(-0.35, abs=1e-6)
    assert np.abs(rec.column("alpha")).max() < 0.35 * 1.002          # zeta = 0.9 barely overshoots
    assert np.abs(rec.column("alpha_dot")).max() < 5.2               # a 0.35 rad step: unlimited
    full_swing = _run(1.0, alpha0=-0.35)
    rate = full_swing.column("alpha_dot")
    assert rate.max() == pytest.approx(5.2, abs=1e-9)                # a 0.7 rad swing: limited
    assert np.count_nonzero(rate >= 5.2 - 1e-9) > 10


def test_angle_is_the_exact_integral_of_the_held_acceleration():
    """What the plant adapter assumes: constant acceleration over each tick."""
    rec = _run(0.2, 0.1)
    h = 1e-3
    a, ad, add = rec.column("alpha"), rec.column("alpha_dot"), rec.column("alpha_ddot")
    assert np.allclose(a[1:], a[:-1] + ad[:-1] * h + 0.5 * add[:-1] * h * h, rtol=0, atol=1e-15)
    assert np.allclose(ad[1:], ad[:-1] + add[:-1] * h, rtol=0, atol=1e-13)
