"""Ker et al. backstepping (§V): the law against an independent symbolic derivation, and
the paper's tests 1 and 3 on the coupled plant (models/ker.py) in co-simulation."""

import math
import random

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from cosim.plants.analytic import ModelPlant
from cosim.blocks.sources import Signal
from cosim.controllers import backstepping as B
from cosim.core.errors import ConfigurationError
from cosim.models.plate import BallOffPlate
from cosim.core.master import Master
from cosim.models import KerCoupled
from cosim.core.observers import Recorder


# --- the law, derived again with sympy -----------------------------------------------
def _derive():
    """Backstepping on eq 10: each virtual control is solved from the error dynamics it
    should produce, along the nominal field (lambda = x1 x4^2 dropped), with sympy doing
    every time derivative. Returns symbols, the errors and the law u'."""
    x1, x2, x3, x4, u, W = sp.symbols("x1 x2 x3 x4 u W")
    yd = sp.symbols("yd0:6")
    c1, c2, c3, c4, A, g = sp.symbols("c1 c2 c3 c4 A g", positive=True)
    X = (x1, x2, x3, x4)
    f0 = (x2, -A * g * sp.sin(x3), x4, u)

    def D(expr):
        return (sum(sp.diff(expr, xi) * fi for xi, fi in zip(X, f0))
                + sum(sp.diff(expr, yd[i]) * yd[i + 1] for i in range(5)))

    def solve_linear(expr, unknown):
        """The root of expr = 0, which is linear in ``unknown``."""
        slope = sp.diff(expr, unknown)
        assert sp.diff(slope, unknown) == 0
        return -expr.subs(unknown, 0) / slope

    e1 = x1 - yd[0]
    e2 = x2 - (-c1 * e1 + yd[1])                              # alpha_1 = -c1 e1 + yd'
    # alpha_2 (the wanted sin x3): e2' = -e1 - c2 e2
    a2 = solve_linear(D(e2).subs(sp.sin(x3), W) - (-e1 - c2 * e2), W)
    e3 = sp.sin(x3) - a2
    # alpha_3 (the wanted x4 cos x3): e3' = A g e2 - c3 e3 + e4, e4 = x4 cos x3 - alpha_3
    a3 = solve_linear(D(e3) - (A * g * e2 - c3 * e3 + x4 * sp.cos(x3) - W), W)
    e4 = x4 * sp.cos(x3) - a3
    # the law: e4' = -e3 - 3/2 c4 e4 (eq 18, xi = -3/2 c4 e4)
    law = solve_linear(D(e4) - (-e3 - sp.Rational(3, 2) * c4 * e4), u)
    syms = (x1, x2, x3, x4, u, yd, (c1, c2, c3, c4), A, g)
    return syms, (e1, e2, e3, e4), law


@pytest.fixture(scope="module")
def derived():
    syms, errs, law = _derive()
    x1, x2, x3, x4, u, yd, cs, A, g = syms
    args = (x1, x2, x3, x4, *yd[:5], *cs, A, g)
    f_err = sp.lambdify(args, errs, "math")
    f_law = sp.lambdify(args, law, "math")
    # the true field (lambda kept): de/dt with u given
    X = (x1, x2, x3, x4)
    f = (x2, A * (x1 * x4 ** 2 - g * sp.sin(x3)), x4, u)
    de = [sum(sp.diff(e, xi) * fi for xi, fi in zip(X, f))
          + sum(sp.diff(e, yd[i]) * yd[i + 1] for i in range(5)) for e in errs]
    f_de = sp.lambdify(args + (yd[5], u), de, "math")
    return f_err, f_law, f_de


def _random_points(n, seed=1):
    rng = random.Random(seed)
    for _ in range(n):
        x = (rng.uniform(-0.15, 0.15), rng.uniform(-0.3, 0.3), rng.uniform(-0.1, 0.1),
             rng.uniform(-1.0, 1.0))
        yd = tuple(rng.uniform(-0.2, 0.2) for _ in range(6))
        c = (rng.uniform(1, 5), rng.uniform(3, 10), rng.uniform(10, 40), rng.uniform(5, 20))
        A, g = rng.uniform(0.6, 0.95), rng.uniform(9.7, 9.9)
        yield x, yd, c, A, g


