"""The implicit coupling's loops: components whose zero-delay connections close a cycle
through at least one component stepped without feedthrough (a plant), stepped together
and iterated with state rollback until the inputs held over the step equal the coupled
outputs at its end (MasterSim's iterated steps; docs/semantics.md, "The implicit
coupling").

At tick k every member's state is saved (``Component.save_state``: an FMU's
``fmi2GetFMUstate``/``fmi3GetFMUState``; a function block has none). One iteration, on
the guess v of the loop's internal values (the members' outputs that feed members):
each member's state restored, its inputs set from v (and from outside the loop as at any
tick), a member without feedthrough stepped to t_{k+p}, a member with feedthrough
evaluated there (``Component.evaluate(k + p)``) on the outputs the others reached;
F(v) is the loop's internal values at t_{k+p}. v = F(v) is solved by Newton's method
(forward differences) or fixed-point iteration to the loops' tolerance (weighted RMS of
F(v) - v over ``tol (1 + |v|)`` at most 1). Then every member is stepped once more on the
solution: a plant's outputs are published at k + p as at any tick, a member with
feedthrough holds its converged output from t_k, so the record shows at tick k the input
held over the step from t_k.
"""

from __future__ import annotations

from cosim.core.component import overrides
from cosim.core.errors import ConfigurationError
from cosim.core.loops import Loop, strongly_connected

__all__ = ["ImplicitLoop", "implicit_loops", "loop_members", "schedule"]


def implicit_loops(components, connections, periods: dict, method: str, tol: float,
                   max_iter: int):
    """The loops of the implicit coupling (see the module's docstring)."""
    return [ImplicitLoop(m, connections, method, tol, max_iter)
            for m in loop_members(components, connections, periods)]


def loop_members(components, connections, periods: dict) -> list[list]:
    """The members of each loop of the implicit coupling: a strongly connected part of
    the zero-delay connection graph with a member without feedthrough (else it is an
    algebraic loop, solved at the instant) whose members share one period (a loop of
    several rates, a sampled controller's, is stepped as under feedthrough), in the
    order they were added."""
    names = [c.name for c in components]
    by_name = {c.name: c for c in components}
    edges = {n: [] for n in names}
    for conn in connections:
        if conn.delay == 0:
            edges[conn.src.name].append(conn.dst.name)
    loops = []
    for part in strongly_connected(names, edges):
        if len(part) == 1 and part[0] not in edges[part[0]]:
            continue
        members = [by_name[n] for n in names if n in part]
        if all(c.feedthrough for c in members):
            continue  # an algebraic loop: Master(loops=...) solves it at the instant
        if len({periods.get(c.name, 1) for c in members}) > 1:
            continue
        loops.append(members)
    return loops


