"""Couplings: how a master steps its components through one tick.

A coupling is libcosim's *algorithm*, kept apart from the run that executes it
(:class:`cosim.core.run.Run`): it decides, for one run, which components are stepped
as components with feedthrough (:meth:`Coupling.assign`), in which order
(:meth:`Coupling.order`), how the start values settle before the first step
(:meth:`Coupling.initialise`), and it steps the ticks (:meth:`Coupling.ticks`). A new
coupling is a new class; ``Master(coupling=...)`` takes one of :data:`COUPLINGS` by
name or an instance.

Both couplings of today are :class:`FixedStep` couplings: at tick k, first the
components stepped with feedthrough in the order of their zero-delay connections
(sampling their inputs at t_k, their outputs holding from t_k), then the plants take
their inputs of t_k, the observers read t_k, and the plants step to t_{k+period}
(docs/semantics.md, "One tick"); a component with a timing (:mod:`cosim.core.timing`)
samples at its schedule's ticks instead, its late outputs published at the start of
their tick:

- :class:`Feedthrough` steps the components as they declare themselves;
- :class:`Jacobi` is libcosim's fixed-step algorithm: every component is stepped as one
  without feedthrough, the start values are propagated along the connections before
  the first step, and time is reckoned in integer nanoseconds as libcosim does
  (:class:`~cosim.core.ticks.NanosecondClock`).
"""

from __future__ import annotations

import abc
import math
from typing import ClassVar, Iterator

from cosim.core.component import Component, overrides, partly_feedthrough
from cosim.core.connection import apply_chain
from cosim.core.errors import (ConfigurationError, CosimError, RunEnded, SimulationError,
                               inputs_refused)
from cosim.core.ticks import NanosecondClock

__all__ = ["Coupling", "FixedStep", "Feedthrough", "Jacobi", "Implicit", "Strong",
           "COUPLINGS",
           "coupling",
           "feedthrough_order"]


def feedthrough_order(components, connections):
    """``(order, None)``: the components with feedthrough in the order their zero-delay
    connections need; ``(None, names)``: the components left in an algebraic loop."""
    ft = [c for c in components if c.feedthrough]
    deps = {c.name: set() for c in ft}
    for conn in connections:
        if conn.delay == 0 and conn.src.feedthrough and conn.dst.feedthrough:
            deps[conn.dst.name].add(conn.src.name)
    order, done = [], set()
    while len(order) < len(ft):
        ready = [c for c in ft if c.name not in done and deps[c.name] <= done]
        if not ready:
            return None, sorted(n for n in deps if n not in done)
        for c in ready:
            order.append(c)
            done.add(c.name)
    return order, None


