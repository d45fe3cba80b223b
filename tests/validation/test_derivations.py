"""The analytic models and the seeds' printed equations against independent derivations.

tests/derivations.py derives every model anew with sympy (Lagrange for the beam, the
reduced plate and Ker's plate, Newton-Euler with the reaction force eliminated for
Rentsch's full plate model). Here

* every model's ``rhs`` is compared with its derivation at many random states and
  inputs (relative tolerance 1e-10);
* the seeds' printed equations (Rentsch 1998 ch. 3, ../shared/seeds/rentsch-1998-...,
  Ker, Lin & Wang 2007 §IV eq 5-11 and 20) are transcribed and checked against the
  same derivation. Where a printed formula is wrong, a ``test_*_misprint`` asserts the
  specific disagreement and that the corrected form agrees; docs/seed-errata.md lists
  them with this evidence.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from cosim.models import (Ball, BeamLinear, BeamNonlinear, KerCoupled, KerDecoupled,
                          RentschDoubleIntegrator, RentschFull, RentschLinear, RentschReduced)
import derivations as D
from cosim.models.ball import G
from cosim.models.ker import KerParams

from sympy import cos, sin

RTOL = 1e-10
N_RANDOM = 300

a, ad, add, b, bd, bdd = D.a, D.ad, D.add, D.b, D.bd, D.bdd
u, v, ud, vd, udd, vdd = D.u, D.v, D.ud, D.vd, D.udd, D.vdd
ou, ov, ow = D.ou, D.ov, D.ow
m, r, J, g, d = D.m, D.r, D.J, D.g, D.d

BALLS = [Ball(), Ball(m=0.05, r=0.015, hollow=False), Ball(m=0.2, r=0.04, J_override=1.1e-4)]


def close(actual, expected, rtol=RTOL):
    """max |actual - expected| <= rtol * max(1, max |expected|) (SI units)."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    scale = max(1.0, float(np.max(np.abs(expected))))
    return float(np.max(np.abs(actual - expected))) <= rtol * scale


def assert_close(actual, expected, rtol=RTOL, what=""):
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    assert close(actual, expected, rtol), f"{what}: {actual} != {expected}"


def random_kinematic(rng):
    return [rng.uniform(-0.6, 0.6), rng.uniform(-3, 3), rng.uniform(-30, 30),
            rng.uniform(-0.6, 0.6), rng.uniform(-3, 3), rng.uniform(-30, 30)]


def zero(expr):
    """Exact symbolic zero test for the polynomial-in-sin/cos expressions here."""
    return sp.cancel(D.trig_reduce(sp.together(expr))) == 0


# ======================================================================================
# Implemented models against the derivations
@pytest.mark.parametrize("ball", BALLS)
@pytest.mark.parametrize("dd", [0.0, 0.07])
def test_beam_nonlinear_matches_lagrange(ball, dd):
    model = BeamNonlinear(ball, d=dd)
    ref = D.beam_rhs(ball.m, ball.r, ball.J, G, dd)
    rng = np.random.default_rng(11)
    for _ in range(N_RANDOM):
        x = [rng.uniform(-0.3, 0.3), rng.uniform(-1, 1)]
        w = random_kinematic(rng)[:3]
        assert_close(model.rhs(x, w), ref(x, w), what=f"beam x={x} w={w}")


@pytest.mark.parametrize("ball", BALLS)
@pytest.mark.parametrize("dd", [0.0, -0.05])
def test_reduced_matches_lagrange(ball, dd):
    model = RentschReduced(ball, d=dd)
    ref = D.reduced_rhs(ball.m, ball.r, ball.J, G, dd)
    rng = np.random.default_rng(12)
    for _ in range(N_RANDOM):
        x = list(rng.uniform(-0.3, 0.3, 2)) + list(rng.uniform(-1, 1, 2))
        w = random_kinematic(rng)
        assert_close(model.rhs(x, w), ref(x, w), what=f"reduced x={x} w={w}")


@pytest.mark.parametrize("ball", BALLS)
@pytest.mark.parametrize("dd", [0.0, 0.04])
def test_full_matches_newton_euler(ball, dd):
    model = RentschFull(ball, d=dd)
    ref = D.full_rhs(ball.m, ball.r, ball.J, G, dd)
    gen = D.full_accelerations(ball.m, ball.r, ball.J, G, dd)
    ouv = D.full_omega_uv(ball.r)
    rng = np.random.default_rng(13)
    for _ in range(N_RANDOM):
        x = list(rng.uniform(-0.3, 0.3, 2)) + list(rng.uniform(-1, 1, 2)) + [rng.uniform(-30, 30)]
        w = random_kinematic(rng)
        f = model.rhs(x, w)
        assert_close(f, ref(x, w), what=f"full x={x} w={w}")
        # outputs omega_u, omega_v are those of the derived rolling constraint
        y = model.output(x, w)
        assert_close(y[4:6], ouv(x[2], x[3], w), what="omega_u, omega_v")
        # the general (7-state) solution agrees on the constraint manifold, and its
        # omega_u', omega_v' are the time derivatives of the constraint's omega_u, omega_v
        acc = gen(x[:4] + y[4:7], w)
        assert_close(acc[:2], f[2:4], what="u'', v''")
        assert_close(acc[4], f[4], what="omega_w'")
        Wu_dot = w[2] * math.cos(w[3]) - w[1] * w[4] * math.sin(w[3])
        assert_close([acc[2], acc[3]], [Wu_dot - f[3] / ball.r, w[5] + f[2] / ball.r],
                     what="omega_u', omega_v' vs constraint")


