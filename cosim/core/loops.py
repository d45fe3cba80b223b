"""Algebraic loops: components with feedthrough whose zero-delay connections close a
cycle, solved at every tick where they are due (OMSimulator's ``AlgLoop``: a strongly
connected part of the connection graph, solved at one communication point).

A loop's components are evaluated without a step (``Component.evaluate``: an FMU's
outputs for the inputs just set, as FMI allows at a communication point; a function
block's function) in one sweep order; the outputs that feed a component earlier in the
sweep are the loop's tear variables y, and one sweep is a map y -> F(y). The loop is
solved for F(y) = y

- ``"fixed-point"``: y <- F(y) (converges where F contracts);
- ``"newton"``: y <- y - (J - I)^-1 (F(y) - y), J = dF/dy by forward differences, one
  sweep per tear variable;

from the tear values of the tick before, to a weighted RMS norm of F(y) - y, each
element scaled by ``tol * (1 + |y|)``, at most 1 (``tol`` default 1e-12), in at most
``max_iter`` iterations; then every component of the loop is stepped on the converged
inputs. A loop that does not converge ends the run (a SimulationError naming the loop,
the tick and the residual). Each loop counts its iterations; ``record=True`` keeps the
iterations and the residual of every tick it was solved at.
"""

from __future__ import annotations

import math

import numpy as np

from cosim.core.component import overrides
from cosim.core.errors import ConfigurationError, SimulationError

__all__ = ["LOOP_METHODS", "Loop", "strongly_connected", "plan", "with_loops", "newton_step",
           "weighted_rms"]

LOOP_METHODS = ("fixed-point", "newton")


def strongly_connected(names, edges) -> list[list[str]]:
    """The strongly connected parts of the graph ``edges`` ({name: successors}) in
    topological order of the condensation (Tarjan's algorithm, iterative)."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]
    for root in names:
        if root in index:
            continue
        work = [(root, iter(edges.get(root, ())))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(edges.get(w, ()))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    part = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        part.append(w)
                        if w == v:
                            break
                    out.append(part)
    return out[::-1]


def weighted_rms(r, y, tol: float) -> float:
    """The weighted RMS norm of a loop's residual ``r`` at ``y``: each element over
    ``tol (1 + |y|)``; converged at most 1."""
    return float(np.sqrt(np.mean((np.asarray(r) / (tol * (1.0 + np.abs(y)))) ** 2)))


def newton_step(y, fy, sweep):
    """One Newton step on ``F(y) = y`` from ``y`` (``fy = F(y)``), the Jacobian of F by
    forward differences, one ``sweep`` (F) a variable; a fixed-point step where the
    Jacobian is singular."""
    n = len(y)
    J = np.empty((n, n))
    for i in range(n):
        d = math.sqrt(np.finfo(float).eps) * max(1.0, abs(y[i]))
        yi = y.copy()
        yi[i] += d
        J[:, i] = (np.array(sweep(yi), dtype=float) - fy) / d
    try:
        return y - np.linalg.solve(J - np.eye(n), fy - y)
    except np.linalg.LinAlgError:
        return fy


def plan(components, connections, method: str, tol: float, max_iter: int,
         record: bool = False):
    """``(order, loops)``: the components with feedthrough in an order their zero-delay
    connections allow, each loop's members together, and a :class:`Loop` per loop."""
    ft = [c for c in components if c.feedthrough]
    names = [c.name for c in ft]
    by_name = {c.name: c for c in ft}
    edges = {n: [] for n in names}
    for conn in connections:
        if conn.delay == 0 and conn.src.feedthrough and conn.dst.feedthrough:
            edges[conn.src.name].append(conn.dst.name)
    order, loops = [], []
    for part in strongly_connected(names, edges):
        members = [by_name[n] for n in names if n in part]  # the order they were added
        if len(part) == 1 and part[0] not in edges[part[0]]:
            order.append(members[0])
            continue
        loop = Loop(members, connections, method, tol, max_iter, record)
        order.extend(loop.members)
        loops.append(loop)
    return order, loops