class Coupling(abc.ABC):
    """The protocol of a coupling; see the module's docstring.

    A run calls, in this order: :meth:`assign` (before anything is set up; the run
    restores the components' declared ``feedthrough`` flags when it ends),
    :meth:`order` (after the noise is reseeded, before the components' set-up), then
    iterates :meth:`ticks`, which calls :meth:`initialise` once the components' start
    outputs are read.
    """

    #: the name the coupling is chosen by (``Master(coupling=name)``, ``--coupling``)
    name: ClassVar[str]

    @abc.abstractmethod
    def assign(self, components: list[Component], connections,
               periods: dict | None = None) -> None:
        """Set each component's ``feedthrough`` flag as this coupling steps it
        (``periods``: each component's period in ticks)."""

    @abc.abstractmethod
    def order(self, components: list[Component], connections) -> list[Component]:
        """The components stepped with feedthrough, in the order they are stepped at a
        tick; refuse a system the coupling cannot step (ConfigurationError)."""

    def initialise(self, run, conns_in: dict) -> None:
        """Settle the start values before the first step (nothing by default)."""

    def clock(self, h: float, t0: float):
        """How the components reckon a step's time (``Component.clock``): None, the
        default, for ``t0 + tick * h``."""
        return None

    def loop_report(self) -> list[dict]:
        """What the last run's loops did (none by default)."""
        return []

    def loop_traces(self) -> dict:
        """Loop name -> the (tick, iterations, residual) of every tick it was solved at,
        for the loops that keep them (none by default)."""
        return {}

    @abc.abstractmethod
    def ticks(self, run, order: list[Component], n_end: int | None, observers,
              progress) -> Iterator[int]:
        """Step the run's components tick by tick, as a generator that yields each tick
        k once the outputs of t_k are published, before anything samples (``n_end``
        None: no end)."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class FixedStep(Coupling):
    """The fixed-step two-phase tick of the module's docstring, on the flags that
    :meth:`assign` set.

    Parameters
    ----------
    loops : {None, "fixed-point", "newton"}
        How an algebraic loop of components with feedthrough is solved at each tick
        (:mod:`cosim.core.loops`); None refuses one.
    loop_tol : float
        The loop's tolerance, relative (weighted RMS, default 1e-12).
    loop_max_iter : int
        Iterations before a loop is said not to converge.
    record_loops : bool
        Keep each loop's iterations and residual at every tick (``result.loops``).
    native : bool
        Step the stretches where only components with a step in C are due in C
        (:mod:`cosim.core.native`, the same bits); False: every tick in Python.
    """

    def __init__(self, loops: str | None = None, loop_tol: float = 1e-12,
                 loop_max_iter: int = 100, record_loops: bool = False, *,
                 native: bool = True):
        from cosim.core.loops import LOOP_METHODS
        if loops is not None and loops not in LOOP_METHODS:
            raise ConfigurationError("master", f"loops={loops!r}", variable="loops",
                                     expected="None, " + " or ".join(map(repr, LOOP_METHODS)))
        if not (isinstance(loop_tol, (int, float)) and 0 < loop_tol < 1):
            raise ConfigurationError("master", f"loop_tol={loop_tol!r}", variable="loop_tol",
                                     expected="a relative tolerance in (0, 1)")
        if int(loop_max_iter) != loop_max_iter or loop_max_iter < 1:
            raise ConfigurationError("master", f"loop_max_iter={loop_max_iter!r}",
                                     variable="loop_max_iter", expected="a positive integer")
        self.loops, self.loop_tol = loops, float(loop_tol)
        self.loop_max_iter, self.record_loops = int(loop_max_iter), bool(record_loops)
        self.native = bool(native)
        self._loops: list = []

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(loops={self.loops!r})" if self.loops
                else f"{type(self).__name__}()")

    def order(self, components, connections) -> list[Component]:
        self._loops = []
        order, loop = feedthrough_order(components, connections)
        if loop is not None and self.loops is not None:
            from cosim.core.loops import plan
            order, self._loops = plan(components, connections, self.loops, self.loop_tol,
                                      self.loop_max_iter, self.record_loops)
            return order
        if loop is not None:
            links = sorted(f"{c.src.name}.{c.src.outputs[c.src_port]} -> "
                           f"{c.dst.name}.{c.dst.inputs[c.dst_port]}"
                           for c in connections if c.delay == 0
                           and c.src.name in loop and c.dst.name in loop)
            raise ConfigurationError(loop[0], "algebraic loop through feedthrough "
                                     "components " + ", ".join(loop) + ": "
                                     + ", ".join(links),
                                     expected="a delay or a component without "
                                     "feedthrough in every loop, loops='fixed-point' or "
                                     "'newton' (--loops), or the jacobi coupling")
        return order

    def loop_report(self) -> list[dict]:
        """What the last run's loops did (:meth:`cosim.core.loops.Loop.report`)."""
        return [{"loop": lp.name, **lp.report()} for lp in self._loops]

    def loop_traces(self) -> dict:
        return {lp.name: lp.trace for lp in self._loops if lp.record}

    @staticmethod
    def wiring(run, comps):
        """The connections per component, looked up once: into it (the plain ones, no
        delay and no modifier, as index triples copied without a call, and the others,
        which go through ``Connection.value_at``), all of them into it, and the delayed
        ones it publishes to."""
        conns_in = {c.name: [] for c in comps}
        conns_out = {c.name: [] for c in comps}
        for conn in run.connections:
            conns_in[conn.dst.name].append(conn)
            if conn.delay:
                conns_out[conn.src.name].append(conn)
        plain = {c.name: [(conn.dst_port, conn.src.name, conn.src_port)
                          for conn in conns_in[c.name]
                          if conn.plain] for c in comps}
        other = {c.name: [conn for conn in conns_in[c.name] if not conn.plain]
                 for c in comps}
        return conns_in, conns_out, plain, other

    def start(self, run, comps, conns_in, observers, n_end) -> None:
        """The start outputs and inputs read, settled (:meth:`initialise`), given to
        the connections; the observers started."""
        out, inb = run.output_values, run.input_values
        out.clear()
        inb.clear()
        for c in comps:
            out[c.name] = list(c.get_outputs())
            inb[c.name] = list(c.w if c.w is not None else [0.0] * len(c.inputs))
        self.initialise(run, conns_in)
        for conn in run.connections:
            conn.start(out[conn.src.name][conn.src_port])
            if not conn.src.feedthrough:
                conn.publish(0, out[conn.src.name][conn.src_port])
        for ob in observers:
            ob.start(run, n_end)

    @staticmethod
    def deliverer(run):
        """``deliver(component, buf, plain, other, k)``: a component's inputs at tick
        ``k`` into ``buf`` (the plain connections copied, the others through
        ``Connection.value_at``) and set; a refusal named with its time."""
        out = run.output_values

        def deliver(c, buf, plain_c, other_c, k):
            for dp, sn, sp in plain_c:
                buf[dp] = out[sn][sp]
            for conn in other_c:
                buf[conn.dst_port] = conn.value_at(k, out[conn.src.name][conn.src_port])
            try:
                c.set_inputs(buf)
            except CosimError:
                raise
            except Exception as exc:  # an FMU that refused its inputs, named
                raise inputs_refused(c, exc, run.t0 + k * run.h) from exc
        return deliver

    @staticmethod
    def stepper(run, stop: list):
        """``step(component, k, n, publish) -> outputs``: one step of a component from
        tick ``k`` over ``n`` ticks, its failure named, a non-finite output refused, its
        outputs published to the delayed connections ``publish``; a component that ends
        the run moves ``stop[0]`` to the tick it reached."""
        isfinite = math.isfinite
        h, t0 = run.h, run.t0

        def step(c, k, n, publish):
            try:
                c.do_step(k, n)
            except RunEnded as exc:
                # the component ended the run: its outputs stand for its end; the run
                # stops at the last tick it reached (the step's end where it got there)
                if run.ended is None:
                    run.ended = exc
                t = (exc.time if exc.time is not None else t0 + k * h) - t0
                at = round(t / h)
                stop[0] = min(stop[0], max(k, at if abs(at - t / h) < 1e-9 else int(t / h)))
            except CosimError:
                raise
            except Exception as exc:  # a component's own failure becomes data with a name
                raise SimulationError(c.name, f"step failed: {exc}",
                                      time=t0 + k * h) from exc
            y = c.get_outputs()
            # a sum is finite when every term is (a NaN or an inf makes it NaN or inf):
            # the element-wise search only for a sum that is not (or that overflowed)
            total = sum(y)
            if total - total != 0.0 and not all(map(isfinite, y)):
                i = next(i for i, v in enumerate(y) if not isfinite(v))
                valid = k if c.feedthrough else k + n
                raise SimulationError(c.name, "output is not finite",
                                      variable=c.outputs[i], time=t0 + valid * h,
                                      expected="a finite value")
            if publish:
                valid = k if c.feedthrough else k + n
                for conn in publish:
                    conn.publish(valid, y[conn.src_port])
            return list(y)
        return step

    def ticks(self, run, order, n_end, observers, progress):
        comps = list(run.components.values())
        plants = [c for c in comps if not c.feedthrough]
        conns_in, conns_out, plain, other = self.wiring(run, comps)
        self.start(run, comps, conns_in, observers, n_end)
        out, inb = run.output_values, run.input_values
        deliver = self.deliverer(run)

        stop = [n_end if n_end is not None else math.inf]
        step = self.stepper(run, stop)

        # per component, what its tick needs, looked up once: period, input buffer,
        # connections in and the delayed connections it publishes to (and, for a
        # sampled component, its timing: cosim.core.timing)
        def sched(cs):
            return [(c, run.period[c.name], c.name, inb[c.name], plain[c.name],
                     other[c.name], conns_out[c.name]) for c in cs]

        pl_sched = sched(plants)
        ft_sched, pl_sched_own, implicit, strong = self._groups(
            run, [e + (run.timing.get(e[2]),) for e in sched(order)], pl_sched)
        timed = [(name, run.timing[name], conns_out[name]) for _, _, name, *_ in ft_sched
                 if name in run.timing]
        # A plant's step from t_k computes its outputs at t_{k+p}: they are held back
        # and published at tick k + p, so a zero-delay reader never sees them early.
        pending: dict[str, list] = {}
        native = self._native(run, ft_sched, pl_sched_own, observers, conns_out, step,
                              deliver, stop, pending) \
            if not (implicit or strong or timed) else None
        k = 0
        while True:
            if native is not None and k >= native.next_at:  # ticks without Python, in C
                k = native.advance(k, progress, n_end)
            if pending:
                for c, p, name, _, _, _, _ in pl_sched:
                    if k % p == 0 and name in pending:
                        out[name] = pending.pop(name)
            for name, ts, pub in timed:  # a late sample's outputs arrive
                for y in ts.publications(k):
                    out[name] = y
                    for conn in pub:
                        conn.publish(k, y[conn.src_port])
            yield k
            for c, p, name, buf, pl, ot, pub, ts in ft_sched:
                if ts is None:
                    if k % p == 0:
                        deliver(c, buf, pl, ot, k)
                        out[name] = step(c, k, p, pub)
                elif ts.is_loop:  # an algebraic loop, entered at its first member
                    ts.tick(k, deliver, step, out)
                elif ts.due(k):  # a sample of a component with timing
                    deliver(c, buf, pl, ot, k)
                    y = step(c, k, ts.step_length(k), None)
                    if ts.taken(k, y) is None:  # no latency: within the tick
                        out[name] = y
                        for conn in pub:
                            conn.publish(k, y[conn.src_port])
            if implicit and k < stop[0]:  # the implicit coupling's loops, stepped
                for lp, p, entries in implicit:
                    if k % p == 0:
                        lp.tick(k, p, deliver, step, out, entries, pending)
            for c, p, name, buf, pl, ot, pub in pl_sched:
                if k % p == 0:
                    deliver(c, buf, pl, ot, k)
            for ob in observers:
                ob.observe(k)
            if k >= stop[0]:
                break
            for c, p, name, buf, pl, ot, pub in pl_sched_own:
                if k % p == 0:
                    pending[name] = step(c, k, p, pub)
            if strong:  # the continuous components, integrated as one ODE
                for grp, p, entries in strong:
                    if k % p == 0:
                        grp.tick(run, k, p, entries, pending)
            k += 1
            run.tick = k
            if progress is not None and k % 100 == 0:
                progress(k, n_end)

    def _native(self, run, ft_sched, pl_sched, observers, conns_out, step, deliver, stop,
                pending):
        """The native loop of this run (:class:`cosim.core.native.NativeLoop`), or None."""
        if not self.native:
            return None
        from cosim.core.native import NativeLoop
        return NativeLoop.plan(run, ft_sched, pl_sched, observers, conns_out, step,
                               deliver, stop, pending)

    def _groups(self, run, ft_sched, pl_sched):
        """``(ft_sched, pl_sched, implicit, strong)``: the schedules with each algebraic
        loop as one entry (:func:`cosim.core.loops.with_loops`), without the members of
        the implicit coupling's loops and the strong coupling's group, which step
        together, and those as ``(loop or group, period, member entries)``."""
        if self._loops:
            from cosim.core.loops import with_loops
            ft_sched = with_loops(self._loops, ft_sched)
        implicit = self._implicit_schedule(run, ft_sched, pl_sched)
        strong = self._strong_schedule(run, pl_sched)
        if not (implicit or strong):
            return ft_sched, pl_sched, implicit, strong
        inside = {c.name for lp, _, _ in implicit + strong for c in lp.members}
        return ([e for e in ft_sched if e[2] not in inside],
                [e for e in pl_sched if e[2] not in inside], implicit, strong)

    def _implicit_schedule(self, run, ft_sched, pl_sched) -> list:
        """The implicit coupling's loops with their period and their members' schedule
        entries (none for the other couplings)."""
        return []

    def _strong_schedule(self, run, pl_sched) -> list:
        """The strong coupling's group with its period and its members' schedule
        entries (none for the other couplings)."""
        return []