def test_law_is_the_backstepping_derivation(derived):
    """eq 21-24 as implemented (with yd''' in e4) = the sympy derivation, for
    self-consistent constants (Ag, 1/(Ag), (Ag)^2 from one A and g)."""
    f_err, f_law, _ = derived
    for x, yd, c, A, g in _random_points(25):
        k = B.KerAxisConstants.consistent(A, g, 0.0103, 0.067, 0.225)
        want_e = f_err(*x, *yd[:5], *c, A, g)
        up, e = B.plate_acceleration(c, k, *x, yd[:5])
        assert e == pytest.approx(want_e, rel=1e-9, abs=1e-12)
        assert up == pytest.approx(f_law(*x, *yd[:5], *c, A, g), rel=1e-9, abs=1e-9)


def test_closed_loop_error_dynamics_are_the_intended_ones(derived):
    """With u' from the implementation, the errors obey
    e' = M e + lambda b, M skew-symmetric off the diagonal, b the paper's (0, A, B1, B2)."""
    _, _, f_de = derived
    for x, yd, c, A, g in _random_points(25, seed=2):
        k = B.KerAxisConstants.consistent(A, g, 0.0103, 0.067, 0.225)
        up, e = B.plate_acceleration(c, k, *x, yd[:5])
        de = f_de(*x, *yd[:5], *c, A, g, yd[5], up)
        c1, c2, c3, c4 = c
        lam = x[0] * x[3] ** 2
        Ag = A * g
        want = [-c1 * e[0] + e[1],
                -e[0] - c2 * e[1] - Ag * e[2] + A * lam,
                Ag * e[1] - c3 * e[2] + e[3] - (c1 + c2) / g * lam,
                -e[2] - 1.5 * c4 * e[3]
                - (A * A * g + (1 + c1 * c2 + c1 * c3 + c2 * c3) / g) * lam]
        assert de == pytest.approx(want, rel=1e-8, abs=1e-9)
        M = np.array(B.error_dynamics_matrix(c, Ag))
        b = np.array(B.error_dynamics_lambda(c, A, g))
        assert np.allclose(M @ np.array(e) + lam * b, want, rtol=1e-12, atol=1e-12)


def _design_model_tracking_error(yd_map):
    """Continuous loop on the design model eq 10 with exact states, circle reference."""
    k = B.KerAxisConstants.consistent(5 / 7, 9.81, 0.0103, 0.067, 0.225)
    ref = B.CircleReference()

    def f(t, X):
        x1, x2, x3, x4 = X
        up, _ = B.plate_acceleration(B.TEST3_GAINS[0], k, x1, x2, x3, x4, yd_map(ref(t)[0]))
        return [x2, k.A * x1 * x4 * x4 - k.Ag * math.sin(x3), x4, up]

    s = solve_ivp(f, (0.0, 6.0), [0.0, ref(0.0)[0][1], 0.0, 0.0], method="LSODA",
                  rtol=1e-9, atol=1e-12, dense_output=True)
    t = np.linspace(4.0, 6.0, 100)
    return np.max(np.abs(s.sol(t)[0] - [ref(tt)[0][0] for tt in t]))


def test_printed_second_derivative_in_eq_23_leaves_a_tracking_error():
    """Erratum: alpha_2' needs yd''' (eq 15, 23, 29 print yd''). With yd''' the circle is
    tracked exactly on the design model; with yd'' an error remains."""
    exact = _design_model_tracking_error(lambda y: y)
    printed = _design_model_tracking_error(lambda y: (y[0], y[1], y[2], y[2], y[4]))
    assert exact < 1e-8
    assert printed > 1e-6


