"""The native tick loop: the stretches of a run where no Python is due, stepped in C.

:class:`cosim.core.coupling.FixedStep` steps a tick in Python. Where the components
due over a stretch of ticks all have a step in C (:meth:`Component.native
<cosim.core.component.Component.native>`: the Co-Simulation FMUs, FMI 2.0 and 3.0, the
project's C blocks among them), their connections are copies or gains (SSP's
LinearTransformation) and the observers are recorders, ``native_loop.c`` (beside this
module, compiled on first use) steps the stretch: the same calls with the same doubles
in the same order as the Python loop, so the same bits. Python is entered at the ticks
where a Python component, a manipulation or another observer is due, at the end of the
run, and at every event of a call (a refused step, an FMU that ends the simulation, an
output that is not finite), which is then raised or carried on by the Python step's own
code (:meth:`FixedStep.stepper <cosim.core.coupling.FixedStep.stepper>`).

The C side (the tables as data, the loop in this process or in an isolated FMU's child,
the library) is :mod:`cosim.core.native_engine`. The Python loop stays the reference and
the fallback: without a C compiler, with
``COSIM_NATIVE=0`` in the environment or ``FixedStep(native=False)`` every tick is
Python's. A live run (a pacer) and a held run (``Master.stepping``) are Python's too;
FMUs in a child process run the loop there where they all share one
(:class:`~cosim.core.native_engine.RemoteEngine`).
"""


from __future__ import annotations


from cosim.core.cbuild import switched_on
from cosim.core.component import Remote
from cosim.core.errors import CosimError, inputs_refused
from cosim.core.native_engine import (EVENTS, Engine, RemoteEngine, _gains, library,
                                      tables)
from cosim.core.observers import Recorder
from cosim.core.ticks import NanosecondClock

__all__ = ["enabled", "library", "NativeLoop"]

#: the longest stretch between two entries into Python (a Ctrl-C waits for its end)
MAX_STRETCH = 1 << 16


def enabled() -> bool:
    """Whether the native loop may run (``COSIM_NATIVE=0`` refuses it)."""
    return switched_on("COSIM_NATIVE")


class _NoRemote(Exception):
    """The child cannot run the native loop over its FMUs."""