class Feedthrough(FixedStep):
    """The master's own coupling: the components with feedthrough are evaluated at t_k
    in the order of their connections, so a reference reaches the plant's step from
    t_k (docs/semantics.md, "Couplings")."""

    name = "feedthrough"

    def assign(self, components, connections, periods=None) -> None:
        """Keep the declared flags, except where they close an algebraic loop: a
        component of the loop whose outputs in the loop do not depend on its inputs
        (:meth:`breaks_loop`: a plant FMU whose force output depends on the acceleration
        it is given at the instant, its position output not) is stepped as one without
        feedthrough, which the loop then goes through. A loop that no such component
        breaks is refused by :meth:`order` (docs/semantics.md, "FMUs")."""
        while True:
            _, loop = feedthrough_order(components, connections)
            breaker = None if loop is None else next(
                (c for c in components if c.feedthrough and c.name in loop
                 and self.breaks_loop(c, loop, connections)), None)
            if breaker is None:
                return
            breaker.feedthrough = False

    @staticmethod
    def breaks_loop(c, loop, connections) -> bool:
        """Whether ``c``'s outputs in ``loop`` do not depend on its inputs: it names
        its ``feedthrough_outputs`` (an FMU, by its ModelStructure), some outputs are
        not among them, and none of those that are feeds a component of the loop."""
        if not partly_feedthrough(c):
            return False
        fo = c.feedthrough_outputs
        return not any(conn.src is c and conn.delay == 0 and conn.dst.name in loop
                       and c.outputs[conn.src_port] in fo for conn in connections)