def test_circle_reference_derivatives():
    ref = B.CircleReference(0.1, 0.1, 0.1 * math.pi)
    h = 1e-4
    for t in (0.0, 3.3, 11.0):
        for axis in (0, 1):
            d0 = ref(t)[axis]
            dp, dm = ref(t + h)[axis], ref(t - h)[axis]
            for i in range(4):
                assert (dp[i] - dm[i]) / (2 * h) == pytest.approx(d0[i + 1], abs=1e-8)
    assert ref(0.0)[0][0] == 0.0 and ref(0.0)[1][0] == pytest.approx(0.1)


# --- the component on Ker's coupled plant ----------------------------------------------
KER_IC = ("u0", "u_dot0", "theta_x0", "theta_x_dot0", "v0", "v_dot0", "theta_y0",
          "theta_y_dot0")


def _run(ctl, ic, stop, reference_inputs=None):
    m = Master()
    if reference_inputs is not None:
        m.add(Signal("reference", reference_inputs), period=0.01)
    m.add(ctl, period=0.01)
    m.add(ModelPlant(KerCoupled(), initial=dict(zip(KER_IC, ic))))
    for s in ("u", "v", "theta_x", "theta_y"):
        m.connect(f"plant.{s}", f"controller.{s}")
    if reference_inputs is not None:
        for s in reference_inputs:
            m.connect(f"reference.{s}", f"controller.{s}")
    m.connect("controller.F1", "plant.F1")
    m.connect("controller.F2", "plant.F2")
    rec = Recorder(["plant.u", "plant.v", "plant.theta_x", "plant.theta_y", "controller.F1",
                    "controller.F2"])
    m.observe(rec)
    m.run(stop)
    return rec.ticks[:rec.rows] * 1e-3, rec.data[:rec.rows]


TEST1_IC = (0.14, 0, -0.04, 0, 0.11, 0, -0.04, 0)
TEST3_IC = (0.14, 0, -0.05, 0, 0.11, 0, -0.04, 0)


def test_ker_test_1_settles_within_3_s_inside_the_angle_limits():
    ctl = B.KerBackstepping(*B.TEST1_GAINS, reference=B.SetPoint())
    t, d = _run(ctl, TEST1_IC, 4.0)
    late = t >= 3.0
    assert np.max(np.hypot(d[late, 0], d[late, 1])) < 0.005
    assert np.max(np.abs(d[:, 2])) <= B.THETA_LIMITS[0]
    assert np.max(np.abs(d[:, 3])) <= B.THETA_LIMITS[1]
    assert ctl.limit_hits > 0          # the unlimited law asks for about 0.4 rad


def test_ker_test_3_circle_error_below_20_mm_after_2_s():
    ref = B.CircleReference()          # radius 0.1 m, period 20 s (eq 34)
    ctl = B.KerBackstepping(*B.TEST3_GAINS, reference=ref)
    t, d = _run(ctl, TEST3_IC, 8.0)
    late = t >= 2.0
    want = np.array([[ref(tt)[0][0], ref(tt)[1][0]] for tt in t[late]])
    err = np.hypot(d[late, 0] - want[:, 0], d[late, 1] - want[:, 1])
    assert np.max(err) < 0.020
    assert np.max(np.abs(d[:, 2])) <= B.THETA_LIMITS[0]
    assert np.max(np.abs(d[:, 3])) <= B.THETA_LIMITS[1]


def test_ker_test_3_without_the_angle_limits_loses_the_ball():
    """From test 3's initial state the unlimited law tilts the plate far beyond +-0.089 rad
    (towards the singularity cos x3 = 0) and the ball leaves the plate."""
    ctl = B.KerBackstepping(*B.TEST3_GAINS, reference=B.CircleReference(), theta_limits=None)
    with pytest.raises(BallOffPlate, match="ball left the plate at u="):
        _run(ctl, TEST3_IC, 2.0)