def ker_param_tuple(model):
    p = model.plate
    return (model.ball.m, model.ball.r, model.ball.J, p.J_px, p.J_py, p.a1, p.b1, p.a2, p.b2,
            model.g)


KER_MODELS = [KerCoupled(),
              KerCoupled(Ball(m=0.085, r=0.025, J_override=4.3226e-6),
                         KerParams(a1=0.2, b1=0.03, a2=-0.02, b2=0.17))]


@pytest.mark.parametrize("model", KER_MODELS)
def test_ker_coupled_matches_lagrange(model):
    ref = D.ker_rhs(ker_param_tuple(model), coupled=True)
    rng = np.random.default_rng(14)
    for _ in range(N_RANDOM):
        X = [rng.uniform(-0.2, 0.2), rng.uniform(-1, 1), rng.uniform(-0.2, 0.2), rng.uniform(-2, 2),
             rng.uniform(-0.15, 0.15), rng.uniform(-1, 1), rng.uniform(-0.2, 0.2), rng.uniform(-2, 2)]
        F = list(rng.uniform(-5, 5, 2))
        assert_close(model.rhs(X, F), ref(X, F), what=f"ker X={X} F={F}")


@pytest.mark.parametrize("params", [KerParams(), KerParams(a1=0.2, b1=0.03, a2=-0.02, b2=0.17)])
def test_ker_decoupled_matches_lagrange_per_axis(params):
    model = KerDecoupled(plate=params)
    ref = D.ker_rhs(ker_param_tuple(model), coupled=False)
    rng = np.random.default_rng(15)
    for _ in range(N_RANDOM):
        X = list(rng.uniform(-0.2, 0.2, 8))
        F = list(rng.uniform(-5, 5, 2))
        assert_close(model.rhs(X, F), ref(X, F), what=f"ker-decoupled X={X} F={F}")


def _jacobian_at_rest(exprs, states, inputs):
    rest = {s: 0 for s in list(states) + list(inputs)}
    Jx = sp.Matrix(exprs).jacobian(sp.Matrix(states)).subs(rest)
    Jw = sp.Matrix(exprs).jacobian(sp.Matrix(inputs)).subs(rest)
    return Jx, Jw


def _num_jac(model, n, nw, h=1e-6):
    x0, w0 = [0.0] * n, [0.0] * nw
    A = np.zeros((n, n))
    B = np.zeros((n, nw))
    for j in range(n):
        xp, xm = list(x0), list(x0)
        xp[j], xm[j] = h, -h
        A[:, j] = (np.array(model.rhs(xp, w0)) - np.array(model.rhs(xm, w0))) / (2 * h)
    for j in range(nw):
        wp, wm = list(w0), list(w0)
        wp[j], wm[j] = h, -h
        B[:, j] = (np.array(model.rhs(x0, wp)) - np.array(model.rhs(x0, wm))) / (2 * h)
    return A, B


def test_linear_models_are_the_linearised_derivations():
    """RentschLinear (3.53/3.54) = linearised full derivation, RentschDoubleIntegrator
    (3.71) = linearised reduced derivation, BeamLinear (3.13) = linearised beam."""
    ball = Ball(m=0.05, r=0.015, hollow=False)
    vals = {m: ball.m, r: ball.r, J: ball.J, g: G, d: 0.03}
    F = D.full_newton_euler()["minimal"]
    R = D.reduced_lagrange()
    Bm = D.beam_lagrange()
    cases = [
        (RentschLinear(ball), [ud, vd, F["u_ddot"], F["v_ddot"]], [u, v, ud, vd]),
        (RentschDoubleIntegrator(ball), [ud, vd, R["u_ddot"], R["v_ddot"]], [u, v, ud, vd]),
    ]
    for model, exprs, states in cases:
        Jx, Jw = _jacobian_at_rest(exprs, states + [ow], D.KINEMATIC)
        A, B = _num_jac(model, 4, 6)
        # the linear models do not depend on states beyond the first four
        assert np.allclose(np.array(Jx.subs(vals), float)[:, :4], A, atol=1e-8), model.name
        assert np.allclose(np.array(Jx.subs(vals), float)[:, 4], 0.0)
        assert np.allclose(np.array(Jw.subs(vals), float), B, atol=1e-8), model.name
    Jx, Jw = _jacobian_at_rest([ud, Bm["u_ddot"]], [u, ud], [a, ad, add])
    A, B = _num_jac(BeamLinear(ball, d=0.03), 2, 3)
    assert np.allclose(np.array(Jx.subs(vals), float), A, atol=1e-8)
    assert np.allclose(np.array(Jw.subs(vals), float), B, atol=1e-8)


# ======================================================================================
# Rentsch §3.1, ball and beam
def test_beam_printed_kinematics_eq_3_1_3_2_3_5():
    U, A = sp.Function("U")(D.t), sp.Function("A")(D.t)
    tab = [(U, (u, ud, udd)), (A, (a, ad, add))]
    X = U * sp.cos(A) - r * sp.sin(A)
    Y = U * sp.sin(A) + r * sp.cos(A)
    xd = ud * cos(a) - u * ad * sin(a) - r * ad * cos(a)                     # eq 3.1
    yd = ud * sin(a) + u * ad * cos(a) - r * ad * sin(a)
    xdd = (udd * cos(a) - 2 * ud * ad * sin(a) - u * add * sin(a) - u * ad ** 2 * cos(a)
           - r * add * cos(a) + r * ad ** 2 * sin(a))                         # eq 3.2
    ydd = (udd * sin(a) + 2 * ud * ad * cos(a) + u * add * cos(a) - u * ad ** 2 * sin(a)
           - r * add * sin(a) - r * ad ** 2 * cos(a))
    assert zero(D._to_symbols(X.diff(D.t), tab) - xd)
    assert zero(D._to_symbols(Y.diff(D.t), tab) - yd)
    assert zero(D._to_symbols(X.diff(D.t, 2), tab) - xdd)
    assert zero(D._to_symbols(Y.diff(D.t, 2), tab) - ydd)
    assert zero(xdd * cos(a) + ydd * sin(a) - (udd - u * ad ** 2 - r * add))  # eq 3.5
    assert zero(xd ** 2 + yd ** 2 - ((ud - r * ad) ** 2 + u ** 2 * ad ** 2))  # v^2, p. 21