class Implicit(Feedthrough):
    """The implicit coupling (:mod:`cosim.core.implicit`): as ``feedthrough``, except that
    a loop through a component without feedthrough is stepped together, each step
    iterated with state rollback until the inputs held over it equal the coupled outputs
    at its end (Newton's method unless ``loops="fixed-point"``). A member with
    feedthrough that can save its state (an FMU) is stepped as one without; one that
    cannot (a function block) is evaluated at the step's end. Components outside a loop
    that read a member see its value of the tick before."""

    name = "implicit"

    def __init__(self, loops: str | None = None, loop_tol: float = 1e-12,
                 loop_max_iter: int = 100, record_loops: bool = False):
        super().__init__(loops, loop_tol, loop_max_iter, record_loops)
        self._implicit: list = []
        self._periods: dict = {}

    def assign(self, components, connections, periods=None) -> None:
        super().assign(components, connections)
        from cosim.core.implicit import loop_members
        self._periods = dict(periods or {})
        for members in loop_members(components, connections, self._periods):
            for c in members:
                if c.feedthrough and overrides(c, "save_state") and \
                        getattr(c, "can_save_state", True):
                    c.feedthrough = False  # stepped in the loop, outputs at the step's end

    def order(self, components, connections) -> list[Component]:
        from cosim.core.implicit import implicit_loops
        self._implicit = implicit_loops(components, connections, self._periods,
                                        self.loops or "newton", self.loop_tol,
                                        self.loop_max_iter)
        return super().order(components, connections)

    def loop_report(self) -> list[dict]:
        return super().loop_report() + [{"loop": lp.name, "implicit": True, **lp.report()}
                                        for lp in self._implicit]

    def _implicit_schedule(self, run, ft_sched, pl_sched) -> list:
        from cosim.core.implicit import schedule
        return schedule(self._implicit, run, ft_sched, pl_sched)


