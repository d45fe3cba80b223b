"""Independent symbolic derivations (sympy) of the analytic plant models.

Nothing here starts from a printed equation of motion: every model is derived anew
from positions, energies or the Newton-Euler laws, so that the tests can check both the
hand-written right-hand sides of this package and the printed equations of the seeds
(Rentsch 1998 ch. 3; Ker, Lin & Wang 2007 §IV) against the same independent result.
The misprints found this way are listed in docs/seed-errata.md.

Derivations (each cached, computed on first use; sympy is only needed here):

* :func:`beam_lagrange` -- ball on beam (Rentsch §3.1) by Lagrange from the centre
  position x = (u + d) cos a - r sin a, y = (u + d) sin a + r cos a and the rolling
  condition omega = u'/r - a' (eq 3.9); d is the offset of the pivot along the beam
  as in models/beam.py (Rentsch: d = 0).
* :func:`reduced_lagrange` -- reduced plate model (Rentsch §3.3, eq 3.72/3.73) by
  Lagrange; the velocity squared is computed from the position T_alpha T_beta (u, v+d, 0),
  omega^2 = (u'^2 + v'^2)/r^2, potential m g z.
* :func:`full_newton_euler` -- full plate model (Rentsch §3.2) by Newton-Euler. The plate
  rate is taken from T^-1 T' (not from eq 3.25), the acceleration of the centre
  rho = (u, v + d, r) from T^-1 d^2/dt^2 (T rho) (not from eq 3.28), the rolling condition
  from equating the velocity of the ball's contact point with that of the plate point
  under it; the linear system for u'', v'', omega', R is solved symbolically.
* :func:`ker_lagrange` -- Ker's coupled model from the kinetic energy eq 5 and the
  potential V = m g (x sin th_x + y sin th_y) - (F1 a1 + F2 a2) sin th_x
  - (F1 b1 + F2 b2) sin th_y (``potential_sign=-1`` uses the printed eq 6 instead);
  ``coupled=False`` gives eq 10/11 as the Lagrange equations of one axis alone.
* :func:`ker_full_lagrange` -- Ker's force-driven plate with the ball as a rolling sphere
  r above the surface (models/ker_full.py): the plate by Lagrange from its kinetic energy,
  with the actuator forces and the ball's contact force as generalized forces by virtual
  work; the ball by the Newton-Euler result of :func:`full_newton_euler` (rolling without
  slip is nonholonomic, so the ball cannot enter a Lagrangian with the constraint
  substituted).

Numeric right-hand sides in the state order of the models: :func:`beam_rhs`,
:func:`reduced_rhs`, :func:`full_rhs` (minimal state of models/rentsch_full.py),
:func:`full_accelerations` (general state with omega_u, omega_v, omega_w), :func:`ker_rhs`,
:func:`ker_full_rhs`.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

# --------------------------------------------------------------------------------------
# Symbols
t = sp.Symbol("t", real=True)
m, r, J, g = sp.symbols("m r J g", positive=True)
d = sp.Symbol("d", real=True)

a, ad, add = sp.symbols("alpha alpha_dot alpha_ddot", real=True)
b, bd, bdd = sp.symbols("beta beta_dot beta_ddot", real=True)
u, ud, udd = sp.symbols("u u_dot u_ddot", real=True)
v, vd, vdd = sp.symbols("v v_dot v_ddot", real=True)
ou, ov, ow = sp.symbols("omega_u omega_v omega_w", real=True)
oud, ovd, owd = sp.symbols("omega_u_dot omega_v_dot omega_w_dot", real=True)
Ru, Rv, Rw = sp.symbols("R_u R_v R_w", real=True)

#: chain rule table d/dt: symbol -> its time derivative
_DDT = {a: ad, ad: add, b: bd, bd: bdd, u: ud, ud: udd, v: vd, vd: vdd,
        ou: oud, ov: ovd, ow: owd}

# Ker's symbols
mb, Rb, Jb, Jpx, Jpy = sp.symbols("m_b R_b J_b J_px J_py", positive=True)
a1, b1, a2, b2, F1, F2 = sp.symbols("a1 b1 a2 b2 F1 F2", real=True)
x, xd, xdd, y, yd, ydd = sp.symbols("x x_dot x_ddot y y_dot y_ddot", real=True)
tx, txd, txdd, ty, tyd, tydd = sp.symbols(
    "theta_x theta_x_dot theta_x_ddot theta_y theta_y_dot theta_y_ddot", real=True)

KINEMATIC = (a, ad, add, b, bd, bdd)


def _fn(name):
    return sp.Function(name, real=True)(t)


def _to_symbols(expr, table):
    """Replace f(t), f'(t), f''(t) by the symbols of ``table`` [(f, (s0, s1, s2)), ...]."""
    for k in (2, 1):
        expr = expr.subs({f.diff(t, k): syms[k] for f, syms in table})
    return expr.subs({f: syms[0] for f, syms in table})


