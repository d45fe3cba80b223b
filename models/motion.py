"""The plate's motion over one tick: the one rule every kinematic plant uses.

The angles of the plate reach a plant as held (angle, rate, acceleration) triples
(FMI's input derivatives, docs/semantics.md); :func:`extrapolate` moves them over a
step and :func:`tick_triple` chooses the triple for a known motion (Rentsch eq 3.50's
centripetal term makes the choice matter).
"""

from __future__ import annotations

__all__ = ["extrapolate", "kinematic_triples", "tick_triple", "tick_motion"]


def kinematic_triples(names) -> list[tuple[int, int, int]]:
    """Index triples (X, X_dot, X_ddot) among port names: the angles held with their
    rates and accelerations, which :func:`extrapolate` moves over a step."""
    idx = {n: i for i, n in enumerate(names)}
    return [(idx[n], idx[n + "_dot"], idx[n + "_ddot"]) for n in names
            if n + "_dot" in idx and n + "_ddot" in idx]


def extrapolate(w, triples, tau: float):
    """Inputs at ``tau`` seconds into a step, for held (angle, rate, acceleration) triples.

    Each triple ``(i, j, k)`` indexes an angle, its rate and its acceleration in ``w``;
    over the step the angle moves as ``w[i] + w[j] tau + w[k] tau^2 / 2`` and the rate as
    ``w[j] + w[k] tau`` (constant acceleration over the step, FMI's input-derivative
    extrapolation). Other entries are held (zero-order hold). ``w`` is not modified.
    """
    if tau == 0.0 or not triples:
        return w
    out = list(w)
    for i, j, k in triples:
        a, ad, add = w[i], w[j], w[k]
        out[i] = a + ad * tau + 0.5 * add * tau * tau
        out[j] = ad + add * tau
    return out


def tick_triple(a0, a1, r0, r1, h: float):
    """The (angle, rate, acceleration) to hold over the tick [t, t + h] for a motion
    with angle ``a0``, ``a1`` and rate ``r0``, ``r1`` at the tick's two ends.

    A held triple moves the plate on the quadratic a + r tau + c tau^2 / 2
    (:func:`extrapolate`; docs/semantics.md), which cannot meet angle and rate at both
    ends. This rule takes the quadratic through both end angles whose acceleration is
    the tick mean of the rate::

        c = (r1 - r0) / h,    r = (a1 - a0) / h - (r1 - r0) / 2,    a = a0.

    Its rate r + c tau is the least-squares line to the motion's rate over the tick:
    the residual is zero in the mean (the angle is met at both ends, so the plate's
    angle is continuous from tick to tick) and in the Simpson-weighted sum over RK4's
    stages (0, h/2, h); the held rate differs from the motion's by O(h^2 a''' / 12).
    The alternative of holding the rate exact at both ends (r = r0, the same c) leaves
    the angle a jump of h^3 a''' / 12 at every tick and a mean rate bias of
    h^2 a''' / 12, which the centripetal term u Omega^2 of Rentsch's eq 3.50 turns into
    a drift of the ball (7e-4 m for plate-wave at 1 ms, against 5e-6 m with this rule).

    Works on floats and elementwise on numpy arrays (the file replay's tick table).
    """
    da, dr = a1 - a0, r1 - r0
    return a0, da / h - 0.5 * dr, dr / h


def tick_motion(angle, rate, h: float):
    """Three functions of the tick's start time t -- the angle, rate and acceleration to
    hold over [t, t + h] (:func:`tick_triple`) -- for a source that knows the motion's
    angle(t) and rate(t). The rate and acceleration of one t share one triple (the
    angle and rate at both ends are evaluated once)."""

    last = [None, None]  # a source asks for all three at one t: the triple is made once

    def triple(t):
        if last[0] != t:
            last[0], last[1] = t, tick_triple(angle(t), angle(t + h), rate(t), rate(t + h), h)
        return last[1]

    return (angle, lambda t: triple(t)[1], lambda t: triple(t)[2])