class Loop:
    """One algebraic loop (see the module's docstring)."""

    #: marks a loop among a tick's schedule entries (a timing schedule is not one)
    is_loop = True
    #: what kind of loop, in messages
    kind = "algebraic"

    def __init__(self, members, connections, method, tol, max_iter, record=False):
        self.members = list(members)
        self.name = "loop " + ", ".join(c.name for c in self.members)
        for c in self.members:
            if not overrides(c, "evaluate"):
                raise ConfigurationError(c.name, f"in the algebraic {self.name}, it cannot "
                                         "be evaluated without a step", variable="evaluate",
                                         expected="components that can (FMUs, function "
                                         "blocks), or a delay in the loop")
        pos = {c.name: i for i, c in enumerate(self.members)}
        # tear variables: the outputs that feed a member at or before their own place
        tears = {(conn.src.name, conn.src_port) for conn in connections
                 if conn.delay == 0 and conn.src.name in pos and conn.dst.name in pos
                 and pos[conn.dst.name] <= pos[conn.src.name]}
        self._solver(sorted(tears, key=lambda t: (pos[t[0]], t[1])), method, tol, max_iter,
                     record)

    def _solver(self, tears, method, tol, max_iter, record) -> None:
        """The tear variables ``[(member name, output index)]`` and their names, how they
        are solved, and the counts of a run."""
        by_name = {c.name: c for c in self.members}
        self.tears = tears
        self.tear_names = [f"{n}.{by_name[n].outputs[i]}" for n, i in tears]
        self.method, self.tol, self.max_iter, self.record = method, tol, max_iter, record
        self.solved = 0             # ticks solved at
        self.iterations = 0         # iterations over all of them
        self.max_iterations = 0
        self.max_residual = 0.0     # the largest converged weighted RMS residual
        self.trace: list = []       # (tick, iterations, residual) with record=True

    def norm(self, r, y) -> float:
        """The weighted RMS norm of the residual ``r`` at ``y``."""
        return weighted_rms(r, y, self.tol)

    def solve(self, k: int, sweep) -> None:
        """Solve the loop at tick ``k``: ``sweep(y) -> F(y)`` evaluates the members on
        the tear values ``y`` (``sweep(None)``: the tear values as they are, nothing
        evaluated); leaves the members evaluated on the solution."""
        y = np.array(sweep(None), dtype=float)  # the tick before's tears, one sweep
        it, res = 0, math.inf
        fy = np.array(sweep(y), dtype=float)
        while True:
            r = fy - y
            res = self.norm(r, y)
            if res <= 1.0:
                break
            if it >= self.max_iter or not np.all(np.isfinite(r)):
                raise SimulationError(self.members[0].name, f"the {self.kind} {self.name} did "
                                      f"not converge by {self.method} at tick {k}: residual "
                                      f"{float(np.max(np.abs(r))):.3g} (weighted RMS "
                                      f"{res:.3g}) after {it} iterations",
                                      variable=", ".join(self.tear_names),
                                      time=self.members[0].t0 + k * self.members[0].h,
                                      expected=f"a residual below loop_tol {self.tol:g}"
                                      + (" (newton for a loop that fixed-point iteration "
                                         "does not contract)" if self.method == "fixed-point"
                                         else ""))
            it += 1
            y = fy if self.method == "fixed-point" else newton_step(y, fy, sweep)
            fy = np.array(sweep(y), dtype=float)
        self.solved += 1
        self.iterations += it
        self.max_iterations = max(self.max_iterations, it)
        self.max_residual = max(self.max_residual, float(np.max(np.abs(fy - y), initial=0.0)))
        if self.record:
            self.trace.append((k, it, float(np.max(np.abs(fy - y), initial=0.0))))
        # the members are left evaluated on y, their outputs F(y): the step that follows
        # sets their inputs from these

    def tick(self, k: int, deliver, step, out) -> None:
        """Solve the loop at tick ``k`` (its members evaluated without a step, on the
        schedule entries :func:`with_loops` gave it), then step its members on the
        converged inputs (``deliver``, ``step``: the coupling's; ``out``: the run's
        output values)."""
        due = [e for e in self.sched if k % e[1] == 0]
        if not due:
            return

        def sweep(y):
            if y is not None:
                for (n, i), v in zip(self.tears, y):
                    out[n][i] = float(v)
                for c, _, name, buf, pl, ot, _ in due:  # the others hold their outputs
                    deliver(c, buf, pl, ot, k)
                    c.evaluate(k)
                    out[name] = list(c.get_outputs())
            return [out[n][i] for n, i in self.tears]
        self.solve(k, sweep)
        for c, p, name, buf, pl, ot, pub in due:
            deliver(c, buf, pl, ot, k)
            out[name] = step(c, k, p, pub)

    def report(self) -> dict:
        """The loop's iterations: max and mean over the ticks it was solved at."""
        return {"tears": self.tear_names, "method": self.method, "ticks": self.solved,
                "iterations_max": self.max_iterations,
                "iterations_mean": self.iterations / self.solved if self.solved else 0.0,
                "residual_max": self.max_residual}


def with_loops(loops, entries):
    """A tick's schedule (entries ``(component, period, name, ..., timing)``) with each
    loop's members as one entry, at the first member's place, whose last field is the
    :class:`Loop`; refuses a loop whose members have a timing."""
    for loop in loops:
        members = {c.name for c in loop.members}
        mine = [e for e in entries if e[2] in members]
        loop.sched = [e[:7] for e in mine]
        timed = [e[2] for e in mine if e[7] is not None]
        if timed:
            raise ConfigurationError(loop.members[0].name, f"the algebraic {loop.name} "
                                     "has members with a timing: " + ", ".join(timed),
                                     variable="loops", expected="a loop of components "
                                     "without a timing")
    firsts = {lp.members[0].name: lp for lp in loops}
    inside = {c.name for lp in loops for c in lp.members}
    return [e[:7] + (firsts[e[2]],) if e[2] in firsts else e
            for e in entries if e[2] in firsts or e[2] not in inside]
