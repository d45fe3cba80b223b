"""The plate's motion over one tick: the one rule every kinematic plant uses."""

from __future__ import annotations

__all__ = ["extrapolate"]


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