def test_beam_eq_3_12_and_3_13():
    sol = D.beam_lagrange()["u_ddot"].subs(d, 0)
    eq_3_12 = (1 + J / (m * r ** 2)) * (udd - r * add) - u * ad ** 2 + g * sin(a)
    assert zero(eq_3_12.subs(udd, sol))
    eq_3_13 = -m * r ** 2 / (m * r ** 2 + J) * g * a + r * add
    lin = sum(sp.diff(sol, s).subs({s_: 0 for s_ in (u, ud, a, ad, add)}) * s
              for s in (u, ud, a, ad, add))
    assert zero(lin - eq_3_13)
    # the offset d of models/beam.py enters as (u + d) alpha'^2 only
    assert zero(D.beam_lagrange()["u_ddot"] - sol.subs(u, u + d))


# ======================================================================================
# Rentsch §3.2, frames and plate rate
def test_printed_T_eq_3_19_and_inverse():
    K = D.plate_kinematics()
    T = K["T"]
    T_printed = sp.Matrix([[cos(b), 0, sin(b)],
                           [sin(a) * sin(b), cos(a), -sin(a) * cos(b)],
                           [-cos(a) * sin(b), sin(a), cos(a) * cos(b)]])
    Tinv_printed = sp.Matrix([[cos(b), sin(a) * sin(b), -cos(a) * sin(b)],
                              [0, cos(a), sin(a)],
                              [sin(b), -sin(a) * cos(b), cos(a) * cos(b)]])
    Td_printed = sp.Matrix([
        [-bd * sin(b), 0, bd * cos(b)],
        [ad * cos(a) * sin(b) + bd * sin(a) * cos(b), -ad * sin(a),
         -ad * cos(a) * cos(b) + bd * sin(a) * sin(b)],
        [ad * sin(a) * sin(b) - bd * cos(a) * cos(b), ad * cos(a),
         -ad * sin(a) * cos(b) - bd * cos(a) * sin(b)]])
    assert all(zero(e) for e in (T - T_printed))
    assert all(zero(e) for e in (T.T * T - sp.eye(3)))
    assert zero(T.det() - 1)
    assert all(zero(e) for e in (T.T - Tinv_printed))
    assert all(zero(e) for e in (K["Td"] - Td_printed))


def test_plate_rate_eq_3_25_3_26_from_T():
    K = D.plate_kinematics()
    Om = K["Omega"]
    assert all(zero(e) for e in (Om - sp.Matrix([ad * cos(b), bd, ad * sin(b)])))       # 3.25
    Om_dot = sp.Matrix([add * cos(b) - ad * bd * sin(b), bdd, add * sin(b) + ad * bd * cos(b)])
    assert all(zero(e) for e in (K["Omega_dot"] - Om_dot))                              # 3.26
    # T^-1 T'' = Omega~' + Omega~^2 (the S11 block of eq 3.43)
    S11 = D.skew(Om_dot) + D.skew(Om) ** 2
    assert all(zero(e) for e in (K["TtTdd"] - S11))


def test_eq_3_24_misprint():
    """Printed Omega~ has -beta' in row 1, column 3; T^-1 T' has +beta' there (the
    printed matrix is not even skew-symmetric; S12 and S23 print +beta' correctly)."""
    printed = sp.Matrix([[0, -ad * sin(b), -bd],
                         [ad * sin(b), 0, -ad * cos(b)],
                         [-bd, ad * cos(b), 0]])
    derived = D.plate_kinematics()["TtTd"]
    diff = (printed - derived).applyfunc(lambda e: sp.cancel(D.trig_reduce(e)))
    assert diff == sp.Matrix([[0, 0, -2 * bd], [0, 0, 0], [0, 0, 0]])
    assert (printed + printed.T) != sp.zeros(3, 3)
    corrected = printed.copy()
    corrected[0, 2] = bd
    assert all(zero(e) for e in (corrected - derived))


def test_acceleration_eq_3_28_and_gravity():
    """T^-1 d^2/dt^2 (T rho) equals eq 3.28's Omega' x rho + Omega x (Omega x rho)
    + rho'' + 2 Omega x rho' (rho = (u, v + d, r)); T^-1 (0,0,-g) as in eq 3.51's g."""
    F = D.full_newton_euler()
    K = D.plate_kinematics()
    Om, Omd = K["Omega"], K["Omega_dot"]
    rho = sp.Matrix([u, v + d, r])
    rho_d = sp.Matrix([ud, vd, 0])
    formula = Omd.cross(rho) + Om.cross(Om.cross(rho)) + sp.Matrix([udd, vdd, 0]) \
        + 2 * Om.cross(rho_d)
    assert all(zero(e) for e in (F["acc"] - formula))
    assert all(zero(e) for e in (F["grav"] - sp.Matrix([g * cos(a) * sin(b), -g * sin(a),
                                                         -g * cos(a) * cos(b)])))


