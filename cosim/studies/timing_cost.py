"""The exact expected quadratic cost of a linear loop under random timing (as Jitterbug
and JitterTime compute it, by propagating the second moment of a jump-linear system).

The loop: a linear plant x' = A x + B u, stepped on the tick grid with its input held
over each tick (the exact zero-order-hold map, ``scipy.linalg.expm``), closed by a
static state feedback u = -K x sampled every ``period`` ticks with a
:class:`cosim.Timing`: sample j reads x at tick j P + J_j, its command is held from tick
j P + J_j + L_j on, and with probability ``drop`` it is lost (the held command stays).
The cost is the run's J = sum over the recorded ticks n = 0 .. N of
h (x_n' Q x_n + u_n' R u_n), u_n the command held at tick n (what the plant steps on).

Per period the loop is one of finitely many linear maps of the augmented state
z = (x, the held command, the sampled command, the reference), one per (jitter,
latency, lost) realisation with its probability: the second moment M = E[z z']
propagates as M <- sum_w p_w Phi_w M Phi_w' and the period's expected cost is
sum_w p_w tr(C_w M), both exact; a step of the reference (u = -K x + G r, the cost on
x - S r) is an affine jump of z, exact in the mean and in M. A jitter plus latency of a period or more (a command pending across a
period's end) is refused.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.linalg import expm

from cosim.core.errors import ConfigurationError
from cosim.core.timing import distribution

__all__ = ["expected_cost", "zoh"]


def zoh(A, B, h: float):
    """(Ad, Bd): the exact map of x' = A x + B u over ``h`` with u held."""
    A, B = np.atleast_2d(np.asarray(A, float)), np.asarray(B, float).reshape(len(A), -1)
    n, m = A.shape[0], B.shape[1]
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = A, B
    e = expm(big * h)
    return e[:n, :n], e[:n, n:]


def _realisations(timing, h: float, period: int):
    """(probability, jitter ticks or None for a lost sample, latency ticks)."""
    jit = distribution("timing", "jitter", timing.jitter, h)
    lat = distribution("timing", "latency", timing.latency, h)
    if max(jit[0]) + max(lat[0]) >= period:
        raise ConfigurationError("timing", "a command pending across the end of its "
                                 "period", variable="timing", expected="jitter + latency "
                                 "shorter than the period, for the exact cost")
    out = [(timing.drop, None, 0)] if timing.drop > 0.0 else []
    if timing.drop < 1.0:
        for (j, pj), (lt, pl) in itertools.product(zip(*jit), zip(*lat)):
            out.append(((1.0 - timing.drop) * pj * pl, j, lt))
    return out


def _period(Ad, Bd, K, G, W, period: int, jitter, latency, ticks: int):
    """(Phi, C): the map of z over ``ticks`` ticks of one period and the quadratic form
    of their cost, for one realisation (``jitter`` None: the sample is lost)."""
    n, m = Bd.shape
    nr = G.shape[1]
    dim = n + 2 * m + nr
    T = np.eye(dim)          # a tick: x := Ad x + Bd held (the reference holds)
    T[:n, :n], T[:n, n:n + m] = Ad, Bd
    S = np.eye(dim)          # the sample: c := -K x + G r
    S[n + m:n + 2 * m, :] = 0.0
    S[n + m:n + 2 * m, :n] = -K
    S[n + m:n + 2 * m, n + 2 * m:] = G
    Pm = np.eye(dim)         # the publication: held := c
    Pm[n:n + m, :] = 0.0
    Pm[n:n + m, n + m:n + 2 * m] = np.eye(m)
    Phi, C = np.eye(dim), np.zeros((dim, dim))
    for r in range(ticks):
        if jitter is not None and r == jitter:
            Phi = S @ Phi
        if jitter is not None and r == jitter + latency:
            Phi = Pm @ Phi
        C += Phi.T @ W @ Phi
        Phi = T @ Phi
    return Phi, C