class ImplicitLoop(Loop):
    """One loop of the implicit coupling. Its tear variables are the members' outputs
    that feed a member without feedthrough (the inputs held over the step); the members
    with feedthrough (function blocks) are evaluated at the step's end, in the order of
    their connections, on the outputs the others reached."""

    kind = "implicit"

    def __init__(self, members, connections, method, tol, max_iter):
        self.members = list(members)
        self.name = "loop " + ", ".join(c.name for c in self.members)
        for c in self.members:
            if c.feedthrough and not overrides(c, "evaluate"):
                raise ConfigurationError(c.name, f"in the implicit {self.name}, it cannot "
                                         "be evaluated at the step's end", variable="evaluate",
                                         expected="a component with evaluate (a function "
                                         "block)")
            if not c.feedthrough and not (overrides(c, "save_state")
                                          and getattr(c, "can_save_state", True)):
                raise ConfigurationError(c.name, f"in the implicit {self.name}, it cannot "
                                         "save and restore its state", variable="save_state",
                                         expected="an FMU that can get and set its state "
                                         "(canGetAndSetFMUstate, in this process: "
                                         "isolate=False) or a component with save_state and "
                                         "restore_state")
        self.stepped = [c for c in self.members if not c.feedthrough]
        names = [c.name for c in self.members]
        into_stepped = {c.name for c in self.stepped}
        self._solver(sorted({(conn.src.name, conn.src_port) for conn in connections
                             if conn.delay == 0 and conn.src.name in names
                             and conn.dst.name in into_stepped},
                            key=lambda t: (names.index(t[0]), t[1])),
                     method, tol, max_iter, False)
        evaluated = {c.name: c for c in self.members if c.feedthrough}
        edges = {n: [conn.dst.name for conn in connections if conn.delay == 0
                     and conn.src.name == n and conn.dst.name in evaluated]
                 for n in evaluated}
        parts = strongly_connected(list(evaluated), edges)
        if any(len(pt) > 1 or pt[0] in edges[pt[0]] for pt in parts):
            raise ConfigurationError(self.members[0].name, f"the implicit {self.name} holds "
                                     "an algebraic loop of its members with feedthrough",
                                     variable="coupling", expected="a loop through a "
                                     "component without feedthrough")
        self.evaluated = [evaluated[pt[0]] for pt in parts]

    def tick(self, k: int, p: int, deliver, step, out, sched: dict, pending: dict) -> None:
        """Solve the loop over the step from tick ``k`` to ``k + p`` and step it on the
        solution (``sched``: name -> the member's schedule entry). A member without
        feedthrough's outputs go to ``pending`` (published at ``k + p``); the others
        hold their converged outputs from tick ``k``."""
        saved = {c.name: c.save_state() for c in self.stepped}
        now = {c.name: out[c.name] for c in self.stepped}  # their outputs at t_k

        def held(v):  # the tear values, as the inputs held over the step
            for (n, i), x in zip(self.tears, v):
                out[n][i] = float(x)

        def sweep(v):
            if v is None:
                return [out[n][i] for n, i in self.tears]
            for c in self.stepped:
                out[c.name] = list(now[c.name])
            held(v)
            reached = {}
            for c in self.stepped:
                _, _, name, buf, pl, ot, _ = sched[c.name]
                c.restore_state(saved[name])
                deliver(c, buf, pl, ot, k)
                c.do_step(k, p)
                reached[name] = list(c.get_outputs())
            out.update(reached)  # the members with feedthrough see t_{k+p}
            for c in self.evaluated:
                _, _, name, buf, pl, ot, _ = sched[c.name]
                deliver(c, buf, pl, ot, k + p)
                c.evaluate(k + p)
                out[name] = list(c.get_outputs())
            return [out[n][i] for n, i in self.tears]
        try:
            self.solve(k, sweep)
            v = [out[n][i] for n, i in self.tears]  # the last sweep's, converged
            for c in self.stepped:  # at t_k again, stepped once more on the solution
                out[c.name] = list(now[c.name])
            held(v)
            for c in self.stepped:
                _, _, name, buf, pl, ot, pub = sched[c.name]
                c.restore_state(saved[name])
                deliver(c, buf, pl, ot, k)
                pending[name] = step(c, k, p, pub)
            for c in self.stepped:
                out[c.name] = now[c.name]
            for c in self.evaluated:  # held from t_k: the converged values
                for conn in sched[c.name][6]:
                    conn.publish(k, out[c.name][conn.src_port])
        finally:
            for c in self.stepped:
                c.free_state(saved[c.name])


def schedule(loops, run, ft_sched, pl_sched) -> list:
    """Each loop with its period and its members' schedule entries (by name); refuses
    a loop whose members differ in period or have a timing."""
    entries = {e[2]: e[:7] for e in ft_sched + pl_sched}
    out = []
    for lp in loops:
        mine = {c.name: entries[c.name] for c in lp.members}
        periods = {e[1] for e in mine.values()}
        timed = [n for n in mine if n in run.timing]
        if len(periods) > 1 or timed:
            raise ConfigurationError(lp.members[0].name, f"the implicit {lp.name} "
                                     + ("has members with a timing: " + ", ".join(timed)
                                        if timed else "has members of different periods"),
                                     variable="coupling", expected="a loop of components "
                                     "stepped together, without a timing")
        out.append((lp, periods.pop(), mine))
    return out