def test_printed_S_blocks():
    """S12 = 2 Omega~ and S11 = Omega~' + Omega~^2 (entries readable in the seed text)."""
    K = D.plate_kinematics()
    W, WW = K["TtTd"], K["TtTdd"]
    S12 = sp.Matrix([[0, -2 * ad * sin(b), 2 * bd],
                     [2 * ad * sin(b), 0, -2 * ad * cos(b)],
                     [-2 * bd, 2 * ad * cos(b), 0]])
    assert all(zero(e) for e in (S12 - 2 * W))
    readable_S11 = {(0, 0): -ad ** 2 * sin(b) ** 2 - bd ** 2,
                    (1, 0): add * sin(b) + 2 * ad * bd * cos(b),
                    (1, 1): -ad ** 2,
                    (1, 2): -add * cos(b) + 2 * ad * bd * sin(b),
                    (2, 0): ad ** 2 * sin(b) * cos(b) - bdd,
                    (2, 1): add * cos(b)}
    for (i, j), e in readable_S11.items():
        assert zero(WW[i, j] - e), (i, j)


def test_S11_entry_3_3_misprint():
    """S11 row 3, column 3 reads -alpha'^2 cos(beta) - beta'^2; derived
    -alpha'^2 cos^2(beta) - beta'^2 (= Omega_w^2 - |Omega|^2)."""
    WW = D.plate_kinematics()["TtTdd"]
    printed = -ad ** 2 * cos(b) - bd ** 2
    assert not zero(WW[2, 2] - printed)
    assert zero(WW[2, 2] - (-ad ** 2 * cos(b) ** 2 - bd ** 2))


def test_S23_entry_3_2_misprint():
    """S23 (= Omega~) row 3 prints (-beta', alpha', 0); derived (-beta', alpha' cos beta, 0)."""
    W = D.plate_kinematics()["TtTd"]
    printed = sp.Matrix([[0, -ad * sin(b), bd], [ad * sin(b), 0, -ad * cos(b)], [-bd, ad, 0]])
    diff = (printed - W).applyfunc(lambda e: sp.cancel(D.trig_reduce(e)))
    assert diff == sp.Matrix([[0, 0, 0], [0, 0, 0], [0, ad - ad * cos(b), 0]])


def test_printed_E_G_eq_3_43():
    e_w_tilde = D.skew([0, 0, 1])
    E = sp.Matrix.hstack(sp.eye(3), r * e_w_tilde)
    E_printed = sp.Matrix([[1, 0, 0, 0, -r, 0], [0, 1, 0, r, 0, 0], [0, 0, 1, 0, 0, 0]])
    assert E == E_printed
    M = sp.diag(m, m, m, J, J, J)
    G_ = sp.simplify(E * M.inv() * E.T)
    assert G_ == sp.diag(1 / m + r ** 2 / J, 1 / m + r ** 2 / J, 1 / m)


# ======================================================================================
# Rentsch §3.2, constraint, spin and eq 3.51
def test_eq_3_40_expansion_misprint():
    """Printed expansion of eq 3.40: (u', v', w') = r (omega_v - Omega_v, omega_u - Omega_u, 0).
    The derived rolling constraint has v' = -r (omega_u - Omega_u)."""
    F = D.full_newton_euler()
    Om = D.plate_kinematics()["Omega"]
    con = F["constraint"]          # = T^-1 (v_ball_contact - v_plate_point), must vanish
    correct = {ud: r * (ov - Om[1]), vd: -r * (ou - Om[0])}
    printed = {ud: r * (ov - Om[1]), vd: r * (ou - Om[0])}
    assert all(zero(c.subs(correct)) for c in con)
    assert zero(con[0].subs(printed))
    assert not zero(con[1].subs(printed))
    # the compact form eq 3.42, r' = r e_w x (Omega - omega), is right
    compact = r * sp.Matrix([0, 0, 1]).cross(Om - sp.Matrix([ou, ov, ow]))
    assert zero(compact[1] - correct[vd]) and zero(compact[0] - correct[ud])


def test_spin_eq_3_35_and_eq_3_36_misprint():
    """Derived omega_w' = Omega_v omega_u - Omega_u omega_v = beta' omega_u - alpha' cos(beta) omega_v
    (eq 3.35); printed eq 3.36 has omega_w in both places."""
    owd = D.full_newton_euler()["general"]["omega_w_dot"]
    Om = D.plate_kinematics()["Omega"]
    assert zero(owd - (Om[1] * ou - Om[0] * ov))
    printed_3_36 = bd * ow - ad * cos(b) * ow
    assert not zero(owd - printed_3_36)
    assert zero(owd - (bd * ou - ad * cos(b) * ov))


