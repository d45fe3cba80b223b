"""The strong coupling's group: the continuous components of a system (Model Exchange
FMUs) integrated together as one ODE by one integrator (docs/semantics.md, "The strong
coupling"), OMSimulator's strongly coupled systems under one solver.

A member has the ODE hooks of the component protocol (``ode_begin``, ``ode_load``,
``ode_derivatives``, ``ode_indicators``, ``ode_next_event``, ``ode_completed``,
``ode_event``, ``ode_commit``; :class:`cosim.fmi.model_exchange.ModelExchangeFMU`).
Over each step from t_k the inputs from outside the group are held; the group's state
is every member's states, and at every right-hand-side evaluation the members are
loaded in an order of their zero-delay connections, each one's inputs from the others
set from their outputs at that instant (through the connections' modifiers), an
algebraic loop among them solved by Newton's method on its tear variables. One DOP853
integrates the whole; the members' event indicators are watched together (a crossing
located by Brent's method on the dense output), their time events and step events too,
and at an event every member does its event iteration at that instant.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.core.connection import apply_chain
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.core.loops import newton_step, weighted_rms

__all__ = ["StrongGroup", "ODE_HOOKS", "EVENT_TOL"]

#: the hooks a member of the group needs
ODE_HOOKS = ("ode_begin", "ode_load", "ode_derivatives", "ode_indicators",
             "ode_next_event", "ode_completed", "ode_event", "ode_commit")
#: events are placed within this many seconds after their crossing
EVENT_TOL = 1e-12


class StrongGroup:
    """The continuous components of a system, integrated as one ODE (see the module's
    docstring)."""

    def __init__(self, members, connections, rtol: float = 1e-10, atol: float = 1e-12,
                 tol: float = 1e-12, max_iter: int = 50):
        for c in members:
            missing = [h for h in ODE_HOOKS if not hasattr(c, h)]
            if missing:
                raise ConfigurationError(c.name, "cannot be integrated with the others as "
                                         "one ODE", variable=missing[0], expected="a Model "
                                         "Exchange FMU in this process (isolate=False)")
        self.members = list(members)
        self.name = "group " + ", ".join(c.name for c in self.members)
        pos = {c.name: i for i, c in enumerate(self.members)}
        # inside the group: (src index, src port, dst index, dst port, modifiers)
        self.links = []
        for conn in connections:
            if conn.src.name in pos and conn.dst.name in pos:
                if conn.delay:
                    raise ConfigurationError(conn.dst.name, "a delayed connection inside "
                                             "the strong coupling's group",
                                             variable=conn.dst.inputs[conn.dst_port],
                                             expected="connections without delay between "
                                             "continuous components")
                self.links.append((pos[conn.src.name], conn.src_port, pos[conn.dst.name],
                                   conn.dst_port, list(conn.modifiers)))
        self.order = self._order()
        place = {i: n for n, i in enumerate(self.order)}
        # tear variables: outputs read by a member loaded before (or as) their source
        self.tears = sorted({(s, sp) for s, sp, d, _, _ in self.links
                             if place[d] <= place[s]})
        self.rtol, self.atol, self.tol, self.max_iter = rtol, atol, tol, max_iter
        self.rhs_calls = 0
        self.iterations = 0
        self._h_try = None  # the integrator's last step size

    def _order(self) -> list[int]:
        """Members whose outputs do not depend on their inputs first, then the others
        in the order of their connections (a cycle among them is torn)."""
        n = len(self.members)

        def direct(i):
            c = self.members[i]
            fo = getattr(c, "feedthrough_outputs", None)
            return fo is None or len(fo) > 0
        first = [i for i in range(n) if not direct(i)]
        rest = [i for i in range(n) if direct(i)]
        done, order = set(first), list(first)
        while rest:
            ready = [i for i in rest if all(s in done for s, _, d, _, _ in self.links
                                            if d == i)]
            pick = ready[0] if ready else rest[0]
            order.append(pick)
            done.add(pick)
            rest.remove(pick)
        return order

    # --- one evaluation of the whole ------------------------------------------------------
    def _sweep(self, t, xs, t0, y, outs):
        for (s, sp), v in zip(self.tears, y):
            outs[s][sp] = v
        for i in self.order:
            c = self.members[i]
            for s, sp, d, dp, mods in self.links:
                if d == i:
                    c.w[dp] = apply_chain(mods, outs[s][sp]) if mods else outs[s][sp]
            outs[i] = list(c.ode_load(t, xs[i], t0))
        return np.array([outs[s][sp] for s, sp in self.tears], dtype=float)

    def _load(self, t, X, t0):
        """Every member loaded at ``t`` on the group's state ``X`` with consistent
        inputs (the tears solved); returns the outputs, member by member."""
        xs = np.split(np.asarray(X, dtype=float), self._cuts)
        outs = [list(c.get_outputs()) for c in self.members]
        if not self.tears:
            self._sweep(t, xs, t0, [], outs)
            return outs
        y = np.array([outs[s][sp] for s, sp in self.tears], dtype=float)

        def sweep(v):
            return self._sweep(t, xs, t0, v, outs)
        for it in range(self.max_iter + 1):
            fy = sweep(y)
            if weighted_rms(fy - y, y, self.tol) <= 1.0:
                self.iterations += it
                return outs
            y = newton_step(y, fy, sweep)
        raise SimulationError(self.members[0].name, f"the algebraic loop inside the strong "
                              f"{self.name} did not converge at t = {t:.6g} s", time=t,
                              expected=f"a residual below {self.tol:g}")

    def _rhs(self, t, X, t0):
        self.rhs_calls += 1
        self._load(t, X, t0)
        return np.concatenate([c.ode_derivatives() for c in self.members])

    def _indicators(self, t, X, t0):
        self._load(t, X, t0)
        return np.concatenate([c.ode_indicators() for c in self.members])

    def start_outputs(self, t0: float) -> list:
        """The members' outputs at the start, the loops among them solved on the inputs
        they hold (the start values of what comes from outside)."""
        xs = [c.ode_begin(0) for c in self.members]
        self._cuts = np.cumsum([len(x) for x in xs])[:-1]
        return self._load(t0, np.concatenate(xs), t0)

    # --- one step -----------------------------------------------------------------------
    def step(self, tick: int, n: int, h: float, t_start: float) -> list:
        """Integrate the group from tick ``tick`` over ``n`` ticks (the inputs from
        outside held); returns the members' outputs at the step's end."""
        from scipy.integrate import DOP853
        from scipy.optimize import brentq
        t0, t1 = t_start + tick * h, t_start + (tick + n) * h
        xs = [c.ode_begin(tick) for c in self.members]
        self._cuts = np.cumsum([len(x) for x in xs])[:-1]
        X, t = np.concatenate(xs), t0
        z = self._indicators(t, X, t0)
        while t < t1:
            nxt = [c.ode_next_event() for c in self.members]
            t_ev = min((e for e in nxt if e is not None and t < e), default=None)
            t_stop = t1 if t_ev is None or t_ev >= t1 else t_ev
            # the step size the solver reached before: no new guess at every tick
            solver = DOP853(lambda tt, xx: self._rhs(tt, xx, t0), t, X, t_stop,
                            rtol=self.rtol, atol=self.atol,
                            first_step=min(self._h_try or (t_stop - t), t_stop - t))
            kind = None
            while solver.status == "running":
                t_prev = solver.t
                msg = solver.step()
                if solver.status == "failed":
                    raise SimulationError(self.members[0].name, f"the strong {self.name}: "
                                          f"integration failed: {msg}", time=solver.t,
                                          expected="a successful step")
                self._h_try = getattr(solver, "h_abs", None) or self._h_try
                z_new = self._indicators(solver.t, solver.y, t0)
                crossed = np.flatnonzero(np.sign(z_new) != np.sign(z)) if len(z) else []
                if len(crossed):
                    dense = solver.dense_output()
                    at = min(self._root(lambda tt, i=i: self._indicators(tt, dense(tt), t0)[i],
                                        t_prev, solver.t, brentq) for i in crossed)
                    X, t, kind = dense(at), at, "state"
                    break
                z = z_new
                if any(c.ode_completed(solver.t) for c in self.members):
                    X, t, kind = solver.y.copy(), solver.t, "step"
                    break
            else:
                X, t = solver.y.copy(), solver.t
                if t_ev is not None and t == t_ev:
                    kind = "time"
            if kind is not None:
                self._load(t, X, t0)
                xs = np.split(X, self._cuts)
                X = np.concatenate([c.ode_event(t, x, kind, t0)
                                    for c, x in zip(self.members, xs)])
                z = self._indicators(t, X, t0)
        outs = self._load(t1, X, t0)
        for c, x in zip(self.members, np.split(X, self._cuts)):
            c.ode_commit(x)
        return outs

    @staticmethod
    def _root(f, a, b, brentq) -> float:
        """The crossing of ``f`` in (a, b], a hair past it (in the new domain)."""
        fa = f(a)
        try:
            root = brentq(f, a, b, xtol=EVENT_TOL / 4, rtol=4 * np.finfo(float).eps)
        except ValueError:
            return b
        t, step = root, EVENT_TOL / 4
        while np.sign(f(t)) == np.sign(fa) and t < b:
            t = min(t + step, b)
            step *= 2
        return t

    def tick(self, run, k: int, p: int, entries: dict, pending: dict) -> None:
        """The coupling's step of the group from tick ``k`` over ``p`` ticks: the
        members' outputs refused where not finite, else held back to ``k + p``
        (``pending``) and published to their delayed connections."""
        outs = self.step(k, p, run.h, run.t0)
        for c, y in zip(self.members, outs):
            if not all(map(math.isfinite, y)):
                i = next(i for i, v in enumerate(y) if not math.isfinite(v))
                raise SimulationError(c.name, "output is not finite", variable=c.outputs[i],
                                      time=run.t0 + (k + p) * run.h, expected="a finite value")
            pending[c.name] = list(y)
            for conn in entries[c.name][6]:
                conn.publish(k + p, y[conn.src_port])

    def report(self) -> dict:
        return {"group": self.name, "rhs_calls": self.rhs_calls,
                "loop_iterations": self.iterations}
