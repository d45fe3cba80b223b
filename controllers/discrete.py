"""Rentsch's discrete-time controllers (§4.3-4.5): design, analysis and components.

Plant of one axis (eq 4.8): x = (y, y'), x' = A x + B u with A = [[0, 1], [0, 0]],
B = [0, b]', b = -c g for the v axis (input alpha) and b = +c g for the u axis
(input beta, since u'' = +c g beta, v'' = -c g alpha).

§4.4 -- synchronous camera, controller output applied one sample later
    ZOH plant (eq 4.15/4.18) x(k+1) = Phi x(k) + Gamma u(k), from python-control ``c2d``;
    integrator x_I(k+1) = x_I(k) + T (y(k) - r(k)) and u = -K x - k_I x_I + k0 r
    (eq 4.21), [K k_I] placed with ``acker`` on (Phi_I, Gamma_I) at z = e^{sT} of the
    s-plane poles from omega_n, zeta and the integrator pole; prefilter k0 of eq 4.22;
    full estimator x(k+1|k) = (Phi - L C) x(k|k-1) + Gamma u(k) + L y(k) (eq 4.23), its
    poles from estimator_factor * omega_n (the Appendix D script: 1.5 x 4 = 6 rad/s) and
    the estimator damping ratio. Implementation as in Fig. 4.30: at the trigger t_k the
    value computed at t_{k-1} is put out ("AnalogOut(u)"), then y(k) is read and
    u(k+1) = -K x(k+1|k) - k_I x_I(k+1) + k0 r(k) is computed.

§4.5 -- computational delay tau < T, output applied tau after the sample
    plant with input delay (eq 4.27/4.28), x_d = (x, u(k-1)), Phi_d, Gamma_d from
    python-control ``c2d`` over T - tau and tau; u = -K_d x_d - k_I x_I - k_P (y - r)
    (eq 4.29) with [K~_d k_I] placed with ``place``/``acker`` (the delay pole at z = 0),
    k_P from the static gain and K_d = K~_d - k_P C_d; reduced estimator of the velocity
    (eq 4.30-4.34) with L = [[1, 0], [l, 0], [0, 1]], whose error obeys
    e(k) = (1 - l T) e(k-1), 1 - l T = e^{p T} for the estimator pole p (-6 rad/s).

Sensitivity S = 1/(1 + P C) and complementary sensitivity T = P C/(1 + P C) (§4.4) from
the compensator C (y -> -u) and the discrete plant P, with python-control.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .design import DesignError, bandwidth, plate_axis_plant, second_order_poles
from cosim.core.component import Component
from cosim.core.errors import ConfigurationError
from cosim.core.lazy import lazy
from cosim.models.ball import Ball, G

control = lazy("control")   # python-control: 2.6 s to import (cosim/core/lazy.py)

#: Rentsch §4.4/4.5 billiard ball (Appendix D, beamDcontrdesign.m)
SOLID_BALL = Ball(m=0.1, r=0.027, hollow=False)


def _check_positive(design: str, name: str, value: float, unit: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise DesignError(design, f"{name}={value!r} is not a number", variable=name,
                          expected=f"a positive number of {unit}") from None
    if not (value > 0 and math.isfinite(value)):
        raise DesignError(design, f"{name}={value!r}", variable=name,
                          expected=f"a positive number of {unit}")
    return value


def _s_poles(wn: float, zeta: float, extra=()) -> np.ndarray:
    return np.array(list(second_order_poles(wn, zeta)) + list(extra), dtype=complex)


def _s_equivalent(z: complex, T: float) -> complex:
    """The s-plane pole of z = e^{sT} (principal branch); -inf for z = 0."""
    if abs(z) < 1e-12:
        return complex(-math.inf, 0.0)
    return complex(np.log(complex(z)) / T)


def _plist(poles) -> list:
    return [[float(np.real(p)), float(np.imag(p))] for p in poles]


def zoh_plant(ball: Ball, T: float, axis: str = "v", g: float = G) -> control.StateSpace:
    """The zero-order-hold equivalent of one axis (eq 4.15-4.18), via ``control.c2d``."""
    T = _check_positive("zoh-plant", "T", T, "seconds")
    return control.c2d(plate_axis_plant(ball, axis, g), T, method="zoh")


def delayed_zoh_plant(ball: Ball, T: float, tau: float, axis: str = "v",
                      g: float = G) -> control.StateSpace:
    """ZOH equivalent with an input delay 0 <= tau < T (eq 4.26-4.28).

    State (y, y', u(k-1)); Phi_d = [[Phi, Gamma_1], [0, 0]], Gamma_d = [Gamma_0; 1],
    Gamma_0 = int_0^{T-tau} e^{At} B dt (``c2d`` over T - tau), Gamma_1 =
    e^{A(T-tau)} int_0^tau e^{At} B dt. A delay of a whole period or more is refused.
    """
    T = _check_positive("rentsch-4.5", "T", T, "seconds")
    try:
        tau = float(tau)
    except (TypeError, ValueError):
        raise DesignError("rentsch-4.5", f"tau={tau!r} is not a number", variable="tau",
                          expected="seconds, 0 <= tau < T") from None
    if not (0.0 <= tau < T):
        raise DesignError("rentsch-4.5", f"input delay tau={tau:g} s with sample period "
                          f"T={T:g} s", variable="tau",
                          expected=f"0 <= tau < T = {T:g} s (Rentsch eq 4.26 assumes a "
                          "delay shorter than one sample)")
    cont = plate_axis_plant(ball, axis, g)
    Phi = np.asarray(control.c2d(cont, T).A)
    if tau == 0.0:
        G0, G1 = np.asarray(control.c2d(cont, T).B), np.zeros((2, 1))
    else:
        late = control.c2d(cont, T - tau)       # u(k) acts over the last T - tau
        early = control.c2d(cont, tau)          # u(k-1) acts over the first tau
        G0 = np.asarray(late.B)
        G1 = np.asarray(late.A) @ np.asarray(early.B)
    Phid = np.block([[Phi, G1], [np.zeros((1, 3))]])
    Gd = np.vstack([G0, [[1.0]]])
    return control.ss(Phid, Gd, [[1.0, 0.0, 0.0]], [[0.0]], T)


def _loop_functions(plant: control.StateSpace, comp: control.StateSpace):
    """Loop P C (u -> y -> -u), S = 1/(1 + P C), T = P C/(1 + P C)."""
    loop = control.series(plant, comp)
    return loop, control.feedback(1, loop), control.feedback(loop, 1)


def _crossover(loop: control.StateSpace) -> float:
    """Lowest frequency where |P C| = 1 (rad/s), nan if none below Nyquist."""
    w = np.geomspace(1e-3, math.pi / loop.dt, 4000)
    mag = np.squeeze(loop.frequency_response(w).magnitude)
    idx = np.nonzero(np.diff(np.sign(np.log(mag))) != 0)[0]
    if idx.size == 0:
        return math.nan
    from scipy.optimize import brentq
    i = int(idx[0])
    return float(brentq(lambda x: math.log(float(np.squeeze(
        loop.frequency_response([x]).magnitude))), w[i], w[i + 1], xtol=1e-10))


# --- §4.4 -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Rentsch44Design:
    """State feedback with integrator and full estimator x(k+1|k) (Rentsch §4.4)."""

    axis: str
    T: float
    c: float
    g: float
    Phi: np.ndarray          # 2x2
    Gamma: np.ndarray        # 2
    K: tuple[float, float]   # rad/m, rad s/m
    kI: float                # rad/(m s)
    k0: float                # rad/m
    L: tuple[float, float]
    params: dict

    @property
    def C(self) -> np.ndarray:
        return np.array([[1.0, 0.0]])

    def plant(self) -> control.StateSpace:
        return control.ss(self.Phi, self.Gamma.reshape(2, 1), self.C, [[0.0]], self.T)

    def _mats(self):
        Phi, Gam, C = self.Phi, self.Gamma.reshape(2, 1), self.C
        K = np.array([self.K])
        return Phi, Gam, C, K

    def state_feedback_loop(self) -> control.StateSpace:
        """r -> y with true states (x, x_I), as sysC of Appendix D."""
        Phi, Gam, C, K = self._mats()
        A = np.block([[Phi - Gam @ K, -Gam * self.kI], [self.T * C, np.ones((1, 1))]])
        B = np.vstack([Gam * self.k0, [[-self.T]]])
        return control.ss(A, B, np.hstack([C, [[0.0]]]), [[0.0]], self.T)

    def closed_loop(self) -> control.StateSpace:
        """r -> y with the estimator, states (x, e_x, x_I) (§4.4, order five)."""
        Phi, Gam, C, K = self._mats()
        L = np.array(self.L).reshape(2, 1)
        Z2, z21 = np.zeros((2, 2)), np.zeros((2, 1))
        A = np.block([[Phi - Gam @ K, Gam @ K, -Gam * self.kI],
                      [Z2, Phi - L @ C, z21],
                      [self.T * C, np.zeros((1, 2)), np.ones((1, 1))]])
        B = np.vstack([Gam * self.k0, z21, [[-self.T]]])
        return control.ss(A, B, np.hstack([C, np.zeros((1, 3))]), [[0.0]], self.T)

    def compensator(self) -> control.StateSpace:
        """y -> -u, states (x_hat, x_I) (PhiEC, GammaEC, CEC of Appendix D)."""
        Phi, Gam, C, K = self._mats()
        L = np.array(self.L).reshape(2, 1)
        A = np.block([[Phi - Gam @ K - L @ C, -Gam * self.kI],
                      [np.zeros((1, 2)), np.ones((1, 1))]])
        B = np.vstack([L, [[self.T]]])
        return control.ss(A, B, np.hstack([K, [[self.kI]]]), [[0.0]], self.T)

    def loop_functions(self):
        """(P C, S, T) of §4.4."""
        return _loop_functions(self.plant(), self.compensator())

    def poles(self) -> dict:
        sf = np.sort_complex(np.linalg.eigvals(np.asarray(self.state_feedback_loop().A)))
        Phi, _, C, _ = self._mats()
        est = np.sort_complex(np.linalg.eigvals(Phi - np.array(self.L).reshape(2, 1) @ C))
        return {"state_feedback": sf, "estimator": est}

    def as_dict(self) -> dict:
        p = self.poles()
        loop, _, _ = self.loop_functions()
        return {"method": "rentsch-4.4", "axis": self.axis, "params": dict(self.params),
                "sample_period_s": self.T, "c": self.c,
                "Phi": self.Phi.tolist(), "Gamma": self.Gamma.tolist(),
                "K": list(self.K), "kI": self.kI, "k0": self.k0, "L": list(self.L),
                "bandwidth_rad_s": bandwidth(self.state_feedback_loop()),
                "crossover_rad_s": _crossover(loop),
                "closed_loop_poles_z": _plist(np.r_[p["state_feedback"], p["estimator"]]),
                "closed_loop_poles_s": _plist(_s_equivalent(z, self.T) for z in
                                              np.r_[p["state_feedback"], p["estimator"]]),
                "output_applied": "one sample after the measurement (Fig. 4.30)"}


def design_rentsch_44(ball: Ball = SOLID_BALL, T: float = 0.25, wn: float = 4.0,
                      zeta: float = 0.8, integrator_pole: float = -0.2,
                      estimator_factor: float = 1.5, estimator_zeta: float = 0.8,
                      axis: str = "v", g: float = G) -> Rentsch44Design:
    """Rentsch §4.4: T = 0.25 s, omega_n = 4 rad/s, zeta = 0.8, integrator -0.2 rad/s,
    estimator omega_n 1.5 x faster (6 rad/s), zeta 0.8; solid ball 0.1 kg, 27 mm."""
    T = _check_positive("rentsch-4.4", "T", T, "seconds")
    wn = _check_positive("rentsch-4.4", "wn", wn, "rad/s")
    estimator_factor = _check_positive("rentsch-4.4", "estimator_factor", estimator_factor,
                                       "(a ratio)")
    if not (integrator_pole < 0 and math.isfinite(integrator_pole)):
        raise DesignError("rentsch-4.4", f"integrator pole {integrator_pole!r} rad/s",
                          variable="integrator_pole", expected="a negative number of rad/s")
    for name, z in (("zeta", zeta), ("estimator_zeta", estimator_zeta)):
        if not (z > 0 and math.isfinite(z)):
            raise DesignError("rentsch-4.4", f"{name}={z!r}", variable=name,
                              expected="a positive damping ratio")
    sysd = zoh_plant(ball, T, axis, g)
    Phi, Gam = np.asarray(sysd.A), np.asarray(sysd.B)
    C = np.array([[1.0, 0.0]])
    PhiI = np.block([[Phi, np.zeros((2, 1))], [T * C, np.ones((1, 1))]])
    GamI = np.vstack([Gam, [[0.0]]])
    pz = np.exp(T * _s_poles(wn, zeta, [integrator_pole]))
    KI = np.asarray(control.acker(PhiI, GamI, pz)).ravel()
    K = KI[:2].reshape(1, 2)
    k0 = float(1.0 / (C @ np.linalg.solve(np.eye(2) - Phi + Gam @ K, Gam))[0, 0])
    wnE = estimator_factor * wn
    pe = np.exp(T * _s_poles(wnE, estimator_zeta))
    L = np.asarray(control.acker(Phi.T, C.T, pe)).ravel()
    params = {"T_s": T, "omega_n_rad_s": wn, "zeta": zeta,
              "integrator_pole_rad_s": integrator_pole, "estimator_factor": estimator_factor,
              "estimator_omega_n_rad_s": wnE, "estimator_zeta": estimator_zeta,
              "ball_m_kg": ball.m, "ball_r_m": ball.r, "hollow": ball.hollow}
    return Rentsch44Design(axis, T, ball.c, g, Phi, Gam.ravel(), (float(K[0, 0]),
                           float(K[0, 1])), float(KI[2]), k0, (float(L[0]), float(L[1])),
                           params)


# --- §4.5 -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Rentsch45Design:
    """PI state feedback on the delayed plant with a reduced estimator (Rentsch §4.5)."""

    axis: str
    T: float
    tau: float
    c: float
    g: float
    Phid: np.ndarray                  # 3x3
    Gammad: np.ndarray                # 3
    Kd: tuple[float, float, float]    # (k1, k2, k3): rad/m, rad s/m, rad/rad
    kI: float
    kP: float
    K_tilde: tuple[float, float, float]
    l: float                          # l21 of L; l22 = 0 (it does not act, see below)
    params: dict

    @property
    def Cd(self) -> np.ndarray:
        return np.array([[1.0, 0.0, 0.0]])

    @property
    def L(self) -> np.ndarray:
        """3x2 estimator gain of eq 4.32: [[1, 0], [l, l22], [0, 1]] with l22 = 0
        (phi_32 = 0 and the third state is measured, so l22 cancels)."""
        return np.array([[1.0, 0.0], [self.l, 0.0], [0.0, 1.0]])

    def plant(self) -> control.StateSpace:
        return control.ss(self.Phid, self.Gammad.reshape(3, 1), self.Cd, [[0.0]], self.T)

    def closed_loop(self) -> control.StateSpace:
        """r -> y, states (x_d, e_x2, x_I), the matrix at the end of §4.5."""
        Phid, Gd, Cd, T = self.Phid, self.Gammad.reshape(3, 1), self.Cd, self.T
        Kt = np.array([self.K_tilde])
        A = np.block([[Phid - Gd @ Kt, Gd * self.Kd[1], -Gd * self.kI],
                      [np.zeros((1, 3)), np.full((1, 1), 1.0 - self.l * T), np.zeros((1, 1))],
                      [T * Cd, np.zeros((1, 1)), np.ones((1, 1))]])
        B = np.vstack([Gd * self.kP, [[0.0]], [[-T]]])
        return control.ss(A, B, np.hstack([Cd, [[0.0, 0.0]]]), [[0.0]], T)

    def state_feedback_loop(self) -> control.StateSpace:
        """r -> y with the true states (x_d, x_I)."""
        Phid, Gd, Cd, T = self.Phid, self.Gammad.reshape(3, 1), self.Cd, self.T
        Kt = np.array([self.K_tilde])
        A = np.block([[Phid - Gd @ Kt, -Gd * self.kI], [T * Cd, np.ones((1, 1))]])
        B = np.vstack([Gd * self.kP, [[-T]]])
        return control.ss(A, B, np.hstack([Cd, [[0.0]]]), [[0.0]], T)

    def compensator_matrices(self):
        """(A, By, Br, C, Dy, Dr): q(k+1) = A q + By y + Br r, u(k) = C q + Dy y + Dr r,
        with the controller state q(k) = (x_hat(k-1|k-1), u(k-1), x_I(k))."""
        Phid, Gd = self.Phid, self.Gammad.reshape(3, 1)
        L = self.L
        Ce = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        M = np.eye(3) - L @ Ce
        Kd = np.array([self.Kd])
        # x_hat(k|k) = M Phid q0 + (M Gd + L[:,1]) q3 + L[:,0] y
        Xq = np.hstack([M @ Phid, M @ Gd + L[:, 1:2], np.zeros((3, 1))])   # 3x5
        Xy = L[:, 0:1]                                                     # 3x1
        Cq = -Kd @ Xq - self.kI * np.array([[0, 0, 0, 0, 1.0]])
        Dy = -Kd @ Xy - self.kP
        Dr = np.array([[self.kP]])
        e5 = np.array([[0, 0, 0, 0, 1.0]])
        A = np.vstack([Xq, Cq, e5])
        By = np.vstack([Xy, Dy, [[self.T]]])
        Br = np.vstack([np.zeros((3, 1)), Dr, [[-self.T]]])
        return A, By, Br, Cq, Dy, Dr

    def compensator(self) -> control.StateSpace:
        """y -> -u (r = 0), the black box of the loop functions."""
        A, By, _, Cq, Dy, _ = self.compensator_matrices()
        return control.ss(A, By, -Cq, -Dy, self.T)

    def loop_functions(self):
        return _loop_functions(self.plant(), self.compensator())

    def poles(self) -> dict:
        sf = np.sort_complex(np.linalg.eigvals(np.asarray(self.state_feedback_loop().A)))
        return {"state_feedback": sf, "estimator": np.array([1.0 - self.l * self.T])}

    def as_dict(self) -> dict:
        p = self.poles()
        allp = np.r_[p["state_feedback"], p["estimator"]]
        loop, _, _ = self.loop_functions()
        return {"method": "rentsch-4.5", "axis": self.axis, "params": dict(self.params),
                "sample_period_s": self.T, "delay_s": self.tau, "c": self.c,
                "Phi_d": self.Phid.tolist(), "Gamma_d": self.Gammad.tolist(),
                "K_d": list(self.Kd), "K_tilde_d": list(self.K_tilde), "kI": self.kI,
                "kP": self.kP, "L": self.L.tolist(),
                "bandwidth_rad_s": bandwidth(self.state_feedback_loop()),
                "crossover_rad_s": _crossover(loop),
                "closed_loop_poles_z": _plist(allp),
                "closed_loop_poles_s": _plist(_s_equivalent(z, self.T) for z in allp),
                "output_applied": f"tau = {self.tau:g} s after the measurement (a connection "
                                  "delay in the co-simulation)"}


def design_rentsch_45(ball: Ball = SOLID_BALL, T: float = 0.2, tau: float = 0.07,
                      wn: float = 4.0, zeta: float = 0.8, integrator_pole: float = -0.2,
                      delay_pole_z: float = 0.0, estimator_pole: float = -6.0,
                      axis: str = "v", g: float = G) -> Rentsch45Design:
    """Rentsch §4.5: T = 0.2 s, tau = 0.07 s, omega_n 4 rad/s, zeta 0.8, integrator
    -0.2 rad/s, the delay pole at z = 0, reduced estimator pole -6 rad/s."""
    plant = delayed_zoh_plant(ball, T, tau, axis, g)   # refuses tau >= T
    wn = _check_positive("rentsch-4.5", "wn", wn, "rad/s")
    if not (zeta > 0 and math.isfinite(zeta)):
        raise DesignError("rentsch-4.5", f"zeta={zeta!r}", variable="zeta",
                          expected="a positive damping ratio")
    for name, p in (("integrator_pole", integrator_pole), ("estimator_pole", estimator_pole)):
        if not (p < 0 and math.isfinite(p)):
            raise DesignError("rentsch-4.5", f"{name}={p!r} rad/s", variable=name,
                              expected="a negative number of rad/s")
    if not (-1.0 < delay_pole_z < 1.0):
        raise DesignError("rentsch-4.5", f"delay pole z={delay_pole_z!r}",
                          variable="delay_pole_z", expected="a real z-plane pole in (-1, 1)")
    Phid, Gd, Cd = np.asarray(plant.A), np.asarray(plant.B), np.asarray(plant.C)
    PhiId = np.block([[Phid, np.zeros((3, 1))], [T * Cd, np.ones((1, 1))]])
    GId = np.vstack([Gd, [[0.0]]])
    pz = np.r_[np.exp(T * _s_poles(wn, zeta, [integrator_pole])), delay_pole_z]
    Kt = np.asarray(control.acker(PhiId, GId, pz)).ravel()
    Ktd = Kt[:3].reshape(1, 3)
    kI = float(Kt[3])
    kP = float(1.0 / (Cd @ np.linalg.solve(np.eye(3) - Phid + Gd @ Ktd, Gd))[0, 0])
    Kd = Ktd - kP * Cd
    # reduced estimator, eq 4.34: e(k) = (phi_22 - l phi_12 - l22 phi_32) e(k-1),
    # a scalar pole placement (the dual problem) on (phi_22, phi_12)
    zE = math.exp(estimator_pole * T)
    l = float(np.asarray(control.acker([[Phid[1, 1]]], [[Phid[0, 1]]], [zE])).ravel()[0])
    params = {"T_s": T, "tau_s": tau, "omega_n_rad_s": wn, "zeta": zeta,
              "integrator_pole_rad_s": integrator_pole, "delay_pole_z": delay_pole_z,
              "estimator_pole_rad_s": estimator_pole,
              "ball_m_kg": ball.m, "ball_r_m": ball.r, "hollow": ball.hollow}
    return Rentsch45Design(axis, T, float(tau), ball.c, g, Phid, Gd.ravel(),
                           tuple(float(v) for v in Kd.ravel()), kI, kP,
                           tuple(float(v) for v in Ktd.ravel()), l, params)


# --- per-axis controllers (pure difference equations) ------------------------------------
class Rentsch44Axis:
    """The §4.4 compensator of one axis as in Fig. 4.30, with the integrator.

    ``sample(y, r)`` at t_k returns the value to apply from t_k on, computed at t_{k-1},
    and prepares u(k+1) = -K x(k+1|k) - k_I x_I(k+1) + k0 r(k). At the first sample no
    value has been computed yet: it returns ``u_initial`` if given, else
    u(0) = -K x_hat0 + k0 r(0), the design's own u(0) (so for a constant reference the
    loop is exactly the closed loop of §4.4; a changing reference reaches the
    feedforward one sample late, since r(k+1) is not known at t_k).
    """

    def __init__(self, design: Rentsch44Design, x_hat0=(0.0, 0.0),
                 u_initial: float | None = None):
        self.d = design
        Phi, Gam = design.Phi, design.Gamma
        L = np.array(design.L)
        self._F = Phi - np.outer(L, [1.0, 0.0])
        self._G, self._L = Gam, L
        self._K = np.array(design.K)
        self.x_hat = np.array(x_hat0, dtype=float)   # x(k|k-1)
        self.x_I = 0.0
        self.u_next = None if u_initial is None else float(u_initial)

    def sample(self, y: float, r: float) -> float:
        d = self.d
        if self.u_next is None:
            self.u_next = float(-self._K @ self.x_hat + d.k0 * r)
        u_now = self.u_next                               # AnalogOut(u)
        self.x_hat = self._F @ self.x_hat + self._G * u_now + self._L * y   # x(k+1|k)
        self.x_I += d.T * (y - r)
        self.u_next = float(-self._K @ self.x_hat - d.kI * self.x_I + d.k0 * r)
        return u_now


class Rentsch45Axis:
    """The §4.5 compensator of one axis: u(k) from y(k), applied tau later."""

    def __init__(self, design: Rentsch45Design, x_hat0=(0.0, 0.0), u_initial: float = 0.0):
        self.d = design
        self.A, self.By, self.Br, self.Cq, self.Dy, self.Dr = design.compensator_matrices()
        u0 = float(u_initial)
        self.q = np.array([x_hat0[0], x_hat0[1], u0, u0, 0.0])

    def sample(self, y: float, r: float) -> float:
        q = self.q
        u = float((self.Cq @ q)[0] + self.Dy[0, 0] * y + self.Dr[0, 0] * r)
        self.q = self.A @ q + self.By[:, 0] * y + self.Br[:, 0] * r
        return u

    @property
    def velocity_estimate(self) -> float:
        """x_hat_2(k|k) of the last sample."""
        return float(self.q[1])


# --- co-simulation components ------------------------------------------------------------
class _RentschController(Component):
    feedthrough = True
    _method = ""

    def __init__(self, design_u, design_v, name: str, x_hat0_u=(0.0, 0.0),
                 x_hat0_v=(0.0, 0.0)):
        if design_u is None and design_v is None:
            raise ConfigurationError(name, "no axis given", variable="design_u, design_v",
                                     expected="a design for the u axis, the v axis or both")
        for ax, d in (("u", design_u), ("v", design_v)):
            if d is not None and d.axis != ax:
                raise ConfigurationError(name, f"a design for axis '{d.axis}' given for axis "
                                         f"'{ax}'", variable=f"design_{ax}",
                                         expected=f"a design made with axis='{ax}' (the sign "
                                         "of c g differs: u'' = +c g beta, v'' = -c g alpha)")
        Ts = {d.T for d in (design_u, design_v) if d is not None}
        if len(Ts) != 1:
            raise ConfigurationError(name, f"sample periods {sorted(Ts)} differ",
                                     variable="T", expected="one sample period for both axes")
        self.name = name
        self.T = Ts.pop()
        self._axes = []        # (axis controller, input index y, input index r, output index)
        ins = [a for a, d in (("u", design_u), ("v", design_v)) if d is not None]
        self.inputs = tuple(ins + [a + "_ref" for a in ins])
        outs = []
        if design_v is not None:
            outs.append("alpha_cmd")
        if design_u is not None:
            outs.append("beta_cmd")
        self.outputs = tuple(outs)
        self._designs = {"u": design_u, "v": design_v}
        self._x0 = {"u": x_hat0_u, "v": x_hat0_v}
        self.reset()

    def _make(self, design, x0):
        raise NotImplementedError

    def reset(self) -> None:
        self._axes = []
        for ax, out in (("v", "alpha_cmd"), ("u", "beta_cmd")):
            d = self._designs[ax]
            if d is not None:
                self._axes.append((self._make(d, self._x0[ax]), self.inputs.index(ax),
                                   self.inputs.index(ax + "_ref"), self.outputs.index(out)))
        self.w = [0.0] * len(self.inputs)
        self._y = [0.0] * len(self.outputs)

    def setup(self, h):
        self.h = h
        self.reset()

    def set_inputs(self, values):
        self.w = list(values)

    def do_step(self, tick, n):
        if abs(n * self.h - self.T) > 1e-9 * self.T:
            raise ConfigurationError(self.name, f"stepped every {n * self.h:g} s",
                                     variable="period",
                                     expected=f"the design's sample period {self.T:g} s")
        w = self.w
        for ctl, iy, ir, io in self._axes:
            self._y[io] = ctl.sample(w[iy], w[ir])

    def get_outputs(self):
        return self._y


class Rentsch44Controller(_RentschController):
    """Rentsch §4.4 controller (estimator x(k+1|k), integrator, state feedback).

    Inputs: the measured positions (u and/or v, m) and references (u_ref, v_ref, m);
    outputs alpha_cmd (v axis) and/or beta_cmd (u axis), rad. Add it with
    ``period=design.T`` (0.25 s) and connect it without delay: the component itself puts
    out at t_k the angle computed at t_{k-1} (Fig. 4.30, "applied one sample later"),
    so the plant sees the measurement of t_k from t_{k+1} on.
    """

    def _make(self, design, x0):
        return Rentsch44Axis(design, x0)


class Rentsch45Controller(_RentschController):
    """Rentsch §4.5 controller (reduced estimator, PI state feedback on the delayed plant).

    Same ports as :class:`Rentsch44Controller`. At t_k it puts out u(k) computed from the
    measurement of t_k; the computational delay is a property of the loop, so connect its
    outputs with ``delay=design.tau`` (``output_delay_s``), e.g. 0.07 s, which the design
    assumes (eq 4.26).
    """

    def _make(self, design, x0):
        return Rentsch45Axis(design, x0)

    @property
    def output_delay_s(self) -> float:
        return next(d.tau for d in self._designs.values() if d is not None)
