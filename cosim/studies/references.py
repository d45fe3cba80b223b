"""Reference trajectories for the ball position, as functions of time (s -> m).

Each returns a pair of callables (u_ref(t), v_ref(t)).
"""

from __future__ import annotations

import math


def step(t0: float, u_from: float, u_to: float, v_from: float, v_to: float):
    return (lambda t: u_to if t >= t0 else u_from), (lambda t: v_to if t >= t0 else v_from)


def sine(amplitude: float, freq_hz: float, axis: str = "v", offset: float = 0.0):
    w = 2 * math.pi * freq_hz
    f = (lambda t: offset + amplitude * math.sin(w * t))
    zero = (lambda t: 0.0)
    return (f, zero) if axis == "u" else (zero, f)


def circle(radius: float, period: float, u_c: float = 0.0, v_c: float = 0.0):
    w = 2 * math.pi / period
    return (lambda t: u_c + radius * math.cos(w * t)), (lambda t: v_c + radius * math.sin(w * t))


def make(spec: dict):
    """Build a reference pair from a plain dict: {"kind": "step"|"sine"|"circle", ...}."""
    kind = spec["kind"]
    args = {k: v for k, v in spec.items() if k != "kind"}
    return {"step": step, "sine": sine, "circle": circle}[kind](**args)