def _printed_3_51():
    """Rentsch eq 3.51 as printed: x' = A x + b, x = (u, v, u', v', omega_u, omega_v, omega_w)."""
    den = m * r ** 2 + J
    A11 = m * r ** 2 / den * sp.Matrix([
        [0, 0, 1, 0],
        [0, 0, 0, 1],
        [ad ** 2 * sin(b) ** 2 + bd ** 2, add * sin(b), 0, 2 * ad * sin(b)],
        [-add * sin(b) - 2 * ad * bd * cos(b), ad ** 2, -2 * ad * sin(b), 0]])
    A12 = J * r / den * sp.Matrix([
        [0, 0, 0],
        [0, 0, 0],
        [-ad * sin(b), 0, ad * cos(b)],
        [0, -ad * sin(b), bd]])
    A21 = m * r / den * sp.Matrix([
        [add * sin(b) + 2 * ad * bd * cos(b), -ad ** 2, 2 * ad * sin(b), 0],
        [ad ** 2 * sin(b) ** 2 + bd ** 2, add * sin(b), 0, 2 * ad * sin(b)],
        [0, 0, 0, 0]])
    k = 1 + m * r ** 2 / J
    A22 = J / den * sp.Matrix([
        [0, ad * sin(b), -bd],
        [-ad * sin(b), 0, ad * cos(b)],
        [k * bd, -k * ad * cos(b), 0]])
    b1 = sp.Matrix([0, 0, -r * bdd, r * add * cos(b), 0, 0, 0])
    b2 = 1 / den * sp.Matrix([
        0,
        0,
        m * r ** 2 * (-r * ad ** 2 * sin(b) * cos(b) + g * cos(a) * sin(b)),
        m * r ** 2 * (-2 * r * ad * bd * sin(b) - g * sin(a)) - J * r * ad * bd * sin(b),
        m * r * (r * ad * bd * sin(b) + g * sin(a)),
        m * r * (-r * ad ** 2 * sin(b) * cos(b) + g * cos(a) * sin(b)),
        0])
    A = sp.Matrix(sp.BlockMatrix([[A11, A12], [A21, A22]]))
    return A, b1 + b2


def _derived_3_51(dd=0):
    gen = D.full_newton_euler()["general"]
    return sp.Matrix([ud, vd, gen["u_ddot"], gen["v_ddot"], gen["omega_u_dot"],
                      gen["omega_v_dot"], gen["omega_w_dot"]]).subs(d, dd)


def _printed_3_51_fixed():
    """Eq 3.51 with the kinematic rows u' = u', v' = v' taken out of A11's prefactor."""
    A, bvec = _printed_3_51()
    A = A.copy()
    A[0, :] = sp.Matrix([[0, 0, 1, 0, 0, 0, 0]])
    A[1, :] = sp.Matrix([[0, 0, 0, 1, 0, 0, 0]])
    return A, bvec


def test_eq_3_51_A11_prefactor_misprint():
    """A11 is printed as mr^2/(mr^2 + J) times a matrix whose first two rows are the
    kinematic rows (0 0 1 0), (0 0 0 1): that reads u' = c u', v' = c v'. Every other
    row of A x + b equals the Newton-Euler derivation."""
    A, bvec = _printed_3_51()
    X = sp.Matrix([u, v, ud, vd, ou, ov, ow])
    diff = (A * X + bvec - _derived_3_51()).applyfunc(
        lambda e: sp.factor(sp.cancel(D.trig_reduce(sp.together(e)))))
    c = m * r ** 2 / (m * r ** 2 + J)
    assert zero(diff[0] - (c - 1) * ud) and zero(diff[1] - (c - 1) * vd)
    assert all(e == 0 for e in diff[2:])


def test_printed_eq_3_51_matches_derivation():
    """With the A11 prefactor kept off the kinematic rows, the printed A x + b equals the
    Newton-Euler result in every row (d = 0 as Rentsch sets it), for any omega_u, omega_v
    (the printed distribution of terms between A11/A21 and A12/A22 is the one that the
    derivation gives); no entry of A12, A21, A22, b1, b2 or of A11's rows 3-4 is wrong."""
    A, bvec = _printed_3_51_fixed()
    X = sp.Matrix([u, v, ud, vd, ou, ov, ow])
    printed = A * X + bvec
    assert all(zero(e) for e in (printed - _derived_3_51()))
    # numerically against the implementation, on the constraint manifold
    ou_c, ov_c = D.full_newton_euler()["omega_uv"]
    f_p = sp.lambdify((u, v, ud, vd, ow) + D.KINEMATIC + (m, r, J, g),
                      list(printed.subs({ou: ou_c, ov: ov_c})), "math")
    for ball in BALLS:
        model = RentschFull(ball)
        rng = np.random.default_rng(16)
        for _ in range(100):
            x = list(rng.uniform(-0.3, 0.3, 2)) + list(rng.uniform(-1, 1, 2)) + [rng.uniform(-9, 9)]
            w = random_kinematic(rng)
            p = f_p(*x, *w, ball.m, ball.r, ball.J, G)
            f = model.rhs(x, w)
            assert_close(f, [p[0], p[1], p[2], p[3], p[6]])
            # printed omega_u', omega_v' rows = derivatives of the constraint's omega_u, omega_v
            om_dot = [w[2] * math.cos(w[3]) - w[1] * w[4] * math.sin(w[3]) - f[3] / ball.r,
                      w[5] + f[2] / ball.r]
            assert_close(p[4:6], om_dot)


def test_eq_3_52_and_alpha_zero_reduction_of_printed_3_51():
    """beta = 0: line 4 of eq 3.51 is (1 + J/mr^2)(v'' - r alpha'') - v alpha'^2 + g sin alpha = 0;
    alpha = 0: line 3 is (1 + J/mr^2)(u'' + r beta'') - u beta'^2 - g sin beta = 0."""
    A, bvec = _printed_3_51()
    X = sp.Matrix([u, v, ud, vd, ou, ov, ow])
    line = A * X + bvec
    beta0 = {b: 0, bd: 0, bdd: 0}
    alpha0 = {a: 0, ad: 0, add: 0}
    vdd_ = line[3].subs(beta0)
    assert zero((1 + J / (m * r ** 2)) * (vdd_ - r * add) - v * ad ** 2 + g * sin(a))
    udd_ = line[2].subs(alpha0)
    assert zero((1 + J / (m * r ** 2)) * (udd_ + r * bdd) - u * bd ** 2 - g * sin(b))


