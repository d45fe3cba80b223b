"""Controller design on the linearised plate axis (Rentsch §4.2), with python-control.

The design plant of one axis is the double integrator of eq 4.3/4.8,
x = (y, y'), x' = A x + B u, y = C x, A = [[0, 1], [0, 0]], B = [0, b]', C = [1, 0],
with b = -c g for the v axis driven by alpha (eq 3.71) and b = +c g for the u axis
driven by beta. The law is u = -K x + k0 r (eq 4.9) with the static prefilter
k0 = 1 / (C (B K - A)^-1 B) (eq 4.10).

Pole choices of §4.2 (all placed with python-control's ``acker``, as Rentsch's
Appendix D script does; ``place`` gives the same gains):

* rise time: T and zeta give omega_n by eq C.13 (C.8 for zeta = 1, C.7 for zeta > 1),
  poles of s^2 + 2 zeta omega_n s + omega_n^2;
* ITAE prototype: (-1 +- j) omega_0 / sqrt(2);
* Bessel prototype: (-0.8660 +- 0.5000 j) omega_0;
* LQR with Q = q C'C, R = r (eq 4.11), python-control's ``lqr``.

The closed-loop bandwidth is the first frequency where |Y/R| drops 3 dB below its
static gain (python-control ``bandwidth`` for continuous systems; for discrete ones the
same search on ``frequency_response``, which evaluates z = e^{j omega T}).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from cosim.core.errors import ConfigurationError
from cosim.core.lazy import lazy
from cosim.models.ball import Ball, G

control = lazy("control")   # python-control: 2.6 s to import (cosim/core/lazy.py)


class DesignError(ConfigurationError):
    """A design parameter refused (a ValueError; exit status 2 on the command line)."""

    def __init__(self, design: str, message: str, *, variable: str | None = None,
                 expected: str | None = None):
        super().__init__(design, message, variable=variable, expected=expected)


@dataclass(frozen=True)
class AxisDesign:
    K: tuple[float, float]   # (k1, k2): rad/m, rad s/m
    k0: float                # rad/m
    poles: tuple[complex, ...]
    bandwidth: float | None = None   # rad/s, -3 dB point of r -> y
    method: str = ""
    params: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        d = {"method": self.method, "params": dict(self.params), "K": list(self.K),
             "k0": self.k0, "poles": [[p.real, p.imag] for p in self.poles]}
        if self.bandwidth is not None:
            d["bandwidth_rad_s"] = self.bandwidth
        return d


def plate_axis_plant(ball: Ball, axis: str = "v", g: float = G) -> control.StateSpace:
    """The double integrator of one plate axis (Rentsch eq 4.8 / 3.71)."""
    if axis not in ("u", "v"):
        raise DesignError("plant", f"axis {axis!r}", variable="axis", expected="'u' or 'v'")
    b = -ball.c * g if axis == "v" else ball.c * g
    return control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [b]], [[1.0, 0.0]], [[0.0]])


def prefilter(sys: control.StateSpace, K) -> float:
    """k0 of Rentsch eq 4.10."""
    A, B, C = np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C)
    K = np.atleast_2d(np.asarray(K, dtype=float))
    return float(1.0 / (C @ np.linalg.solve(B @ K - A, B))[0, 0])


def closed_loop(sys: control.StateSpace, K, k0: float) -> control.StateSpace:
    """r -> y of x' = (A - B K) x + B k0 r, y = C x (continuous or discrete)."""
    A, B, C = np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C)
    K = np.atleast_2d(np.asarray(K, dtype=float))
    return control.ss(A - B @ K, B * k0, C, np.zeros((1, 1)), sys.dt)


def bandwidth(sys, dbdrop: float = -3.0) -> float:
    """First frequency (rad/s) where |sys| is ``dbdrop`` dB below its static gain.

    Continuous systems: python-control's ``bandwidth``. Discrete systems (python-control
    evaluates ``sys(j w)`` there, not ``sys(e^{j w T})``): the same search on
    ``frequency_response`` up to the Nyquist frequency; ``inf`` if it never drops.
    """
    if not control.isdtime(sys, strict=True):
        return float(control.bandwidth(sys, dbdrop))
    dc = abs(complex(np.squeeze(sys.dcgain())))
    level = dc * 10.0 ** (dbdrop / 20.0)
    w_nyq = math.pi / sys.dt
    w = np.geomspace(1e-3, w_nyq, 4000)
    mag = np.squeeze(sys.frequency_response(w).magnitude)
    below = np.nonzero(mag < level)[0]
    if below.size == 0:
        return math.inf
    i = int(below[0])
    if i == 0:
        return float(w[0])

    def f(x):
        return float(np.squeeze(sys.frequency_response([x]).magnitude)) - level

    return float(brentq(f, w[i - 1], w[i], xtol=1e-10))


def gain_at(sys, omega: float) -> float:
    """|sys| at omega (rad/s), from python-control's frequency response."""
    return float(np.squeeze(sys.frequency_response([omega]).magnitude))


