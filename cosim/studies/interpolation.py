"""The interpolation of an input file's rows at the ticks: a quintic or cubic spline,
or the Hermite polynomial of the rows' values and derivatives (see
:mod:`cosim.studies.inputs` for which applies), a piece of rows at a time."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline

__all__ = ["hermite", "spline", "Piece", "fit_piece", "interpolate", "all_on_rows",
           "DEGREE"]


def all_on_rows(t, x) -> bool:
    """Whether every time in ``x`` is on one of the rows' times ``t`` (within 1e-9 of
    the row interval: the rounding of k h against the file's times, for a file sampled
    on the tick grid). Pointwise, then all: the same answer for ``x`` in pieces."""
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 2)
    s = (x - t[i]) / (t[i + 1] - t[i])
    return bool(np.all(np.minimum(np.abs(s), np.abs(1.0 - s)) <= 1e-9))


def hermite(t, y, d1, d2, x, on_rows=None):
    """Value and first derivative at ``x`` of the piecewise Hermite polynomial through
    ``y`` and its derivative ``d1`` (and second derivative ``d2``, if not None) at the
    rows' times ``t``: cubic per interval, or quintic with ``d2``. Local to each
    interval, so a chunk's values do not depend on rows outside it. ``on_rows`` is
    :func:`all_on_rows` over all the ticks the rows give (computed on ``x`` if None): a part
    of those ticks takes the branch that all of them take, so the bits are the same."""
    if len(t) == 1:  # a one-row segment: its Taylor polynomial
        dx = (x - t[0])[:, None]
        acc = 0.0 if d2 is None else d2[0]
        return y[0] + d1[0] * dx + 0.5 * acc * dx * dx, d1[0] + acc * dx
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 2)
    dt = (t[i + 1] - t[i])[:, None]
    s = (x - t[i])[:, None] / dt
    if all_on_rows(t, x) if on_rows is None else on_rows:
        # every tick on a row: the rows' own values
        near = np.where(s[:, 0] > 0.5, i + 1, i)
        return y[near], d1[near]
    y0, y1, p0, p1 = y[i], y[i + 1], d1[i] * dt, d1[i + 1] * dt
    s2 = s * s
    s3 = s2 * s
    if d2 is None:
        val = (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * p0 \
            + (3 * s2 - 2 * s3) * y1 + (s3 - s2) * p1
        der = (6 * s2 - 6 * s) * (y0 - y1) + (3 * s2 - 4 * s + 1) * p0 + (3 * s2 - 2 * s) * p1
        return val, der / dt
    q0, q1 = d2[i] * dt * dt, d2[i + 1] * dt * dt
    s4 = s3 * s
    s5 = s4 * s
    val = (1 - 10 * s3 + 15 * s4 - 6 * s5) * y0 + (s - 6 * s3 + 8 * s4 - 3 * s5) * p0 \
        + (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5) * q0 \
        + (0.5 * s3 - s4 + 0.5 * s5) * q1 + (-4 * s3 + 7 * s4 - 3 * s5) * p1 \
        + (10 * s3 - 15 * s4 + 6 * s5) * y1
    der = (-30 * s2 + 60 * s3 - 30 * s4) * (y0 - y1) \
        + (1 - 18 * s2 + 32 * s3 - 15 * s4) * p0 \
        + (s - 4.5 * s2 + 6 * s3 - 2.5 * s4) * q0 \
        + (1.5 * s2 - 4 * s3 + 2.5 * s4) * q1 + (-12 * s2 + 28 * s3 - 15 * s4) * p1
    return val, der / dt


def spline(t, y, x, k: int, derivative: bool, fit=None):
    """Interpolating spline of degree k (lower for few rows) through y at t, at x; ``fit``
    is that spline already fitted (:func:`fit_piece`)."""
    if len(t) == 1:  # a one-row segment holds its value
        val = np.repeat(y[:1], len(x), axis=0)
        return (val, np.zeros_like(val)) if derivative else (val, None)
    s = make_interp_spline(t, y, k=min(k, len(t) - 1)) if fit is None else fit
    return s(x), (s(x, 1) if derivative else None)


DEGREE = {"spline5": 5, "spline3": 3}


class Piece:
    """The ticks ``k_lo`` .. ``k_hi - 1`` and the file rows they are interpolated from:
    times ``t`` and the used columns ``v`` (in the order of ``InputTable._src``)."""

    __slots__ = ("k_lo", "k_hi", "t", "v")

    def __init__(self, k_lo: int, k_hi: int, t: np.ndarray, v: np.ndarray):
        self.k_lo, self.k_hi, self.t, self.v = k_lo, k_hi, t, v


def fit_piece(piece: Piece, groups, h: float, chunk_ticks: int):
    """What evaluating ``piece`` at any of its ticks needs, computed once: the fitted
    spline of each spline group (None for the others and for a one-row piece) and, with a
    Hermite group, :func:`all_on_rows` over all of the piece's ticks (in chunks of
    ``chunk_ticks``, so that the memory is one chunk's)."""
    t, v = piece.t, piece.v
    splines = [make_interp_spline(t, v[:, src], k=min(DEGREE[kind], len(t) - 1))
               if kind in DEGREE and len(t) > 1 else None for kind, src, _ in groups]
    on_rows = None
    if len(t) > 1 and any(kind == "hermite" for kind, _, _ in groups):
        on_rows = True
        for k in range(piece.k_lo, piece.k_hi, chunk_ticks):
            if not all_on_rows(t, np.arange(k, min(k + chunk_ticks, piece.k_hi)) * h):
                on_rows = False
                break
    return splines, on_rows


def interpolate(t, v, x, groups, n_state: int, fits=None):
    """The interpolated state (angle and rate, or value, per group) at times ``x`` from
    the rows ``t``, ``v``; ``fits`` from :func:`fit_piece` (or None: fitted on ``x``)."""
    splines, on_rows = fits if fits is not None else ([None] * len(groups), None)
    out = np.empty((len(x), n_state))
    for (kind, src, dst), fit in zip(groups, splines):
        if kind == "spline5":
            val, der = spline(t, v[:, src], x, 5, True, fit)
            out[:, dst[0]], out[:, dst[1]] = val[:, 0], der[:, 0]
        elif kind == "spline3":
            val, _ = spline(t, v[:, src], x, 3, False, fit)
            out[:, dst[0]] = val[:, 0]
        else:
            d2 = v[:, src[2]:src[2] + 1] if len(src) == 3 else None
            val, der = hermite(t, v[:, src[0]:src[0] + 1], v[:, src[1]:src[1] + 1], d2, x,
                                on_rows)
            out[:, dst[0]], out[:, dst[1]] = val[:, 0], der[:, 0]
    return out