def test_linearised_eq_3_53_to_3_57():
    """Linearisation of the derived full model at rest; eq 3.56 printed 'mr^2 + 7' is J."""
    gen = D.full_newton_euler()["general"]
    rest = {s: 0 for s in (u, v, ud, vd, ou, ov, ow) + D.KINEMATIC}
    allv = (u, v, ud, vd, ou, ov, ow) + D.KINEMATIC

    def lin(e):
        return sum(sp.diff(e, s).subs(rest) * s for s in allv) + e.subs(rest)
    den = m * r ** 2 + J
    assert zero(lin(gen["u_ddot"]) - (m * r ** 2 / den * g * b - r * bdd))      # 3.53
    assert zero(lin(gen["v_ddot"]) - (-m * r ** 2 / den * g * a + r * add))     # 3.54
    assert zero(lin(gen["omega_u_dot"]) - m * r / den * g * a)                  # 3.55
    assert zero(lin(gen["omega_v_dot"]) - m * r / den * g * b)                  # 3.56
    assert zero(lin(gen["omega_w_dot"]))                                        # 3.57


# ======================================================================================
# Rentsch §3.3, reduced model
def test_reduced_eq_3_59_velocity():
    R = D.reduced_lagrange()
    p, pd = R["p"], R["pd"]
    s = v + d
    assert all(zero(e) for e in (p - sp.Matrix([u * cos(b), u * sin(a) * sin(b) + s * cos(a),
                                                 -u * cos(a) * sin(b) + s * sin(a)])))
    printed = sp.Matrix([
        ud * cos(b) - u * bd * sin(b),
        ud * sin(a) * sin(b) + u * ad * cos(a) * sin(b) + u * bd * sin(a) * cos(b)
        + vd * cos(a) - s * ad * sin(a),
        -ud * cos(a) * sin(b) + u * ad * sin(a) * sin(b) - u * bd * cos(a) * cos(b)
        + vd * sin(a) + s * ad * cos(a)])
    assert all(zero(e) for e in (pd - printed))


def _printed_3_60():
    s = v + d
    xdd = udd * cos(b) - 2 * ud * bd * sin(b) - u * bdd * sin(b) - u * bd ** 2 * cos(b)
    ydd = (udd * sin(a) * sin(b) + 2 * ud * ad * cos(a) * sin(b) + u * add * cos(a) * sin(b)
           - u * ad ** 2 * sin(a) * sin(b)
           + 2 * ud * bd * sin(a) * cos(b) + u * bdd * sin(a) * cos(b) - u * bd ** 2 * sin(a) * sin(b)
           + 2 * u * ad * bd * cos(a) * cos(a) * cos(b)
           + vdd * cos(a) - 2 * vd * ad * sin(a) - s * add * sin(a) - s * ad ** 2 * cos(a))
    zdd = (-udd * cos(a) * sin(b) + 2 * ud * ad * sin(a) * sin(b) + u * add * sin(b)
           + u * ad ** 2 * cos(a) * sin(b)
           - 2 * ud * bd * cos(a) * cos(b) - u * bdd * cos(a) * cos(b) + u * bd ** 2 * cos(a) * sin(b)
           + 2 * u * ad * bd * sin(a) * cos(b)
           + vdd * sin(a) + 2 * vd * ad * cos(a) + s * add * cos(a) - s * ad ** 2 * sin(a))
    return sp.Matrix([xdd, ydd, zdd])


def test_eq_3_60_misprints():
    """Printed y'' has 2 u alpha' beta' cos(a) cos(a) cos(b) (one cos(a) too many, should be
    cos(a) cos(b)); printed z'' has u alpha'' sin(b) where u alpha'' sin(a) sin(b) belongs.
    x'' and all other terms are right."""
    pdd = D.reduced_lagrange()["pdd"]
    diff = (_printed_3_60() - pdd).applyfunc(lambda e: sp.cancel(D.trig_reduce(e)))
    assert diff[0] == 0
    assert zero(diff[1] - 2 * u * ad * bd * (cos(a) ** 2 - cos(a)) * cos(b))
    assert zero(diff[2] - u * add * (sin(b) - sin(a) * sin(b)))
    corrected = _printed_3_60()
    corrected[1] = corrected[1] - 2 * u * ad * bd * cos(a) * cos(a) * cos(b) \
        + 2 * u * ad * bd * cos(a) * cos(b)
    corrected[2] = corrected[2] - u * add * sin(b) + u * add * sin(a) * sin(b)
    assert all(zero(e) for e in (corrected - pdd))


def test_reduced_printed_velocity_squared_and_lagrangian():
    R = D.reduced_lagrange()
    s = v + d
    printed_v2 = (ud ** 2 + u ** 2 * ad ** 2 * sin(b) ** 2 + u ** 2 * bd ** 2 + vd ** 2
                  + s ** 2 * ad ** 2 - 2 * ud * s * ad * sin(b) + 2 * u * vd * ad * sin(b)
                  - 2 * u * s * ad * bd * cos(b))
    assert zero(R["v2"] - printed_v2)
    assert zero(m * g * R["p"][2] - (-m * g * u * cos(a) * sin(b) + m * g * s * sin(a)))