def ddt(expr):
    """Total time derivative of an expression in the symbols (chain rule over _DDT)."""
    return sum(sp.diff(expr, s) * sd for s, sd in _DDT.items() if expr.has(s))


def T_alpha(angle):
    """Rotation about the fixed x axis (Rentsch eq 3.16)."""
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def T_beta(angle):
    """Rotation about the turned v axis (Rentsch eq 3.17)."""
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def skew(w):
    return sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def _lagrange(L, coords):
    """Euler-Lagrange expressions d/dt dL/dq' - dL/dq for the functions ``coords``."""
    return [sp.diff(L.diff(q.diff(t)), t) - L.diff(q) for q in coords]


def trig_reduce(expr):
    """Canonical form of a polynomial in sines and cosines: expand and replace
    sin(z)^2 by 1 - cos(z)^2 (exact; fast where trigsimp is slow)."""
    expr = sp.expand(expr)
    expr = expr.replace(
        lambda e: e.is_Pow and isinstance(e.base, sp.sin) and e.exp.is_Integer and e.exp >= 2,
        lambda e: (1 - sp.cos(e.base.args[0]) ** 2) ** (e.exp // 2) * e.base ** (e.exp % 2))
    return sp.expand(expr)


def _solve_linear(eqs, unknowns):
    A, rhs = sp.linear_eq_to_matrix([trig_reduce(e) for e in eqs], list(unknowns))
    sol = A.LUsolve(rhs)
    return [sp.cancel(trig_reduce(sp.cancel(s))) for s in sol]


# --------------------------------------------------------------------------------------
# Plate kinematics
@lru_cache(maxsize=None)
def plate_kinematics():
    """T = T_alpha T_beta and, in symbols, T^-1 T' (= Omega~) and T^-1 T'' (= Omega~' + Omega~^2).

    Returns a dict with ``T`` (symbols a, b), ``TtTd``, ``TtTdd`` (reduced by :func:`trig_reduce`),
    ``Omega`` (the vector of the skew matrix T^-1 T'), ``Omega_dot`` (its derivative).
    """
    A, B = _fn("alpha_t"), _fn("beta_t")
    tab = [(A, (a, ad, add)), (B, (b, bd, bdd))]
    T = T_alpha(A) * T_beta(B)
    TtTd = (T.T * T.diff(t)).applyfunc(lambda e: trig_reduce(_to_symbols(e, tab)))
    TtTdd = (T.T * T.diff(t, 2)).applyfunc(lambda e: trig_reduce(_to_symbols(e, tab)))
    if (TtTd + TtTd.T).applyfunc(trig_reduce) != sp.zeros(3, 3):
        raise AssertionError("T^-1 T' is not skew-symmetric")
    Omega = sp.Matrix([TtTd[2, 1], TtTd[0, 2], TtTd[1, 0]])
    return {"T": _to_symbols(T, tab), "Td": _to_symbols(T.diff(t), tab), "TtTd": TtTd,
            "TtTdd": TtTdd, "Omega": Omega, "Omega_dot": Omega.applyfunc(ddt)}


# --------------------------------------------------------------------------------------
# Ball and beam
@lru_cache(maxsize=None)
def beam_lagrange():
    """u'' of the ball on the beam, derived by Lagrange (symbols u, u_dot, alpha...; m r J g d)."""
    U, A = _fn("u_t"), _fn("alpha_t")
    s = U + d
    X = s * sp.cos(A) - r * sp.sin(A)
    Y = s * sp.sin(A) + r * sp.cos(A)
    omega = U.diff(t) / r - A.diff(t)
    L = m / 2 * (X.diff(t) ** 2 + Y.diff(t) ** 2) + J / 2 * omega ** 2 - m * g * Y
    (eq,) = _lagrange(L, [U])
    eq = _to_symbols(eq, [(U, (u, ud, udd)), (A, (a, ad, add))])
    (sol,) = _solve_linear([eq], [udd])
    return {"u_ddot": sol, "L": L}


# --------------------------------------------------------------------------------------
# Reduced plate model
@lru_cache(maxsize=None)
def reduced_lagrange():
    """u'', v'' of Rentsch's reduced model by Lagrange (contact point = centre, no spin).

    Returns a dict with ``u_ddot``, ``v_ddot``, the computed velocity squared ``v2`` and
    the position ``p`` of the ball, all in symbols.
    """
    U, V, A, B = _fn("u_t"), _fn("v_t"), _fn("alpha_t"), _fn("beta_t")
    tab = [(U, (u, ud, udd)), (V, (v, vd, vdd)), (A, (a, ad, add)), (B, (b, bd, bdd))]
    p = T_alpha(A) * T_beta(B) * sp.Matrix([U, V + d, 0])
    pd = p.diff(t)
    v2 = trig_reduce(pd.dot(pd))
    L = m / 2 * v2 + J / (2 * r ** 2) * (U.diff(t) ** 2 + V.diff(t) ** 2) - m * g * p[2]
    eqs = [_to_symbols(sp.expand(e), tab) for e in _lagrange(L, [U, V])]
    su, sv = _solve_linear(eqs, [udd, vdd])
    return {"u_ddot": su, "v_ddot": sv, "v2": _to_symbols(v2, tab), "p": _to_symbols(p, tab),
            "pd": _to_symbols(pd, tab), "pdd": _to_symbols(p.diff(t, 2), tab)}


# --------------------------------------------------------------------------------------
# Full plate model
@lru_cache(maxsize=None)
def full_newton_euler():
    """Rentsch's full model by Newton-Euler with the reaction force eliminated.

    Plate coordinates throughout. Returns a dict with

    * ``acc``: T^-1 d^2/dt^2 (T rho) for rho = (u, v + d, r) (relative u'', v'' symbols);
    * ``grav``: T^-1 (0, 0, -g);
    * ``constraint``: the three components of T^-1 (v_contact,ball - v_contact,plate);
    * ``omega_uv``: the solution of the constraint for (omega_u, omega_v);
    * ``general``: dict of u'', v'', omega' (3), R (3) in terms of u, v, u', v',
      omega_u, omega_v, omega_w and the inputs (valid on the constraint manifold);
    * ``minimal``: u'', v'', omega_w' with omega_u, omega_v eliminated by the constraint.
    """
    K = plate_kinematics()
    T, W, WW = K["T"], K["TtTd"], K["TtTdd"]
    rho = sp.Matrix([u, v + d, r])
    rho_d = sp.Matrix([ud, vd, 0])
    rho_dd = sp.Matrix([udd, vdd, 0])
    # T^-1 d^2/dt^2 (T rho) = T^-1 T'' rho + 2 T^-1 T' rho' + rho''
    acc = WW * rho + 2 * W * rho_d + rho_dd
    grav = T.T * sp.Matrix([0, 0, -g])
    R = sp.Matrix([Ru, Rv, Rw])
    om = sp.Matrix([ou, ov, ow])
    om_d = sp.Matrix([oud, ovd, owd])
    e_w = sp.Matrix([0, 0, 1])
    newton = m * acc - m * grav - R
    # J T^-1 d/dt(T omega) = T^-1 ((T(-r e_w)) x (T R)) = (-r e_w) x R   (T is a rotation)
    euler = J * (W * om + om_d) - (-r * e_w).cross(R)
    # no slip: velocity of the ball's material point at the contact equals that of the
    # plate point under it (plate point has constant plate coordinates (u, v + d, 0))
    v_centre = W * rho + rho_d                       # T^-1 d/dt (T rho)
    v_ball_contact = v_centre + om.cross(-r * e_w)
    v_plate_point = W * sp.Matrix([u, v + d, 0])
    constraint = (v_ball_contact - v_plate_point).applyfunc(sp.expand)
    if trig_reduce(constraint[2]) != 0:
        raise AssertionError("normal component of the rolling constraint is not identically 0")
    sol_uv = sp.solve([constraint[0], constraint[1]], [ou, ov], dict=True)[0]
    eqs = list(newton) + list(euler) + [ddt(constraint[0]), ddt(constraint[1])]
    unknowns = [udd, vdd, oud, ovd, owd, Ru, Rv, Rw]
    sol = _solve_linear(eqs, unknowns)
    general = dict(zip(["u_ddot", "v_ddot", "omega_u_dot", "omega_v_dot", "omega_w_dot",
                        "R_u", "R_v", "R_w"], sol))
    minimal = {k: sp.cancel(general[k].subs(sol_uv))
               for k in ("u_ddot", "v_ddot", "omega_w_dot")}
    return {"acc": acc.applyfunc(sp.expand), "grav": grav, "constraint": constraint,
            "omega_uv": (sol_uv[ou], sol_uv[ov]), "general": general, "minimal": minimal,
            "newton": newton, "euler": euler}


# --------------------------------------------------------------------------------------
# Ker, Lin & Wang
@lru_cache(maxsize=None)
def ker_lagrange(potential_sign: int = 1, coupled: bool = True):
    """Accelerations of Ker's plate model by Lagrange from eq 5.

    ``potential_sign=+1``: V = m g (x sin th_x + y sin th_y) - (F1 a1 + F2 a2) sin th_x
    - (F1 b1 + F2 b2) sin th_y; ``-1``: the printed eq 6 (W = -V used as potential).
    ``coupled=False``: each axis alone (y = 0 in the x equations and vice versa), the
    two ball-and-beam systems of eq 10/11.
    Returns a dict with ``x_ddot, theta_x_ddot, y_ddot, theta_y_ddot`` (symbols), and
    ``K``, ``V`` in symbols.
    """
    X, Y, TX, TY = _fn("x_t"), _fn("y_t"), _fn("thx_t"), _fn("thy_t")
    tab = [(X, (x, xd, xdd)), (Y, (y, yd, ydd)), (TX, (tx, txd, txdd)), (TY, (ty, tyd, tydd))]

    def energies(Xf, Yf):
        K = sp.Rational(1, 2) * (Jpx * TX.diff(t) ** 2 + Jpy * TY.diff(t) ** 2
                                 + Jb * (TX.diff(t) ** 2 + TY.diff(t) ** 2)
                                 + mb * (Xf * TX.diff(t) + Yf * TY.diff(t)) ** 2
                                 + (mb + Jb / Rb ** 2) * (Xf.diff(t) ** 2 + Yf.diff(t) ** 2))
        V = (mb * g * (Xf * sp.sin(TX) + Yf * sp.sin(TY))
             - (F1 * a1 + F2 * a2) * sp.sin(TX) - (F1 * b1 + F2 * b2) * sp.sin(TY))
        return K, V

    if coupled:
        K, V = energies(X, Y)
        eqs = _lagrange(K - potential_sign * V, [X, TX, Y, TY])
    else:
        Kx, Vx = energies(X, sp.Integer(0))
        Ky, Vy = energies(sp.Integer(0), Y)
        # one axis each: drop the other plate angle from each Lagrangian
        Kx, Vx = Kx.subs(TY, 0).doit(), Vx.subs(TY, 0)
        Ky, Vy = Ky.subs(TX, 0).doit(), Vy.subs(TX, 0)
        ex = _lagrange(Kx - potential_sign * Vx, [X, TX])
        ey = _lagrange(Ky - potential_sign * Vy, [Y, TY])
        eqs = ex + ey
        K, V = energies(X, Y)
    eqs = [_to_symbols(sp.expand(e), tab) for e in eqs]
    sol = _solve_linear(eqs, [xdd, txdd, ydd, tydd])
    out = dict(zip(["x_ddot", "theta_x_ddot", "y_ddot", "theta_y_ddot"], sol))
    out["K"] = _to_symbols(K, tab)
    out["V"] = _to_symbols(V, tab)
    return out


@lru_cache(maxsize=None)
def ker_full_lagrange():
    """The plate equations of Ker's plant with the ball rolling r above the surface.

    Gimbal of models/exudyn (Ker's theta_y about the fixed x axis, then -theta_x about
    the turned y axis): T = T_alpha T_beta with alpha = theta_y, beta = -theta_x. The plate
    (inertia diag(J_py, J_px, J_pz) in its own axes, centre of mass at the pivot) has the
    kinetic energy K = Omega^T J_p Omega / 2, Omega from T^-1 T'. Generalized forces by
    virtual work, Q_q = sum F . d(position)/dq: the vertical actuator forces F_i at the
    plate points (a_i, b_i, 0), and the force -T R of the ball on the plate at the plate
    point (u, v, 0) under the ball, R the contact force on the ball from
    :func:`full_newton_euler` (d = 0, omega_u and omega_v from the rolling condition).
    R holds alpha'', beta'' linearly, so the Lagrange equations
    d/dt dK/dq' - dK/dq - Q_q = 0, q = (alpha, beta), are linear in them.

    Returns a dict with ``M`` (2x2) and ``b`` (2) of M (alpha'', beta'') = b, and ``K``.
    """
    Jpz = sp.Symbol("J_pz", positive=True)
    K_ = plate_kinematics()
    T, Om = K_["T"], K_["Omega"]
    Kp = sp.Rational(1, 2) * (Jpy * Om[0] ** 2 + Jpx * Om[1] ** 2 + Jpz * Om[2] ** 2)
    N = full_newton_euler()
    G = N["general"]
    ou_, ov_ = N["omega_uv"]
    R = sp.Matrix([G[k] for k in ("R_u", "R_v", "R_w")]).subs({d: 0, ou: ou_, ov: ov_})
    P = sp.Matrix([u, v, 0])
    eqs = []
    for q, qd in ((a, ad), (b, bd)):
        inertia = ddt(sp.diff(Kp, qd)) - sp.diff(Kp, q)
        dT = T.diff(q)
        Q_act = sum(Fi * (dT * sp.Matrix([ai, bi, 0]))[2]
                    for Fi, ai, bi in ((F1, a1, b1), (F2, a2, b2)))
        Q_ball = -(T * R).dot(dT * P)
        eqs.append(sp.expand(inertia - Q_act - Q_ball))
    M, rhs = sp.linear_eq_to_matrix(eqs, [add, bdd])
    return {"M": M, "b": rhs, "K": Kp, "J_pz": Jpz}


# --------------------------------------------------------------------------------------
# Numeric right-hand sides
def _lamb(args, exprs):
    return sp.lambdify(args, exprs, modules="math")


@lru_cache(maxsize=None)
def _beam_fn():
    return _lamb((u, ud, a, ad, add, m, r, J, g, d), beam_lagrange()["u_ddot"])


def beam_rhs(m_, r_, J_, g_, d_=0.0):
    """rhs(x, w) of the derived beam model, x = (u, u'), w = (alpha, alpha', alpha'')."""
    f = _beam_fn()
    return lambda X, w: [X[1], f(X[0], X[1], w[0], w[1], w[2], m_, r_, J_, g_, d_)]


@lru_cache(maxsize=None)
def _reduced_fn():
    R = reduced_lagrange()
    return _lamb((u, v, ud, vd) + KINEMATIC + (m, r, J, g, d), [R["u_ddot"], R["v_ddot"]])


def reduced_rhs(m_, r_, J_, g_, d_=0.0):
    """rhs(x, w) of the derived reduced model, x = (u, v, u', v'), w = kinematic inputs."""
    f = _reduced_fn()

    def rhs(X, w):
        uu, vv = f(*X, *w, m_, r_, J_, g_, d_)
        return [X[2], X[3], uu, vv]
    return rhs


@lru_cache(maxsize=None)
def _full_min_fn():
    M = full_newton_euler()["minimal"]
    return _lamb((u, v, ud, vd, ow) + KINEMATIC + (m, r, J, g, d),
                 [M["u_ddot"], M["v_ddot"], M["omega_w_dot"]])


def full_rhs(m_, r_, J_, g_, d_=0.0):
    """rhs(x, w) of the derived full model in the minimal state (u, v, u', v', omega_w)."""
    f = _full_min_fn()

    def rhs(X, w):
        uu, vv, ww = f(*X, *w, m_, r_, J_, g_, d_)
        return [X[2], X[3], uu, vv, ww]
    return rhs


@lru_cache(maxsize=None)
def _full_gen_fn():
    G = full_newton_euler()["general"]
    keys = ["u_ddot", "v_ddot", "omega_u_dot", "omega_v_dot", "omega_w_dot", "R_u", "R_v", "R_w"]
    return _lamb((u, v, ud, vd, ou, ov, ow) + KINEMATIC + (m, r, J, g, d), [G[k] for k in keys])


def full_accelerations(m_, r_, J_, g_, d_=0.0):
    """f(x7, w) -> (u'', v'', omega_u', omega_v', omega_w', R_u, R_v, R_w) for
    x7 = (u, v, u', v', omega_u, omega_v, omega_w) on the rolling-constraint manifold."""
    f = _full_gen_fn()
    return lambda X, w: list(f(*X, *w, m_, r_, J_, g_, d_))


@lru_cache(maxsize=None)
def _full_omega_uv_fn():
    ouv = full_newton_euler()["omega_uv"]
    return _lamb((ud, vd) + KINEMATIC + (r,), list(ouv))


def full_omega_uv(r_):
    """f(u', v', w) -> (omega_u, omega_v) from the derived rolling constraint."""
    f = _full_omega_uv_fn()
    return lambda u_dot, v_dot, w: list(f(u_dot, v_dot, *w, r_))


KER_PARAMS = (mb, Rb, Jb, Jpx, Jpy, a1, b1, a2, b2, g)


@lru_cache(maxsize=None)
def _ker_fn(potential_sign, coupled):
    K = ker_lagrange(potential_sign, coupled)
    return _lamb((x, xd, tx, txd, y, yd, ty, tyd, F1, F2) + KER_PARAMS,
                 [K["x_ddot"], K["theta_x_ddot"], K["y_ddot"], K["theta_y_ddot"]])


def ker_rhs(params, coupled=True, potential_sign=1):
    """rhs(X, F) of Ker's model, X = (x, x', th_x, th_x', y, y', th_y, th_y'), F = (F1, F2).

    ``params`` = (m_b, R, J_b, J_px, J_py, a1, b1, a2, b2, g)."""
    f = _ker_fn(potential_sign, coupled)

    def rhs(X, w):
        xa, txa, ya, tya = f(*X, *w, *params)
        return [X[1], xa, X[3], txa, X[5], ya, X[7], tya]
    return rhs


@lru_cache(maxsize=None)
def _ker_full_fns():
    L = ker_full_lagrange()
    args = ((u, v, ud, vd, ow) + KINEMATIC + (F1, F2)
            + (m, r, J, Jpx, Jpy, L["J_pz"], a1, b1, a2, b2, g))
    plate = _lamb(args, [L["M"][0, 0], L["M"][0, 1], L["M"][1, 0], L["M"][1, 1],
                         L["b"][0], L["b"][1]])
    G = full_newton_euler()["general"]
    ou_, ov_ = full_newton_euler()["omega_uv"]
    ball = _lamb((u, v, ud, vd, ow) + KINEMATIC + (m, r, J, g),
                 [G[k].subs({d: 0, ou: ou_, ov: ov_}) for k in ("u_ddot", "v_ddot",
                                                              "omega_w_dot")])
    return plate, ball


def ker_full_rhs(m_, r_, J_, J_px_, J_py_, J_pz_, a1_, b1_, a2_, b2_, g_):
    """rhs(X, F) of the derived model, X = (x, x', th_x, th_x', y, y', th_y, th_y', omega_w),
    F = (F1, F2); alpha = th_y, beta = -th_x (the gimbal of models/exudyn)."""
    plate, ball = _ker_full_fns()

    def rhs(X, w):
        x_, xd_, tx_, txd_, y_, yd_, ty_, tyd_, ow_ = X
        kin0 = (ty_, tyd_, 0.0, -tx_, -txd_, 0.0)
        # the 2x2 matrix and right side do not depend on alpha'', beta''
        m11, m12, m21, m22, c1, c2 = plate(x_, y_, xd_, yd_, ow_, *kin0, w[0], w[1], m_, r_,
                                           J_, J_px_, J_py_, J_pz_, a1_, b1_, a2_, b2_, g_)
        det = m11 * m22 - m12 * m21
        add_ = (c1 * m22 - m12 * c2) / det
        bdd_ = (m11 * c2 - m21 * c1) / det
        kin = (ty_, tyd_, add_, -tx_, -txd_, bdd_)
        xa, ya, owa = ball(x_, y_, xd_, yd_, ow_, *kin, m_, r_, J_, g_)
        return [xd_, xa, txd_, -bdd_, yd_, ya, tyd_, add_, owa]
    return rhs


# ======================================================================================
# Contact demand of the full model (issue "contact": lift-off and friction demand)
#
# Self-contained section: the force the plate exerts on the ball while the ball rolls
# without slip, from Newton's law for the ball centre in the inertial frame,
#     F_contact = m a_centre - m g_vec            (Rentsch eq 3.31 solved for R),
# written in plate axes: F = m (T^-1 d^2/dt^2 (T rho) - T^-1 (0, 0, -g)), rho = (u, v+d, r),
# with u'', v'' those of the full model itself (``full_newton_euler()["minimal"]``), so
# the forces are expressions of the minimal state (u, v, u', v', omega_w) and the
# kinematic inputs only -- no multiplier, no differentiation of a signal. F_n (= F_w,
# positive pressing the ball away from the plate) does not contain u'', v'' at all, so
# the same expression is the normal force of a ball sliding on the plate.
@lru_cache(maxsize=None)
def full_contact_forces():
    """Contact force on the ball (plate axes) of Rentsch's full model, in symbols.

    Returns a dict with ``F_u``, ``F_v`` (tangential), ``F_n`` (normal, along the plate
    normal w) in the symbols u, v, u_dot, v_dot, omega_w, the kinematic inputs and
    m, r, J, g, d; ``F_n_estimate`` = m (g cos a cos b - u b'' + (v + d) a''), the terms
    of F_n linear in the plate's angular acceleration and in the offsets (the estimate of
    the issue, for d = 0); and ``R_general``, the reaction of the general solution with
    omega_u, omega_v eliminated by the rolling constraint (must equal F).
    """
    N = full_newton_euler()
    M = N["minimal"]
    acc = N["acc"].subs({udd: M["u_ddot"], vdd: M["v_ddot"]})
    F = (m * (acc - N["grav"])).applyfunc(lambda e: sp.cancel(trig_reduce(e)))
    ouv = dict(zip((ou, ov), N["omega_uv"]))
    R_gen = [sp.cancel(trig_reduce(N["general"][k].subs(ouv))) for k in ("R_u", "R_v", "R_w")]
    est = m * (g * sp.cos(a) * sp.cos(b) - u * bdd + (v + d) * add)
    return {"F_u": F[0], "F_v": F[1], "F_n": F[2], "R_general": R_gen, "F_n_estimate": est}


@lru_cache(maxsize=None)
def _full_contact_fn():
    C = full_contact_forces()
    return _lamb((u, v, ud, vd, ow) + KINEMATIC + (m, r, J, g, d),
                 [C["F_n"], C["F_u"], C["F_v"]])


def full_contact_rhs(m_, r_, J_, g_, d_=0.0):
    """f(x5, w) -> (F_n, F_u, F_v) of the derived full model, x5 = (u, v, u', v', omega_w)."""
    f = _full_contact_fn()
    return lambda X, w: list(f(*X, *w, m_, r_, J_, g_, d_))


@lru_cache(maxsize=None)
def contact_force_general():
    """m (T^-1 d^2/dt^2 (T rho) - T^-1 (0, 0, -g)) with u'', v'' left as symbols
    (u_ddot, v_ddot): the contact force for any model's own accelerations, rho =
    (u, v + d, r); substitute r = 0 for a model with the centre in the plate plane (Ker's
    eq 5, whose plate angles map to alpha = theta_y, beta = -theta_x)."""
    N = full_newton_euler()
    F = (m * (N["acc"] - N["grav"])).applyfunc(sp.expand)
    return {"F_u": F[0], "F_v": F[1], "F_n": F[2]}


@lru_cache(maxsize=None)
def _contact_general_fn():
    C = contact_force_general()
    return _lamb((u, v, ud, vd, udd, vdd) + KINEMATIC + (m, r, g, d),
                 [C["F_n"], C["F_u"], C["F_v"]])


def contact_general_rhs(m_, r_, g_, d_=0.0):
    """f(u, v, u', v', u'', v'', w) -> (F_n, F_u, F_v); r_ is the centre's height."""
    f = _contact_general_fn()
    return lambda X4, acc, w: list(f(*X4, *acc, *w, m_, r_, g_, d_))