class Strong(Feedthrough):
    """The strong coupling (:mod:`cosim.core.strong`): as ``feedthrough``, except that
    the continuous components (Model Exchange FMUs in this process, the analytic
    plants) are integrated
    together as one ODE by one integrator, the algebraic loops among them solved at
    every evaluation of the right-hand side and their events handled together; the
    discrete components are sampled on the tick grid as ever."""

    name = "strong"

    def __init__(self, loops: str | None = None, loop_tol: float = 1e-12,
                 loop_max_iter: int = 100, record_loops: bool = False):
        super().__init__(loops, loop_tol, loop_max_iter, record_loops)
        self._group = None

    @staticmethod
    def continuous(components) -> list:
        """The continuous components: those with the ODE hooks, and every Model
        Exchange FMU (one in a child process is refused by the group, naming the hook
        it lacks)."""
        from cosim.core.strong import ODE_HOOKS
        return [c for c in components if all(hasattr(c, h) for h in ODE_HOOKS)
                or getattr(c, "kind", None) == "ModelExchange"]

    def assign(self, components, connections, periods=None) -> None:
        super().assign(components, connections)
        for c in self.continuous(components):
            c.feedthrough = False  # a part of the group's state: outputs at the step's end

    def order(self, components, connections) -> list[Component]:
        from cosim.core.strong import StrongGroup
        members = self.continuous(components)
        self._group = StrongGroup(members, connections, tol=self.loop_tol) if members \
            else None
        return super().order(components, connections)

    def loop_report(self) -> list[dict]:
        return super().loop_report() + ([self._group.report()] if self._group else [])

    def initialise(self, run, conns_in) -> None:
        """The group's start outputs consistent among its members (its loops solved)."""
        if self._group is not None:
            for c, y in zip(self._group.members, self._group.start_outputs(run.t0)):
                run.output_values[c.name] = list(y)

    def _strong_schedule(self, run, pl_sched) -> list:
        if self._group is None:
            return []
        mine = {e[2]: e[:7] for e in pl_sched if e[2] in
                {c.name for c in self._group.members}}
        periods = {e[1] for e in mine.values()}
        if len(periods) > 1:
            raise ConfigurationError(self._group.members[0].name, f"the strong "
                                     f"{self._group.name} has members of different periods",
                                     variable="coupling", expected="continuous components "
                                     "stepped at one period")
        return [(self._group, periods.pop(), mine)]