def test_reduced_eq_3_69_3_73_and_3_71():
    R = D.reduced_lagrange()
    k = 1 + J / (m * r ** 2)
    s = v + d
    l1 = (k * udd - u * bd ** 2 - g * cos(a) * sin(b) - u * ad ** 2 * sin(b) ** 2
          - s * add * sin(b) - 2 * vd * ad * sin(b))
    l2 = (k * vdd - s * ad ** 2 + g * sin(a) + u * add * sin(b) + 2 * u * ad * bd * cos(b)
          + 2 * ud * ad * sin(b))
    sub = {udd: R["u_ddot"], vdd: R["v_ddot"]}
    assert zero(l1.subs(sub)) and zero(l2.subs(sub))
    rest = {s_: 0 for s_ in (u, v, ud, vd) + D.KINEMATIC}
    for e, expect in ((R["u_ddot"], m * g * r ** 2 / (m * r ** 2 + J) * b),
                      (R["v_ddot"], -m * g * r ** 2 / (m * r ** 2 + J) * a)):
        lin = sum(sp.diff(e, s_).subs(rest) * s_ for s_ in (u, v, ud, vd) + D.KINEMATIC)
        assert zero(lin - expect)


def test_reduced_newton_euler_eq_3_68_agrees_with_lagrange():
    """Eq 3.68 with the (corrected) accelerations of eq 3.60 gives eq 3.69 = Lagrange 3.73."""
    R = D.reduced_lagrange()
    xdd, ydd, zdd = R["pdd"]
    e1 = xdd * cos(b) + ydd * sin(a) * sin(b) - zdd * cos(a) * sin(b) \
        + J / (m * r ** 2) * udd - g * cos(a) * sin(b)
    e2 = ydd * cos(a) + zdd * sin(a) + J / (m * r ** 2) * vdd + g * sin(a)
    sub = {udd: R["u_ddot"], vdd: R["v_ddot"]}
    assert zero(e1.subs(sub)) and zero(e2.subs(sub))


# ======================================================================================
# Ker, Lin & Wang 2007
KER = {D.mb: 0.085, D.Rb: 0.025, D.Jb: 4.3226e-6, D.Jpx: 1.032e-2, D.Jpy: 1.677e-2}


def _ker_eq7_ball_rows():
    A_ = D.mb / (D.mb + D.Jb / D.Rb ** 2)
    x1, x4, x5, x8, x3, x7 = D.x, D.txd, D.y, D.tyd, D.tx, D.ty
    return (A_ * (x1 * x4 ** 2 + x4 * x5 * x8 - g * sin(x3)),
            A_ * (x5 * x8 ** 2 + x1 * x4 * x8 - g * sin(x7)))


def _ker_eq8_eq9(last_cos_of_eq9):
    mb, Jb, Jpx, Jpy = D.mb, D.Jb, D.Jpx, D.Jpy
    x1, x2, x3, x4, x5, x6, x7, x8 = D.x, D.xd, D.tx, D.txd, D.y, D.yd, D.ty, D.tyd
    F1, F2, a1, b1, a2, b2 = D.F1, D.F2, D.a1, D.b1, D.a2, D.b2
    den = (Jpx + Jb + mb * x1 ** 2) * (Jpy + Jb + mb * x5 ** 2) - (mb * x1 * x5) ** 2
    px = mb * (2 * x1 * x2 * x4 + x1 * x6 * x8 + x2 * x5 * x8)
    py = mb * (2 * x5 * x6 * x8 + x2 * x4 * x5 + x1 * x4 * x6)
    ux = (mb * x1 * x5 * (py + (mb * g * x5 - F1 * b1 - F2 * b2) * cos(x7))
          - (Jpy + Jb + mb * x5 ** 2) * (px + (mb * g * x1 - F1 * a1 - F2 * a2) * cos(x3))) / den
    uy = (mb * x1 * x5 * (px + (mb * g * x1 - F1 * a1 - F2 * a2) * cos(x3))
          - (Jpx + Jb + mb * x1 ** 2) * (py + (mb * g * x5 - F1 * b1 - F2 * b2)
                                         * cos(last_cos_of_eq9))) / den
    return ux, uy


def test_ker_eq_7_8_from_eq_5_with_corrected_potential():
    K = D.ker_lagrange(1, True)
    xr, yr = _ker_eq7_ball_rows()
    assert zero(K["x_ddot"] - xr) and zero(K["y_ddot"] - yr)
    ux, _ = _ker_eq8_eq9(D.ty)
    assert zero(K["theta_x_ddot"] - ux)


def test_ker_eq_6_sign_misprint():
    """With the printed W of eq 6 as the potential, Lagrange gives x'' = +A g sin(th_x)
    (the ball would roll uphill) and (m g x - F a) cos th_x as the plate torque: the signs
    of both gravity and actuator terms are opposite to the printed eq 7. The potential
    V = -W reproduces eq 7."""
    Kp = D.ker_lagrange(-1, True)
    Kc = D.ker_lagrange(1, True)
    A_ = D.mb / (D.mb + D.Jb / D.Rb ** 2)
    # only the gravity term flips in the ball rows
    assert zero(Kp["x_ddot"] - Kc["x_ddot"] - 2 * A_ * g * sin(D.tx))
    xr, _ = _ker_eq7_ball_rows()
    assert not zero(Kp["x_ddot"] - xr)
    # plate rows: the generalised force (F a - m g x) cos th flips sign
    static = {D.xd: 0, D.yd: 0, D.txd: 0, D.tyd: 0, D.y: 0}
    assert zero(Kp["theta_x_ddot"].subs(static) + Kc["theta_x_ddot"].subs(static))
    assert not zero(Kc["theta_x_ddot"].subs(static))
    # physical: ball at rest at x = 0.1 on a plate tilted th_x = 0.05 (its side x > 0 up)
    # rolls back down towards -x with the corrected potential
    pt = {**KER, g: 9.81, D.x: 0.1, D.tx: 0.05, D.txd: 0, D.y: 0, D.tyd: 0}
    assert float(Kc["x_ddot"].subs(pt)) < 0 < float(Kp["x_ddot"].subs(pt))
    height = (D.x * sin(D.tx)).subs(pt)
    assert float(height) > 0