class NativeLoop:
    """The tables of one run for ``native_loop.c`` and the stretches it steps; built by
    :meth:`plan`, which says None where the run has nothing for it."""

    @classmethod
    def plan(cls, run, ft_sched, pl_sched, observers, conns_out, step, deliver, stop,
             pending):
        if not (enabled() and getattr(run, "native", False)):
            return None
        manips = run.manipulators_due
        if manips is None or not all(hasattr(m, "next_due") for m in manips):
            return None
        recs = [ob for ob in observers if type(ob) is Recorder]
        if len(recs) != len(observers) or len(recs) > 1:
            return None  # another observer sees every tick
        if any(e[-1] is not None for e in ft_sched):
            return None  # a timing or an algebraic loop
        comps = list(run.components.values())
        native = {}
        for c in comps:
            d = c.native()
            if d is None or conns_out[c.name] or not (
                    c.clock is None or type(c.clock) is NanosecondClock):
                continue
            if all(_gains(conn) is not None for conn in run.connections if conn.dst is c):
                native[c.name] = d
        python = [c for c in comps if c.name not in native]
        if not native or any(run.period[c.name] == 1 for c in python):
            return None
        if len({id(d.host) if isinstance(d, Remote) else None for d in native.values()}) > 1:
            return None  # in one process: the loop cannot call across processes
        if library() is None:
            return None
        try:
            loop = cls(run, ft_sched, pl_sched, native, python, recs[0] if recs else None,
                       manips, step, stop, pending)
        except _NoRemote:
            return None
        loop.deliver = deliver
        if recs:  # the run's recorder sees its rows through the loop's (the same values)
            observers[observers.index(recs[0])] = _Recording(loop, recs[0])
        return loop

    def __init__(self, run, ft_sched, pl_sched, native, python, rec, manips, step, stop,
                 pending):
        self.run, self.rec, self.manips, self.step, self.stop = run, rec, manips, step, stop
        self.pending = pending
        comps = list(run.components.values())
        self.index = {c.name: i for i, c in enumerate(comps)}
        # Python is due at its plants' ticks; its components with feedthrough are
        # entered from C at their place in the tick
        self.python_periods = sorted({run.period[c.name] for c in python
                                      if not c.feedthrough})
        self.plan = plan = tables(run, ft_sched, pl_sched, native, rec)
        self.offset = {c["name"]: (c["out"], c["in"], c["y"]) for c in plan["comps"]}
        self.comps = [c for c in comps if c.name in native]
        self.pl_names = [comps[i].name for i in plan["pl"]]
        self.entries = {e[2]: e for e in list(ft_sched) + list(pl_sched)}
        # per component Python steps from C: its schedule entry and the native sources
        # of its inputs (name, offset of their outputs, count)
        self.python_entries = {self.index[e[2]]: e for e in ft_sched if e[2] not in native}
        self.sources = {i: sorted({(conn.src.name, self.offset[conn.src.name][0],
                                    len(conn.src.outputs))
                                   for conn in run.connections
                                   if conn.dst is e[0] and conn.src.name in native})
                        for i, e in self.python_entries.items()}
        remote = [d for d in native.values() if isinstance(d, Remote)]
        if remote:
            self.engine = RemoteEngine(plan, remote[0].host,
                                       {self.index[n]: d.slot for n, d in native.items()},
                                       {self.index[n]: run.components[n] for n in native})
            if not self.engine.ok:
                raise _NoRemote
        else:
            self.engine = Engine(plan, {self.index[n]: d for n, d in native.items()})
        self.v = self.engine.v

    # --- a stretch -------------------------------------------------------------------
    #: the first tick the loop looks for a stretch at again
    next_at = 0

    def advance(self, k: int, progress, n_end) -> int:
        """From tick ``k`` the ticks up to the next one Python is due at stepped in C
        (none where it is due at ``k``); returns that tick (``progress`` told)."""
        end = self.until(k)
        if end > k:
            k = self.run.tick = self.stretch(k, end)
            if progress is not None:
                progress(k, n_end)
        self.next_at = k + 1
        return k

    def until(self, k: int) -> int:
        """The first tick from ``k`` at which Python is due (``k`` itself if it is)."""
        end = min(self.stop[0], k + MAX_STRETCH)
        for p in self.python_periods:
            end = min(end, -(-k // p) * p)
        for m in self.manips:
            end = min(end, m.next_due(k))
        return int(end)

    def stretch(self, k: int, end: int) -> int:
        """Ticks ``k`` to ``end - 1`` stepped in C; returns the tick reached (``end``, or
        less where a component ended the run)."""
        run, engine = self.run, self.engine
        out, inb = run.output_values, run.input_values
        self._load(out, inb)
        phase, start = 0, k
        try:  # the ticks stepped here, counted once, up to the tick the run reached
            while True:
                try:
                    ev = engine.run(k, end, phase)
                except BaseException:  # a child that died or hung: the tick it was in
                    run.tick = max(k, int(engine.watch[0]))
                    raise
                if ev.code == 0:
                    break
                k, phase = ev.tick, ev.phase
                if EVENTS[ev.code] == "rows":
                    self._take_rows()
                    continue
                run.tick = k
                if ev.code == 8:  # a component Python steps, at its place in the tick
                    self._python(k, ev.comp)
                else:
                    self._unload(out, inb)
                    self._event(k)  # raises, or a component ended the run: it goes on
                    self._load(out, inb)
                end = min(end, self.stop[0])
                phase += 1
            self._unload(out, inb)
            run.tick = end
            return end
        finally:
            run.native_ticks += run.tick - start

    def _python(self, k: int, i: int) -> None:
        """Component ``i`` (Python's, with feedthrough) delivered and stepped at tick
        ``k`` as the Python loop does it, the native outputs it reads brought to Python
        before and its outputs and inputs to C after."""
        v, out = self.v, self.run.output_values
        c, p, name, buf, pl, ot, pub, _ = self.python_entries[i]
        for src, o, n in self.sources[i]:
            out[src] = v[o:o + n]
        self.deliver(c, buf, pl, ot, k)
        out[name] = y = self.step(c, k, p, pub)
        o_out, o_in, _ = self.offset[name]
        v[o_out:o_out + len(y)] = y
        v[o_in:o_in + len(buf)] = buf

    def _event(self, k: int) -> None:
        """The engine's event at tick ``k``, raised or carried on by the Python
        step (:meth:`FixedStep.stepper`), the component's own error where it has one."""
        ev, run = self.engine.ev, self.run
        what = EVENTS[ev.code]
        c = list(run.components.values())[ev.comp]
        p = run.period[c.name]
        if getattr(self.engine, "remote", False):  # the child's step said what it was
            return self._replay(k, c, p, lambda tick, n: c.native_replay(
                self.engine.outcome))
        if what in ("set", "convert"):
            try:  # a value its type does not hold: the component's own conversion says so
                if what == "convert":
                    c.set_inputs(run.input_values[c.name])
                c.native_failed("set", self.engine.functions[ev.port], ev.status, k, p)
            except CosimError:
                raise
            except Exception as exc:  # as the Python loop's delivery names it
                raise inputs_refused(c, exc, run.t0 + k * run.h) from exc
        o_y = self.offset[c.name][2]
        y = self.v[o_y:o_y + len(c.outputs)]

        def replay(tick, n):  # the call's outcome, for the Python step to go on from
            if what == "nonfinite":
                c.native_outputs(y)
            else:
                c.native_failed(what, self.engine.functions[ev.port] if what == "get"
                                else "", ev.status, tick, n)
        self._replay(k, c, p, replay)

    def _replay(self, k: int, c, p: int, replay) -> None:
        """Component ``c``'s step at tick ``k`` as :meth:`FixedStep.stepper` makes it,
        its call's outcome given by ``replay`` (raised or carried on)."""
        run = self.run
        c.do_step = replay
        try:
            y = self.step(c, k, p, self.entries[c.name][6])
        finally:
            del c.do_step
        if c.feedthrough:
            run.output_values[c.name] = y
        else:
            self.pending[c.name] = y

    def _load(self, out, inb) -> None:
        v, pending = self.v, self.pending
        for name, (o_out, o_in, o_y) in self.offset.items():
            y = out[name]
            v[o_out:o_out + len(y)] = y
            w = inb[name]
            v[o_in:o_in + len(w)] = w
        for name in self.pl_names:
            y = pending.pop(name, None)
            self.engine.set_pending(self.index[name], y is not None)
            if y is not None:
                o_y = self.offset[name][2]
                v[o_y:o_y + len(y)] = y

    def _unload(self, out, inb) -> None:
        v, pending = self.v, self.pending
        for c in self.comps:
            o_out, o_in, o_y = self.offset[c.name]
            no = len(c.outputs)
            out[c.name] = v[o_out:o_out + no]
            inb[c.name][:] = v[o_in:o_in + len(c.inputs)]
            y = v[o_y:o_y + no]
            c.native_outputs(y)
            if self.engine.pending(self.index[c.name]):
                pending[c.name] = list(y)

    def _take_rows(self) -> None:
        if self.rec is not None:
            rows = self.engine.take_rows()
            if rows is not None:
                self.rec.add_rows(*rows)


class _Recording:
    """The recorder of a run with a native loop, in the run's observers: the rows of
    the ticks Python steps are written where C writes its own, in tick order, and the
    recorder takes them a block at a time (:meth:`Recorder.add_rows`), at the latest in
    :meth:`finish`."""

    def __init__(self, loop: NativeLoop, rec: Recorder):
        self.loop, self.rec = loop, rec
        self.decimation = rec.decimation
        self.getters = [(loop.run.output_values if kind == "out" else loop.run.input_values,
                         name, i) for kind, name, i in rec.columns(loop.run)]

    def start(self, run, n_end) -> None:  # the recorder was started before the loop
        pass

    def observe(self, tick: int) -> None:
        if tick % self.decimation:
            return
        loop = self.loop
        e = loop.engine
        if e.L.nrows == e.L.max_rows:
            loop._take_rows()
        n = e.L.nrows
        if self.getters:
            e.rows[n, :e.L.ncols] = [table[name][i] for table, name, i in self.getters]
        e.row_ticks[n] = tick
        e.L.nrows = n + 1

    def finish(self, tick: int) -> None:
        self.loop._take_rows()
        self.rec.finish(tick)
