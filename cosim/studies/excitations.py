"""Rentsch's smoothed open-loop plate motions (§4.1, Fig 4.2-4.4; beamsim.m, App. D).

Each excitation is a function t -> (angle, rate, acceleration) in rad, rad/s, rad/s^2,
built from half-cosine ramps of duration ``rise`` so that the angle has a continuous
first and a bounded second derivative:

* ``step``:  0 -> A over [0, rise], then A;
* ``pulse``: 0 -> A over [0, rise], A until sdur - rise, back to 0 at sdur;
* ``wave``:  one period of a smoothed square wave: +A, then a cosine ramp over
  [sdur - rise, sdur + rise] to -A, -A until 2 sdur - rise, back to 0 at 2 sdur;
* ``sine``:  A sin(omega t + phase) (beamsim case 4: omega = 0.4 rad/s).
"""

from __future__ import annotations

import math

from cosim.core.errors import ConfigurationError


def _up(t, t0, rise):
    """(1 - cos(pi (t - t0)/rise)) / 2 and its derivatives on [t0, t0 + rise]."""
    k = math.pi / rise
    x = k * (t - t0)
    return 0.5 * (1 - math.cos(x)), 0.5 * k * math.sin(x), 0.5 * k * k * math.cos(x)


def unit(kind: str, t: float, rise: float = 0.1, sdur: float = 1.0):
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if t < rise:
        return _up(t, 0.0, rise)
    if kind == "step":
        return 1.0, 0.0, 0.0
    if kind == "pulse":
        if t < sdur - rise:
            return 1.0, 0.0, 0.0
        if t < sdur:
            f, fd, fdd = _up(t, sdur - rise, rise)
            return 1.0 - f, -fd, -fdd
        return 0.0, 0.0, 0.0
    if kind == "wave":
        if t < sdur - rise:
            return 1.0, 0.0, 0.0
        if t < sdur + rise:
            k = math.pi / (2 * rise)
            x = k * (t - sdur + rise)
            return math.cos(x), -k * math.sin(x), -k * k * math.cos(x)
        if t < 2 * sdur - rise:
            return -1.0, 0.0, 0.0
        if t < 2 * sdur:
            f, fd, fdd = _up(t, 2 * sdur - rise, rise)
            return f - 1.0, fd, fdd
        return 0.0, 0.0, 0.0
    raise ConfigurationError("excitation", f"unknown excitation {kind!r}", variable="kind",
                             expected="step, pulse, wave or sine")


def excitation(spec: dict):
    """t -> (angle, rate, acc) from {"kind", "amplitude_rad", "rise", "sdur"} or a sine
    {"kind": "sine", "amplitude_rad", "omega", "phase"}."""
    A = float(spec["amplitude_rad"])
    if spec["kind"] == "sine":
        w, ph = float(spec.get("omega", 0.4)), float(spec.get("phase", 0.0))
        return lambda t: (A * math.sin(w * t + ph), A * w * math.cos(w * t + ph),
                          -A * w * w * math.sin(w * t + ph))
    kind, rise, sdur = spec["kind"], float(spec.get("rise", 0.1)), float(spec.get("sdur", 1.0))
    unit(kind, 0.5 * rise, rise, sdur)  # refuse an unknown kind now, not in the loop

    def f(t):
        a, ad, add = unit(kind, t, rise, sdur)
        return A * a, A * ad, A * add
    return f