def expected_cost(A, B, K, h: float, period: int, timing, Q, R, x0, stop: float,
                  u0=None, reference=None) -> float:
    """E[J] of the loop of the module's docstring from ``x0`` (the held command
    ``u0``, default 0) over the ticks 0 .. stop/h.

    Parameters
    ----------
    A, B : array_like
        The plant (n x n, n x m).
    K : array_like
        The state feedback (m x n): u = -K x (+ G r with a reference).
    h : float
        The tick (s).
    period : int
        The controller's period in ticks.
    timing : cosim.Timing
        Its jitter, latency and drop.
    Q, R : array_like
        The cost's weights: on the state's error x - S r and on the held command.
    x0 : array_like
        The start state.
    stop : float
        The run's end (s).
    reference : dict, optional
        A piecewise-constant reference r (nr values) the controller reads:
        ``{"G": m x nr feedforward, "S": n x nr the state it asks for, "r0": r at
        tick 0, "steps": [(tick, r), ...]}``; a step's tick must be a whole number of
        periods (where every sample of the period reads the new value, as a reference
        sampled with the controller gives it).

    Returns
    -------
    float
    """
    Ad, Bd = zoh(A, B, h)
    n, m = Bd.shape
    K = np.asarray(K, float).reshape(m, n)
    ref = reference or {}
    r0 = np.atleast_1d(np.asarray(ref.get("r0", []), float))
    nr = len(r0)
    G = np.asarray(ref.get("G", np.zeros((m, nr))), float).reshape(m, nr)
    Sr = np.asarray(ref.get("S", np.zeros((n, nr))), float).reshape(n, nr)
    steps = {}
    for tick, r in ref.get("steps", []):
        if int(tick) % period:
            raise ConfigurationError("timing", f"a reference step at tick {tick}",
                                     variable="reference", expected="a step at a whole "
                                     "number of periods, for the exact cost")
        steps[int(tick)] = np.atleast_1d(np.asarray(r, float))
    dim = n + 2 * m + nr
    E = np.zeros((n, dim))   # the state's error x - S r
    E[:, :n], E[:, n + 2 * m:] = np.eye(n), -Sr
    W = h * E.T @ np.atleast_2d(Q) @ E
    W[n:n + m, n:n + m] += h * np.atleast_2d(R)
    z0 = np.concatenate([np.asarray(x0, float), np.zeros(m) if u0 is None
                         else np.atleast_1d(u0), np.zeros(m), r0])
    mean, M = z0.copy(), np.outer(z0, z0)
    total = round(stop / h) + 1   # the recorded ticks 0 .. N
    real = _realisations(timing, h, period)
    full = [(p, *_period(Ad, Bd, K, G, W, period, j, lt, period)) for p, j, lt in real]
    cost, done = 0.0, 0
    while total - done >= period:
        if done in steps:  # r := the step's value: z -> J z + d, exactly in mean and M
            d = np.zeros(dim)
            d[n + 2 * m:] = steps[done]
            J = np.eye(dim)
            J[n + 2 * m:, n + 2 * m:] = 0.0
            M = J @ M @ J.T + np.outer(J @ mean, d) + np.outer(d, J @ mean) + np.outer(d, d)
            mean = J @ mean + d
        cost += sum(p * np.trace(C @ M) for p, _, C in full)
        M = sum(p * Phi @ M @ Phi.T for p, Phi, _ in full)
        mean = sum(p * Phi @ mean for p, Phi, _ in full)
        done += period
    if total > done:  # the last, partial period
        if done in steps:
            raise ConfigurationError("timing", f"a reference step at tick {done}",
                                     variable="reference", expected="a step before the "
                                     "run's last, partial period")
        for p, j, lt in real:
            _, C = _period(Ad, Bd, K, G, W, period, j, lt, total - done)
            cost += p * np.trace(C @ M)
    return float(cost)
