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


#: Coulomb coefficient of ball on plate when a plant's settings give none (contact.mu)
MU_DEFAULT = 0.4
#: a contact point faster than this (m/s) slides: the rolling multibody ball's residual
#: slip speed (the velocity constraint within a step) stays below 5e-5 m/s on the
#: violent §4.1 plate steps, a sliding one passes 1e-3 m/s within a tick
SLIDING_M_S = 1e-3


def contact_metrics(t, F_n, F_t, mu: float = MU_DEFAULT, slip_speed=None) -> dict:
    """Where the models' contact assumption breaks, from the forces a plant's own motion
    implies: ``min_normal_force_n``; ``max_friction_demand`` (|F_t| / F_n while F_n > 0,
    up to the first loss of contact); ``contact_lost_at_s`` (first F_n <= 0, None if
    never); ``slip_at_s`` (first time the demand exceeds ``mu``, or, for a plant that
    can slide (``slip_speed``), the first time it does; None if never)."""
    t, F_n, F_t = np.asarray(t), np.asarray(F_n), np.abs(np.asarray(F_t))
    lost = np.flatnonzero(F_n <= 0.0)
    n = lost[0] if len(lost) else len(t)
    demand = F_t[:n] / F_n[:n] if n else np.zeros(0)
    slip = np.flatnonzero(demand > mu)
    if slip_speed is not None:  # a sliding ball's demand is mu exactly: its speed says it
        sliding = np.flatnonzero(np.asarray(slip_speed)[:n] > SLIDING_M_S)
        if len(sliding) and (not len(slip) or sliding[0] < slip[0]):
            slip = sliding
    return {"min_normal_force_n": float(F_n.min()) if len(F_n) else None,
            "max_friction_demand": float(demand.max()) if len(demand) else None,
            "contact_lost_at_s": float(t[lost[0]]) if len(lost) else None,
            "slip_at_s": float(t[slip[0]]) if len(slip) else None}


def assumption_break(m: dict) -> tuple[str, float] | None:
    """("contact-lost" or "slip", time) for the first break of the contact assumption in
    ``m`` (contact_metrics' figures), None while it holds throughout."""
    events = [(m.get("contact_lost_at_s"), "contact-lost"), (m.get("slip_at_s"), "slip")]
    events = [(at, what) for at, what in events if at is not None]
    if not events:
        return None
    at, what = min(events)
    return what, at
