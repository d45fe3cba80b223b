"""Figures of merit of a closed-loop run (issue contract of `run` / summary.json)."""

from __future__ import annotations

import numpy as np


def tracking_metrics(t, u, v, u_ref, v_ref, angles=(), band: float = 5e-3,
                     after: float = 2.0, angle_limit: float | None = None) -> dict:
    """settling_time_s: last exit from a ``band`` (m) around the final reference (0 when
    never outside, None when it ends outside); max_error_after_2s_m; rms_error_m;
    max_abs_angle_rad; saturated (an angle reached ``angle_limit``)."""
    t = np.asarray(t)
    err = np.hypot(np.asarray(u) - u_ref, np.asarray(v) - v_ref)
    final = np.hypot(np.asarray(u) - u_ref[-1], np.asarray(v) - v_ref[-1])
    outside = np.flatnonzero(final > band)
    if len(outside) == 0:
        settle = 0.0
    elif outside[-1] == len(t) - 1:
        settle = None
    else:
        settle = float(t[outside[-1] + 1])
    late = err[t >= after]
    max_angle = max((float(np.abs(a).max()) for a in angles), default=0.0)
    return {
        "settling_time_s": settle,
        "max_error_after_2s_m": float(late.max()) if len(late) else None,
        "rms_error_m": float(np.sqrt(np.mean(err ** 2))),
        "final_error_m": float(err[-1]),
        "max_abs_angle_rad": max_angle,
        "saturated": bool(angle_limit is not None and max_angle >= angle_limit - 1e-9),
    }