def test_ker_eq_9_misprint():
    """Eq 9 ends in cos x3 where cos x7 = cos th_y belongs (compare eq 8, eq 11b)."""
    K = D.ker_lagrange(1, True)
    _, uy_printed = _ker_eq8_eq9(D.tx)
    _, uy_fixed = _ker_eq8_eq9(D.ty)
    assert zero(K["theta_y_ddot"] - uy_fixed)
    assert not zero(K["theta_y_ddot"] - uy_printed)
    den = (D.Jpx + D.Jb + D.mb * D.x ** 2) * (D.Jpy + D.Jb + D.mb * D.y ** 2) - (D.mb * D.x * D.y) ** 2
    expect = -(D.Jpx + D.Jb + D.mb * D.x ** 2) * (D.mb * g * D.y - D.F1 * D.b1 - D.F2 * D.b2) \
        * (cos(D.tx) - cos(D.ty)) / den
    assert zero(uy_printed - uy_fixed - expect)


def test_ker_eq_10_11_are_one_axis_lagrange():
    K = D.ker_lagrange(1, False)
    A_ = D.mb / (D.mb + D.Jb / D.Rb ** 2)
    x1, x2, x3, x4, x5, x6, x7, x8 = D.x, D.xd, D.tx, D.txd, D.y, D.yd, D.ty, D.tyd
    assert zero(K["x_ddot"] - A_ * (x1 * x4 ** 2 - g * sin(x3)))                       # 10a
    assert zero(K["y_ddot"] - A_ * (x5 * x8 ** 2 - g * sin(x7)))                       # 10b
    assert zero(K["theta_x_ddot"] - ((D.F1 * D.a1 + D.F2 * D.a2 - D.mb * g * x1) * cos(x3)
                                     - 2 * D.mb * x1 * x2 * x4) / (D.Jpx + D.Jb + D.mb * x1 ** 2))
    assert zero(K["theta_y_ddot"] - ((D.F1 * D.b1 + D.F2 * D.b2 - D.mb * g * x5) * cos(x7)
                                     - 2 * D.mb * x5 * x6 * x8) / (D.Jpy + D.Jb + D.mb * x5 ** 2))
    # the coupled model with the other axis at rest (y = y' = th_y' = 0) is eq 10a/11a
    Kc = D.ker_lagrange(1, True)
    other = {D.y: 0, D.yd: 0, D.tyd: 0}
    assert zero(Kc["x_ddot"].subs(other) - K["x_ddot"])
    assert zero(Kc["theta_x_ddot"].subs(other) - K["theta_x_ddot"])


def test_ker_table1_J_b_is_not_a_solid_ball():
    """Table 1: J_b = 4.3226e-6 kg m^2, but 2/5 m R^2 = 2.125e-5 for m = 85 g, R = 25 mm;
    the model's default ball follows the physics (models/ker.py)."""
    m_b, R_b = 0.085, 0.025
    assert math.isclose(0.4 * m_b * R_b ** 2, 2.125e-5, rel_tol=1e-12)
    assert 0.4 * m_b * R_b ** 2 / 4.3226e-6 > 4.9
    assert math.isclose(KerCoupled().ball.J, 2.125e-5, rel_tol=1e-12)


def test_ker_eq_3b_denominator_misprint():
    """Eq 3b divides by 1.85 where 185 (mm) belongs: only 185 gives the stated bound
    0.1083 rad for +-20 mm, as 225 gives 0.089 for th_x."""
    assert round(math.asin(20 / 225), 3) == 0.089
    assert round(math.asin(20 / 185), 4) == 0.1083
    assert 20 / 1.85 > 1          # arcsin of the printed form is undefined at 20 mm


def test_ker_eq_20_constants():
    """Eq 20/25/26 use A = 5/7 (J_b = 2/5 m R^2, not Table 1's J_b), J_px + J_b with
    Table 1's J_b, and a ball mass of 0.067 kg where Table 1 has 0.085 kg."""
    g_ = 9.81
    assert round(5 / 7, 4) == 0.7143
    A_table = 0.085 / (0.085 + 4.3226e-6 / 0.025 ** 2)
    assert abs(A_table - 0.7143) > 0.2                       # Table 1's J_b gives A = 0.925
    assert round(0.7143 * g_, 4) == 7.0073                  # A g with A rounded to 0.7143
    assert round(1 / 7.0073, 4) == 0.1427
    assert round(1.032e-2 + 4.3226e-6, 6) == 0.010324
    assert round(1.677e-2 + 4.3226e-6, 6) == 0.016774
    assert round(0.067 * g_, 4) == 0.6573 and round(0.067 * g_, 5) == 0.65727
    assert round(2 * 0.067, 3) == 0.134
    assert round(0.085 * g_, 4) != 0.6573
    # (A g)^2 = 49.102, printed 49.1036 (a rounding slip of 0.0013, harmless)
    assert abs(7.0073 ** 2 - 49.1036) < 2e-3


def test_ker_model_default_is_consistent_with_derivation_parameters():
    model = KerCoupled()
    assert math.isclose(model._A, 5 / 7, rel_tol=1e-12)
    assert model.plate.a1 == 0.225 and model.plate.b2 == 0.185