class PrintedEq28(B.KerBackstepping):
    """The Y axis with e7 of eq 28 as printed (c5 e7 for c5 e6, solved for e7)."""

    def axis_law(self, axis, x1, x2, x3, x4, yd):
        if axis == 0:
            return super().axis_law(axis, x1, x2, x3, x4, yd)
        c5, c6, c7, c8 = self.gains[1]
        k = self.constants[1]
        e5 = x1 - yd[0]
        e6 = x2 + c5 * e5 - yd[1]
        # e7 = sin x7 - 1/(Ag) (c6 e6 + c5 e7 - c5^2 e5 + e5 - yd'')
        e7 = (math.sin(x3) - k.inv_Ag * (c6 * e6 - c5 * c5 * e5 + e5 - yd[2])) \
            / (1 + k.inv_Ag * c5)
        # e8 and u' of eq 29/30 with this e7: the implemented e3 (= e7) is linear in yd''
        # and nothing else uses yd'', so shift yd'' until the implemented e7 is this one
        shift = (e7 - (math.sin(x3) - k.inv_Ag * (c6 * e6 + c5 * e6 - c5 * c5 * e5 + e5
                                                  - yd[2]))) / k.inv_Ag
        yd2 = (yd[0], yd[1], yd[2] + shift, yd[3], yd[4])
        up, errs = B.plate_acceleration(self.gains[1], k, x1, x2, x3, x4, yd2)
        assert errs[2] == pytest.approx(e7, abs=1e-12)
        return up, errs


def test_printed_eq_28_loses_the_ball_in_test_1():
    ctl = PrintedEq28(*B.TEST1_GAINS, reference=B.SetPoint())
    with pytest.raises(BallOffPlate, match="ball left the plate at v="):
        _run(ctl, TEST1_IC, 3.0)


def test_reference_inputs_equal_internal_reference():
    ref = B.CircleReference()
    ctl_in = B.KerBackstepping(*B.TEST3_GAINS)
    assert ctl_in.inputs[:4] == ("u", "v", "theta_x", "theta_y")
    assert ctl_in.inputs[4:] == tuple(f"{a}_ref{s}" for a in ("u", "v") for s in B.REF_SUFFIXES)
    funcs = {}
    for ax, a in ((0, "u"), (1, "v")):
        for i, s in enumerate(B.REF_SUFFIXES):
            funcs[f"{a}_ref{s}"] = (lambda t, ax=ax, i=i: ref(t)[ax][i])
    _, d_in = _run(ctl_in, TEST3_IC, 0.5, reference_inputs=funcs)
    _, d_int = _run(B.KerBackstepping(*B.TEST3_GAINS, reference=ref), TEST3_IC, 0.5)
    assert np.array_equal(d_in, d_int)


def test_finite_difference_velocities_and_period_check():
    ctl = B.KerBackstepping(reference=B.SetPoint(), theta_limits=None)
    ctl.setup(1e-3)
    ctl.set_inputs([0.10, 0.0, 0.0, 0.0])
    ctl.do_step(0, 10)                       # first sample: velocities zero (eq 4)
    up0, _ = B.plate_acceleration(B.TEST1_GAINS[0], B.PAPER_X, 0.10, 0.0, 0.0, 0.0, (0,) * 5)
    assert ctl.get_outputs()[0] == pytest.approx(B.actuator_force(B.PAPER_X, up0, 0.10, 0, 0, 0))
    ctl.set_inputs([0.11, 0.0, 0.02, 0.0])
    ctl.do_step(10, 10)                      # x' = 0.01/0.01 = 1 m/s, theta' = 2 rad/s
    up1, _ = B.plate_acceleration(B.TEST1_GAINS[0], B.PAPER_X, 0.11, 1.0, 0.02, 2.0, (0,) * 5)
    assert ctl.get_outputs()[0] == pytest.approx(
        B.actuator_force(B.PAPER_X, up1, 0.11, 1.0, 0.02, 2.0))
    with pytest.raises(ConfigurationError, match="stepped every 0.02 s"):
        ctl.do_step(20, 20)
    with pytest.raises(ConfigurationError, match="four positive gains"):
        B.KerBackstepping(gains_x=(1, 2, 3))
