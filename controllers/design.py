"""Controller design on the linearised plate axis (Rentsch §4.2), with python-control.

The design plant of one axis is the double integrator of eq 4.3/4.8,
x = (y, y'), x' = A x + B u, y = C x, A = [[0, 1], [0, 0]], B = [0, b]', C = [1, 0],
with b = -c g for the v axis driven by alpha (eq 3.71) and b = +c g for the u axis
driven by beta. The law is u = -K x + k0 r (eq 4.9) with the static prefilter
k0 = 1 / (C (B K - A)^-1 B) (eq 4.10).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..models.ball import Ball, G


@dataclass(frozen=True)
class AxisDesign:
    K: tuple[float, float]   # (k1, k2): rad/m, rad s/m
    k0: float                # rad/m
    poles: tuple[complex, ...]

    def as_dict(self) -> dict:
        return {"K": list(self.K), "k0": self.k0,
                "poles": [[p.real, p.imag] for p in self.poles]}


def plate_axis_plant(ball: Ball, axis: str = "v", g: float = G) -> control.StateSpace:
    """The double integrator of one plate axis (Rentsch eq 4.8 / 3.71)."""
    if axis not in ("u", "v"):
        raise ValueError(f"axis must be 'u' or 'v', got {axis!r}")
    b = -ball.c * g if axis == "v" else ball.c * g
    return control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [b]], [[1.0, 0.0]], [[0.0]])


def prefilter(sys: control.StateSpace, K) -> float:
    """k0 of Rentsch eq 4.10."""
    A, B, C = np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C)
    K = np.atleast_2d(np.asarray(K, dtype=float))
    return float(1.0 / (C @ np.linalg.solve(B @ K - A, B))[0, 0])


def lqr_axis(ball: Ball, q: float = 10.0, r: float = 1.0, axis: str = "v",
             g: float = G) -> AxisDesign:
    """LQR with Q = q C'C and R = r (Rentsch §4.2, eq 4.11)."""
    sys = plate_axis_plant(ball, axis, g)
    C = np.asarray(sys.C)
    K, _, poles = control.lqr(sys, q * C.T @ C, np.array([[r]]))
    K = np.asarray(K).ravel()
    return AxisDesign((float(K[0]), float(K[1])), prefilter(sys, K),
                      tuple(complex(p) for p in np.atleast_1d(poles)))