class Jacobi(FixedStep):
    """libcosim's fixed-step algorithm: every component is stepped as one without
    feedthrough (from t_k on the values its inputs had at t_k, its outputs belonging
    to t_{k+period}), so a value passes one step later per component it goes through;
    before the first step the start values are propagated along the connections, once
    per component, as libcosim does in its initialisation."""

    name = "jacobi"

    def clock(self, h: float, t0: float):
        """libcosim's time arithmetic, in integer nanoseconds: an FMU gets the time and
        step size libcosim would pass it, so a system runs here to libcosim's bits."""
        return NanosecondClock(h, t0)

    def assign(self, components, connections, periods=None) -> None:
        """Every component stepped as one without feedthrough (an FMU then reads its
        outputs after its step)."""
        for c in components:
            c.feedthrough = False

    def initialise(self, run, conns_in) -> None:
        """As many rounds as components that settle, each setting every input from the
        outputs of the round before and reading the outputs again (``settle()``), so a
        chain of feedthrough components starts from its sources' values."""
        comps = list(run.components.values())
        out, inb = run.output_values, run.input_values
        settling = [c for c in comps if overrides(c, "settle")]
        for _ in range(len(settling)):
            now = {c.name: list(out[c.name]) for c in comps}
            for c in settling:
                buf = inb[c.name]
                for conn in conns_in[c.name]:
                    buf[conn.dst_port] = apply_chain(conn.modifiers,
                                                     now[conn.src.name][conn.src_port])
                c.set_inputs(buf)
                try:
                    c.settle()
                except CosimError:
                    raise
                except Exception as exc:
                    raise SimulationError(c.name, f"start values failed: {exc}",
                                          time=run.t0) from exc
                out[c.name] = list(c.get_outputs())


#: the couplings by name
COUPLINGS: dict[str, type[Coupling]] = {c.name: c for c in (Feedthrough, Jacobi, Implicit,
                                                               Strong)}


def coupling(value) -> Coupling:
    """A :class:`Coupling` from a name of :data:`COUPLINGS` or a coupling itself;
    anything else is refused with one line."""
    if isinstance(value, Coupling):
        return value
    if isinstance(value, str) and value in COUPLINGS:
        return COUPLINGS[value]()
    raise ConfigurationError("master", f"coupling {value!r} is unknown",
                             variable="coupling",
                             expected=" or ".join(f"'{c}'" for c in COUPLINGS)
                             + " or a Coupling")