# --- pole specifications ---------------------------------------------------------------
def rise_time_natural_frequency(T: float, zeta: float) -> float:
    """omega_n for rise time T (tangent through the inflection point, Appendix C).

    eq C.13 for 0 <= zeta < 1, eq C.8 (a = 3/T, a double pole) for zeta = 1, eq C.7
    for zeta > 1. T = 0.5 s, zeta = 0.7 give 5.03 rad/s (Rentsch prints 5; his
    Appendix D script uses 5.0276).
    """
    if not (T > 0 and math.isfinite(T)):
        raise DesignError("rise-time", f"rise time T={T!r} s", variable="T",
                          expected="a positive number of seconds")
    if not (zeta >= 0 and math.isfinite(zeta)):
        raise DesignError("rise-time", f"damping ratio zeta={zeta!r}", variable="zeta",
                          expected="a finite number >= 0")
    if zeta < 1.0:
        s = math.sqrt(1.0 - zeta * zeta)
        return (2.0 * zeta + math.atan2(s, zeta) / s) / T
    if zeta == 1.0:
        return 3.0 / T
    s = math.sqrt(zeta * zeta - 1.0)
    return (2.0 * zeta + math.log((zeta + s) / (zeta - s)) / (2.0 * s)) / T


def second_order_poles(wn: float, zeta: float) -> tuple[complex, complex]:
    """Roots of s^2 + 2 zeta wn s + wn^2 (eq C.3, C.11)."""
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta * zeta)
        return complex(-zeta * wn, wd), complex(-zeta * wn, -wd)
    s = wn * math.sqrt(zeta * zeta - 1.0)
    return complex(-zeta * wn + s, 0.0), complex(-zeta * wn - s, 0.0)


#: normalised second-order prototypes (multiply by omega_0), Rentsch §4.2
ITAE2 = (complex(-1.0, 1.0) / math.sqrt(2.0), complex(-1.0, -1.0) / math.sqrt(2.0))
BESSEL2 = (complex(-0.8660, 0.5000), complex(-0.8660, -0.5000))


def _finite_design(sys: control.StateSpace, K, method: str, params: dict) -> AxisDesign:
    K = np.asarray(K, dtype=float).ravel()
    k0 = prefilter(sys, K)
    cl = closed_loop(sys, K, k0)
    poles = tuple(complex(p) for p in np.sort_complex(cl.poles()))
    return AxisDesign((float(K[0]), float(K[1])), k0, poles, bandwidth(cl), method, params)


def place_axis(ball: Ball, poles, axis: str = "v", g: float = G, method: str = "place",
               params: dict | None = None) -> AxisDesign:
    """State feedback with the closed-loop poles ``poles`` (python-control ``acker``)."""
    poles = np.asarray(poles, dtype=complex)
    if poles.shape != (2,) or not np.all(poles.real < 0):
        raise DesignError(method, f"poles {poles.tolist()}", variable="poles",
                          expected="two poles in the open left half-plane")
    sys = plate_axis_plant(ball, axis, g)
    K = control.acker(sys.A, sys.B, poles)
    return _finite_design(sys, K, method, dict(params or {}))


def rise_time_axis(ball: Ball, T: float = 0.5, zeta: float = 0.7, axis: str = "v",
                   g: float = G) -> AxisDesign:
    """Rentsch §4.2 'time-domain specifications': rise time T and damping zeta."""
    wn = rise_time_natural_frequency(T, zeta)
    return place_axis(ball, second_order_poles(wn, zeta), axis, g, "rise-time",
                      {"T_s": T, "zeta": zeta, "omega_n_rad_s": wn})


def _check_w0(method: str, w0: float) -> None:
    if not (w0 > 0 and math.isfinite(w0)):
        raise DesignError(method, f"cut-off frequency w0={w0!r} rad/s", variable="w0",
                          expected="a positive number of rad/s")


def itae_axis(ball: Ball, w0: float = 4.0, axis: str = "v", g: float = G) -> AxisDesign:
    """ITAE prototype, poles (-1 +- j) w0 / sqrt 2 (Rentsch §4.2)."""
    _check_w0("itae", w0)
    return place_axis(ball, [p * w0 for p in ITAE2], axis, g, "itae", {"w0_rad_s": w0})


def bessel_axis(ball: Ball, w0: float = 4.0, axis: str = "v", g: float = G) -> AxisDesign:
    """Bessel prototype, poles (-0.8660 +- 0.5000 j) w0 (Rentsch §4.2)."""
    _check_w0("bessel", w0)
    return place_axis(ball, [p * w0 for p in BESSEL2], axis, g, "bessel", {"w0_rad_s": w0})


def lqr_axis(ball: Ball, q: float = 10.0, r: float = 1.0, axis: str = "v",
             g: float = G) -> AxisDesign:
    """LQR with Q = q C'C and R = r (Rentsch §4.2, eq 4.11).

    A design is computed once per process for each distinct (ball, q, r, axis, g) and
    shared by every scenario run that needs it (a sweep's points, compare-models' models):
    the closed-loop bandwidth costs python-control more than a short run."""
    if not (q > 0 and r > 0 and math.isfinite(q) and math.isfinite(r)):
        raise DesignError("lqr", f"weights q={q!r}, r={r!r}", variable="q, r",
                          expected="positive finite weights")
    return _lqr_axis(ball, float(q), float(r), axis, float(g))


@functools.lru_cache(maxsize=256)
def _lqr_axis(ball: Ball, q: float, r: float, axis: str, g: float) -> AxisDesign:
    sys = plate_axis_plant(ball, axis, g)
    C = np.asarray(sys.C)
    K, _, _ = control.lqr(sys, q * C.T @ C, np.array([[r]]))
    return _finite_design(sys, K, "lqr", {"q": q, "r": r})
