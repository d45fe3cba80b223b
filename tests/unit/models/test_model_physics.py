"""Physics checks of the analytic plant models (no sympy needed).

* beta = 0 reduces the full model's v equation to the beam eq 3.12 (Rentsch eq 3.52),
  alpha = 0 its u equation to the mirrored beam; the gyroscopic terms that survive;
* Jacobians at rest of the nonlinear models equal the linear models (and Ker's closed-form
  linearisation);
* small plate motions: nonlinear minus linear response shrinks at least like eps^2;
* rest on a level plate, acceleration c g sin(angle) on a still tilted plate;
* spin eq 3.35; energy conservation on a still tilted plate (full, reduced, beam) and of
  Ker's coupled model with the plate free; Ker's plate held static by the actuators.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim.models import (Ball, BeamLinear, BeamNonlinear, KerCoupled, KerDecoupled,
                          RentschDoubleIntegrator, RentschFull, RentschLinear, RentschReduced)
from cosim.models.ball import G

BALLS = [Ball(), Ball(m=0.05, r=0.015, hollow=False), Ball(m=0.2, r=0.04, J_override=1.1e-4)]


def num_jacobian(model, x0, w0, h=1e-6):
    x0, w0 = list(map(float, x0)), list(map(float, w0))
    n, nw = len(x0), len(w0)
    A, B = np.zeros((n, n)), np.zeros((n, nw))
    for j in range(n):
        xp, xm = list(x0), list(x0)
        xp[j] += h
        xm[j] -= h
        A[:, j] = (np.array(model.rhs(xp, w0)) - np.array(model.rhs(xm, w0))) / (2 * h)
    for j in range(nw):
        wp, wm = list(w0), list(w0)
        wp[j] += h
        wm[j] -= h
        B[:, j] = (np.array(model.rhs(x0, wp)) - np.array(model.rhs(x0, wm))) / (2 * h)
    return A, B


# ======================================================================================
# Reductions of the full model to the beam (Rentsch p. 23)
@pytest.mark.parametrize("ball", BALLS)
@pytest.mark.parametrize("dd", [0.0, 0.06])
def test_full_with_beta_zero_v_equation_is_beam_eq_3_12(ball, dd):
    """beta = beta' = beta'' = 0: v'' of the full model is the beam's u'' (eq 3.52) at any
    u, u', v, v', omega_w (no u term survives in the v equation). What survives in the u
    equation is the gyroscopic term of the spin, u'' = (1 - c) r alpha' omega_w, and the
    spin changes as omega_w' = -alpha' u'/r: with u' = omega_w = 0 the u motion stays at
    rest and the plate model is exactly the beam."""
    full, beam = RentschFull(ball, d=dd), BeamNonlinear(ball, d=dd)
    c, rr = ball.c, ball.r
    rng = np.random.default_rng(21)
    for _ in range(300):
        u, v = rng.uniform(-0.3, 0.3, 2)
        ud, vd = rng.uniform(-1, 1, 2)
        ow = rng.uniform(-20, 20)
        al, ald, aldd = rng.uniform(-0.6, 0.6), rng.uniform(-3, 3), rng.uniform(-30, 30)
        w = [al, ald, aldd, 0.0, 0.0, 0.0]
        f = full.rhs([u, v, ud, vd, ow], w)
        fb = beam.rhs([v, vd], [al, ald, aldd])
        assert math.isclose(f[3], fb[1], rel_tol=1e-12, abs_tol=1e-12)
        assert math.isclose(f[2], (1 - c) * rr * ald * ow, rel_tol=1e-12, abs_tol=1e-12)
        assert math.isclose(f[4], -ald * ud / rr, rel_tol=1e-12, abs_tol=1e-12)
        f0 = full.rhs([u, v, 0.0, vd, 0.0], w)
        assert f0[0] == 0.0 and f0[2] == 0.0 and f0[4] == 0.0
        assert math.isclose(f0[3], fb[1], rel_tol=1e-12, abs_tol=1e-12)


@pytest.mark.parametrize("ball", BALLS)
def test_full_with_alpha_zero_u_equation_is_mirrored_beam(ball):
    """alpha = 0: u'' = c (u beta'^2 + g sin beta) - r beta'', the beam with alpha -> -beta
    (Rentsch p. 23: signs change in all but the quadratic terms); v'' = (1 - c) r beta' omega_w."""
    full, beam = RentschFull(ball, d=0.05), BeamNonlinear(ball)
    rng = np.random.default_rng(22)
    for _ in range(300):
        u, v, ud, vd = *rng.uniform(-0.3, 0.3, 2), *rng.uniform(-1, 1, 2)
        ow = rng.uniform(-20, 20)
        be, bed, bedd = rng.uniform(-0.6, 0.6), rng.uniform(-3, 3), rng.uniform(-30, 30)
        f = full.rhs([u, v, ud, vd, ow], [0.0, 0.0, 0.0, be, bed, bedd])
        fb = beam.rhs([u, ud], [-be, -bed, -bedd])
        assert math.isclose(f[2], fb[1], rel_tol=1e-12, abs_tol=1e-12)
        assert math.isclose(f[3], (1 - ball.c) * ball.r * bed * ow, rel_tol=1e-12, abs_tol=1e-12)


# ======================================================================================
# Linearisation at rest
def _compare(A, B, A_ref, B_ref, what):
    np.testing.assert_allclose(A, A_ref, rtol=0, atol=1e-7, err_msg=what + " (states)")
    np.testing.assert_allclose(B, B_ref, rtol=0, atol=1e-7, err_msg=what + " (inputs)")


@pytest.mark.parametrize("ball", BALLS)
def test_jacobians_at_rest_equal_linear_models(ball):
    dd = 0.05
    # full -> RentschLinear (omega_w decouples at rest: its row and column are zero)
    A, B = num_jacobian(RentschFull(ball, d=dd), [0] * 5, [0] * 6)
    Al, Bl = num_jacobian(RentschLinear(ball, d=dd), [0] * 4, [0] * 6)
    _compare(A[:4, :4], B[:4], Al, Bl, "full")
    assert np.all(A[4] == 0) and np.all(A[:, 4] == 0) and np.all(B[4] == 0)
    # the closed form of eq 3.53/3.54
    cg = ball.c * G
    Bl_ref = np.zeros((4, 6))
    Bl_ref[2, 3], Bl_ref[2, 5] = cg, -ball.r
    Bl_ref[3, 0], Bl_ref[3, 2] = -cg, ball.r
    Al_ref = np.zeros((4, 4))
    Al_ref[0, 2] = Al_ref[1, 3] = 1
    _compare(Al, Bl, Al_ref, Bl_ref, "linear closed form")
    # reduced -> double integrator
    A, B = num_jacobian(RentschReduced(ball, d=dd), [0] * 4, [0] * 6)
    Ad, Bd = num_jacobian(RentschDoubleIntegrator(ball, d=dd), [0] * 4, [0] * 6)
    _compare(A, B, Ad, Bd, "reduced")
    Bd_ref = np.zeros((4, 6))
    Bd_ref[2, 3], Bd_ref[3, 0] = cg, -cg
    _compare(Ad, Bd, Al_ref, Bd_ref, "double integrator closed form")
    # beam -> beam linear (eq 3.13)
    A, B = num_jacobian(BeamNonlinear(ball, d=dd), [0, 0], [0, 0, 0])
    Ab, Bb = num_jacobian(BeamLinear(ball, d=dd), [0, 0], [0, 0, 0])
    _compare(A, B, Ab, Bb, "beam")
    _compare(Ab, Bb, np.array([[0, 1], [0, 0]]), np.array([[0, 0, 0], [-cg, 0, ball.r]]),
             "beam linear closed form")


def ker_linearisation(model):
    """Closed form at rest (x = y = 0, angles and rates 0, F = 0):
    x'' = -A g th_x, th_x'' = (a1 F1 + a2 F2 - m g x)/Jx, likewise y with b1, b2, Jy."""
    m, g, Ac = model.ball.m, model.g, model.ball.c
    p = model.plate
    Jx, Jy = p.J_px + model.ball.J, p.J_py + model.ball.J
    A = np.zeros((8, 8))
    A[0, 1] = A[2, 3] = A[4, 5] = A[6, 7] = 1.0
    A[1, 2] = -Ac * g
    A[3, 0] = -m * g / Jx
    A[5, 6] = -Ac * g
    A[7, 4] = -m * g / Jy
    B = np.zeros((8, 2))
    B[3] = [p.a1 / Jx, p.a2 / Jx]
    B[7] = [p.b1 / Jy, p.b2 / Jy]
    return A, B


def test_ker_jacobians_at_rest():
    from cosim.models.ker import KerParams
    for plate in (KerParams(), KerParams(a1=0.2, b1=0.03, a2=-0.02, b2=0.17)):
        A_ref, B_ref = ker_linearisation(KerCoupled(plate=plate))
        for model in (KerCoupled(plate=plate), KerDecoupled(plate=plate)):
            A, B = num_jacobian(model, [0] * 8, [0, 0])
            _compare(A, B, A_ref, B_ref, model.name)


# ======================================================================================
# Small excitations: the linear models are the first-order approximation
def _simulate(model, w_of_t, T=2.0):
    x0 = model.initial_state({}, w_of_t(0.0))
    ts = np.linspace(0.0, T, 401)
    sol = solve_ivp(lambda t, x: model.rhs(x, w_of_t(t)), (0.0, T), x0, method="DOP853",
                    rtol=1e-10, atol=1e-13, t_eval=ts)
    assert sol.success
    return sol.y[:2]


def _plate_motion(eps):
    wa, wb, ph = 2 * math.pi * 0.8, 2 * math.pi * 1.1, 0.4

    def w(t):
        return [eps * math.sin(wa * t), eps * wa * math.cos(wa * t), -eps * wa ** 2 * math.sin(wa * t),
                eps * math.sin(wb * t + ph), eps * wb * math.cos(wb * t + ph),
                -eps * wb ** 2 * math.sin(wb * t + ph)]
    return w


@pytest.mark.parametrize("dd", [0.0, 0.05])
@pytest.mark.parametrize("pair", ["full", "reduced"])
def test_small_excitation_nonlinear_minus_linear_is_second_order(pair, dd):
    """The deviation from the linear model grows at least like eps^2 while the linear
    response doubles with eps. With d = 0 every neglected term is cubic (doubling eps
    multiplies the deviation by ~8); with d != 0 the centrifugal (v + d) alpha'^2 and
    (v + d) alpha'' sin beta terms are quadratic (ratio -> 4 as eps -> 0; at larger eps the
    cubic terms, of opposite sign, pull it below 4, so eps is small there)."""
    ball = Ball(m=0.05, r=0.015, hollow=False)
    if pair == "full":
        nl, lin = RentschFull(ball, d=dd), RentschLinear(ball, d=dd)
    else:
        nl, lin = RentschReduced(ball, d=dd), RentschDoubleIntegrator(ball, d=dd)
    eps = 0.02 if dd == 0.0 else 0.001
    dev, resp = [], []
    for e in (eps, 2 * eps):
        y_nl, y_lin = _simulate(nl, _plate_motion(e)), _simulate(lin, _plate_motion(e))
        dev.append(np.max(np.abs(y_nl - y_lin)))
        resp.append(np.max(np.abs(y_lin)))
    assert math.isclose(resp[1] / resp[0], 2.0, rel_tol=1e-6)
    assert dev[0] < 0.01 * resp[0]                      # linear is a close approximation
    ratio = dev[1] / dev[0]
    if dd == 0.0:
        assert ratio >= 7.5, f"deviation ratio {ratio:.3f} (cubic expected for d = 0)"
    else:
        assert 3.8 <= ratio <= 4.2, f"deviation ratio {ratio:.3f} (quadratic expected)"


# ======================================================================================
# Rest and still tilted plate
def _all_models(ball):
    return [RentschFull(ball, d=0.04), RentschReduced(ball, d=0.04), RentschLinear(ball),
            RentschDoubleIntegrator(ball), BeamNonlinear(ball, d=0.04), BeamLinear(ball)]


@pytest.mark.parametrize("ball", BALLS)
def test_rest_on_level_plate_is_equilibrium(ball):
    for model in _all_models(ball) + [KerCoupled(ball), KerDecoupled(ball)]:
        n, nw = len(model.states), len(model.inputs)
        assert model.rhs([0.0] * n, [0.0] * nw) == [0.0] * n, model.name
    # at rest anywhere on a still level plate, spinning about the normal or not
    rng = np.random.default_rng(23)
    for _ in range(20):
        u, v = rng.uniform(-0.3, 0.3, 2)
        for model in _all_models(ball)[:4]:
            x = [u, v, 0.0, 0.0] + ([rng.uniform(-30, 30)] if len(model.states) == 5 else [])
            f = model.rhs(x, [0.0] * 6)
            assert f[:4] == [0.0] * 4 and (len(f) == 4 or f[4] == 0.0), model.name
        for model in _all_models(ball)[4:]:
            assert model.rhs([u, 0.0], [0.0] * 3) == [0.0, 0.0]


@pytest.mark.parametrize("ball", BALLS)
def test_still_tilted_plate_acceleration(ball):
    """u'' = c g cos(alpha) sin(beta) (~ +c g beta), v'' = -c g sin(alpha) (~ -c g alpha),
    wherever the ball is and however it spins, as long as it is at rest on a still plate."""
    c, cg = ball.c, ball.c * G
    rng = np.random.default_rng(24)
    for _ in range(50):
        al, be = rng.uniform(-0.3, 0.3, 2)
        u, v = rng.uniform(-0.3, 0.3, 2)
        w = [al, 0.0, 0.0, be, 0.0, 0.0]
        for model in (RentschFull(ball, d=0.04), RentschReduced(ball, d=0.04)):
            x = [u, v, 0.0, 0.0] + ([rng.uniform(-30, 30)] if model.name == "full" else [])
            f = model.rhs(x, w)
            assert math.isclose(f[2], cg * math.cos(al) * math.sin(be), rel_tol=1e-12, abs_tol=1e-15)
            assert math.isclose(f[3], -cg * math.sin(al), rel_tol=1e-12, abs_tol=1e-15)
        for model in (RentschLinear(ball), RentschDoubleIntegrator(ball)):
            f = model.rhs([u, v, 0.0, 0.0], w)
            assert math.isclose(f[2], cg * be, rel_tol=1e-12) and math.isclose(f[3], -cg * al, rel_tol=1e-12)
        f = BeamNonlinear(ball, d=0.04).rhs([u, 0.0], [al, 0.0, 0.0])
        assert math.isclose(f[1], -cg * math.sin(al), rel_tol=1e-12, abs_tol=1e-15)
        assert math.isclose(BeamLinear(ball).rhs([u, 0.0], [al, 0.0, 0.0])[1], -cg * al, rel_tol=1e-12)
    # direction: beta > 0 sends the ball to +u, alpha > 0 to -v
    f = RentschFull(ball).rhs([0.0] * 5, [0.0, 0, 0, 0.1, 0, 0])
    assert f[2] > 0 and f[3] == 0
    f = RentschFull(ball).rhs([0.0] * 5, [0.1, 0, 0, 0.0, 0, 0])
    assert f[3] < 0 and f[2] == 0
    assert math.isclose(c, ball.m * ball.r ** 2 / (ball.m * ball.r ** 2 + ball.J))


def test_ker_still_tilted_plate_acceleration():
    """Ker: x'' = -A g sin(th_x) with the plate still (ball at the pivot, F = 0: the plate
    stays still); th_x > 0 raises the +x side, so the ball rolls to -x."""
    for model in (KerCoupled(), KerDecoupled()):
        A = model.ball.c
        f = model.rhs([0.0, 0.0, 0.05, 0.0, 0.0, 0.0, -0.03, 0.0], [0.0, 0.0])
        assert math.isclose(f[1], -A * G * math.sin(0.05), rel_tol=1e-12)
        assert math.isclose(f[5], -A * G * math.sin(-0.03), rel_tol=1e-12)
        assert f[3] == 0.0 and f[7] == 0.0
        assert f[1] < 0 < f[5]


# ======================================================================================
# Spin
@pytest.mark.parametrize("ball", BALLS)
def test_spin_eq_3_35(ball):
    """omega_w' = Omega_v omega_u - Omega_u omega_v, Omega = (alpha' cos b, beta', alpha' sin b)."""
    model = RentschFull(ball, d=0.03)
    rng = np.random.default_rng(25)
    for _ in range(300):
        x = [*rng.uniform(-0.3, 0.3, 2), *rng.uniform(-1, 1, 2), rng.uniform(-30, 30)]
        w = [rng.uniform(-0.6, 0.6), rng.uniform(-3, 3), rng.uniform(-30, 30),
             rng.uniform(-0.6, 0.6), rng.uniform(-3, 3), rng.uniform(-30, 30)]
        Wu, Wv = w[1] * math.cos(w[3]), w[4]
        y = model.output(x, w)
        ou_, ov_ = y[4], y[5]
        # the outputs satisfy the rolling constraint u' = r(omega_v - Omega_v), v' = -r(omega_u - Omega_u)
        assert math.isclose(x[2], ball.r * (ov_ - Wv), rel_tol=1e-12, abs_tol=1e-12)
        assert math.isclose(x[3], -ball.r * (ou_ - Wu), rel_tol=1e-12, abs_tol=1e-12)
        assert math.isclose(model.rhs(x, w)[4], Wv * ou_ - Wu * ov_, rel_tol=1e-12, abs_tol=1e-12)


def test_spin_initial_state_is_relative_to_plate():
    model = RentschFull()
    w0 = [0.1, 2.0, 0.0, 0.3, 0.0, 0.0]
    x0 = model.initial_state({"omega_w0": 1.5}, w0)
    assert math.isclose(x0[4], 2.0 * math.sin(0.3) + 1.5)


# ======================================================================================
# Energy
def _energy_full(ball, dd, al, be):
    ca, sa, cb, sb = math.cos(al), math.sin(al), math.cos(be), math.sin(be)

    def E(x):
        u, v, ud, vd, ow = x
        ou_, ov_ = -vd / ball.r, ud / ball.r          # Omega = 0
        z = -ca * sb * u + sa * (v + dd) + ca * cb * ball.r   # third row of T (u, v + d, r)
        return (0.5 * ball.m * (ud ** 2 + vd ** 2) + 0.5 * ball.J * (ou_ ** 2 + ov_ ** 2 + ow ** 2)
                + ball.m * G * z)
    return E


@pytest.mark.parametrize("ball", BALLS[:2])
def test_energy_conserved_full_on_still_tilted_plate(ball):
    al, be, dd = 0.04, -0.03, 0.05
    model = RentschFull(ball, d=dd)
    w = [al, 0.0, 0.0, be, 0.0, 0.0]
    x0 = [0.02, -0.01, 0.1, -0.05, 3.0]
    sol = solve_ivp(lambda t, x: model.rhs(x, w), (0, 2.0), x0, method="DOP853",
                    rtol=1e-12, atol=1e-14, dense_output=False, t_eval=np.linspace(0, 2, 201))
    E = _energy_full(ball, dd, al, be)
    Es = np.array([E(sol.y[:, k]) for k in range(sol.y.shape[1])])
    kin = max(0.5 * ball.m * (sol.y[2, k] ** 2 + sol.y[3, k] ** 2) for k in range(sol.y.shape[1]))
    assert kin > 1e-3 * ball.m                               # the ball really moves
    assert np.max(np.abs(Es - Es[0])) / kin < 1e-8
    assert np.allclose(sol.y[4], 3.0, rtol=0, atol=1e-12)    # spin constant on a still plate


def test_energy_conserved_reduced_and_beam_on_still_tilted_plate():
    ball = Ball(m=0.05, r=0.015, hollow=False)
    al, be, dd = 0.04, -0.03, 0.05
    k = ball.m + ball.J / ball.r ** 2
    red = RentschReduced(ball, d=dd)
    w = [al, 0.0, 0.0, be, 0.0, 0.0]
    sol = solve_ivp(lambda t, x: red.rhs(x, w), (0, 2.0), [0.02, -0.01, 0.1, -0.05],
                    method="DOP853", rtol=1e-12, atol=1e-14, t_eval=np.linspace(0, 2, 201))
    u, v, ud, vd = sol.y
    E = 0.5 * k * (ud ** 2 + vd ** 2) + ball.m * G * (-math.cos(al) * math.sin(be) * u
                                                       + math.sin(al) * (v + dd))
    assert np.max(np.abs(E - E[0])) / np.max(0.5 * k * (ud ** 2 + vd ** 2)) < 1e-8
    beam = BeamNonlinear(ball, d=dd)
    sol = solve_ivp(lambda t, x: beam.rhs(x, [al, 0.0, 0.0]), (0, 2.0), [0.02, 0.1],
                    method="DOP853", rtol=1e-12, atol=1e-14, t_eval=np.linspace(0, 2, 201))
    u, ud = sol.y
    E = 0.5 * k * ud ** 2 + ball.m * G * (u + dd) * math.sin(al)
    assert np.max(np.abs(E - E[0])) / np.max(0.5 * k * ud ** 2) < 1e-8


def _ker_energy(model):
    m, R, Jb = model.ball.m, model.ball.r, model.ball.J
    p, g = model.plate, model.g

    def E(X):
        x, xd, tx, txd, y, yd, ty, tyd = X
        K = 0.5 * (p.J_px * txd ** 2 + p.J_py * tyd ** 2 + Jb * (txd ** 2 + tyd ** 2)
                   + m * (x * txd + y * tyd) ** 2 + (m + Jb / R ** 2) * (xd ** 2 + yd ** 2))
        return K, K + m * g * (x * math.sin(tx) + y * math.sin(ty))
    return E


def test_ker_coupled_energy_conserved_with_free_plate():
    """F1 = F2 = 0: K (eq 5) + m g (x sin th_x + y sin th_y) is a constant of the coupled
    model, a check of its 2x2 mass-matrix solve and of every coupling term."""
    model = KerCoupled(half_sizes=None)
    E = _ker_energy(model)
    # the free plate is unstable (about e^4 per second): short run from a small start
    X0 = [0.005, 0.01, 0.002, 0.005, -0.003, -0.008, -0.001, -0.003]
    T = 0.8
    sol = solve_ivp(lambda t, X: model.rhs(X, [0.0, 0.0]), (0, T), X0, method="DOP853",
                    rtol=1e-12, atol=1e-14, t_eval=np.linspace(0, T, 401))
    assert sol.success
    vals = np.array([E(sol.y[:, k]) for k in range(sol.y.shape[1])])
    K, Etot = vals[:, 0], vals[:, 1]
    assert np.max(np.abs(sol.y[[0, 4]])) < 0.19             # ball on the plate
    assert 0.05 < np.max(np.abs(sol.y[[2, 6]])) < 0.5       # the plate tilts substantially
    assert np.max(K) - np.min(K) > 1e-4 * np.max(K)         # energy is exchanged
    assert np.max(np.abs(Etot - Etot[0])) / np.max(K) < 1e-8
    # the decoupled model drops coupling terms: it conserves its own per-axis energies
    # (each axis with the other ball coordinate removed) but not the coupled one
    dec = KerDecoupled(half_sizes=None)
    sol = solve_ivp(lambda t, X: dec.rhs(X, [0.0, 0.0]), (0, T), X0, method="DOP853",
                    rtol=1e-12, atol=1e-14, t_eval=np.linspace(0, T, 401))
    m, R, Jb, p = dec.ball.m, dec.ball.r, dec.ball.J, dec.plate
    x, xd, tx, txd, y, yd, ty, tyd = sol.y
    Ex = 0.5 * ((p.J_px + Jb + m * x ** 2) * txd ** 2 + (m + Jb / R ** 2) * xd ** 2) \
        + m * G * x * np.sin(tx)
    Ey = 0.5 * ((p.J_py + Jb + m * y ** 2) * tyd ** 2 + (m + Jb / R ** 2) * yd ** 2) \
        + m * G * y * np.sin(ty)
    scale = np.max(K)
    assert np.max(np.abs(Ex - Ex[0])) / scale < 1e-8 and np.max(np.abs(Ey - Ey[0])) / scale < 1e-8


def test_ker_plate_held_static_by_actuators():
    """F1 a1 = m g x, F2 b2 = m g y (a2 = b1 = 0) cancels the ball's torque on the plate: the
    plate stays at its tilt and the ball runs the parabola x0 + x0' t - A g sin(th_x) t^2/2."""
    for model in (KerCoupled(half_sizes=None), KerDecoupled(half_sizes=None)):
        m, g, A, p = model.ball.m, model.g, model.ball.c, model.plate
        tx0, ty0 = 0.05, -0.03
        X0 = [0.03, 0.05, tx0, 0.0, -0.02, -0.04, ty0, 0.0]

        def rhs(t, X):
            return model.rhs(X, [m * g * X[0] / p.a1, m * g * X[4] / p.b2])
        ts = np.linspace(0, 1.0, 101)
        sol = solve_ivp(rhs, (0, 1.0), X0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=ts)
        assert np.max(np.abs(sol.y[3])) < 1e-12 and np.max(np.abs(sol.y[7])) < 1e-12
        assert np.max(np.abs(sol.y[2] - tx0)) < 1e-12
        x_exact = X0[0] + X0[1] * ts - 0.5 * A * g * math.sin(tx0) * ts ** 2
        y_exact = X0[4] + X0[5] * ts - 0.5 * A * g * math.sin(ty0) * ts ** 2
        assert np.max(np.abs(sol.y[0] - x_exact)) < 1e-10
        assert np.max(np.abs(sol.y[4] - y_exact)) < 1e-10
