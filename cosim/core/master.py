"""The fixed-step multi-rate co-simulation master.

Time is an integer tick count; t = t0 + tick * h with the base step h (1 ms by default)
and the run's start time t0 (0 by default).
Every component has a period of a whole number of ticks and is stepped at the ticks
that are multiples of it. The order inside one tick k (see docs/semantics.md):

1. components with feedthrough (references, sensors, controllers, servos), in the
   topological order of their zero-delay connections, sample their inputs as they are
   at t_k and compute outputs that hold from t_k until their next sample;
2. plants (no feedthrough) take their inputs as they are at t_k;
3. observers read every signal at t_k;
4. plants step from t_k to t_k + period; their outputs then belong to t_{k+period}.

A connection with delay D delivers at tick k the value its source held at tick k - D.
So a controller sampled at t_k sees the plant state at t_k, and its output reaches the
plant's step that starts at t_k + D.

That is the ``"feedthrough"`` coupling, the master's own. The ``"jacobi"`` coupling is
libcosim's fixed-step algorithm: every component is stepped as one without feedthrough
(from t_k on the values its inputs had at t_k, its outputs belonging to t_{k+period}),
so a value passes one step later per component it goes through; before the first step
the components' start values are propagated along the connections, once per component,
as libcosim does in its initialisation.
"""

from __future__ import annotations

import importlib
import math
import time as _time
import numpy as np

from cosim.core.component import Component, partly_feedthrough
from cosim.core.connection import Connection, apply_chain
from cosim.core.errors import (ConfigurationError, CosimError, Interrupted, RunEnded,
                               SimulationError)
from cosim.core.manipulation import Schedule
from cosim.core.observers import Recorder
from cosim.core.result import Result

__all__ = ["Master", "to_ticks", "run_ticks", "COUPLINGS"]

#: the couplings a master steps by (see the module's docstring and docs/semantics.md)
COUPLINGS = ("feedthrough", "jacobi")


def to_ticks(component: str, variable: str, seconds: float, h: float, *,
             allow_zero: bool) -> int:
    """Convert seconds to a whole number of ticks or refuse with one line."""
    try:
        seconds = float(seconds)
    except (TypeError, ValueError):
        raise ConfigurationError(component, f"{variable} {seconds!r} is not a number",
                                 variable=variable, expected="seconds") from None
    lowest = 0 if allow_zero else 1
    what = "a non-negative" if allow_zero else "a positive"
    if not math.isfinite(seconds) or seconds < 0 or (seconds == 0 and not allow_zero):
        raise ConfigurationError(component, f"{variable} {seconds:g} s is refused",
                                 variable=variable,
                                 expected=f"{what} integer multiple of the base step {h:g} s")
    ticks = seconds / h
    n = round(ticks)
    if n < lowest or abs(n - ticks) > 1e-9 * max(1.0, ticks):
        raise ConfigurationError(component,
                                 f"{variable} {seconds:g} s is not a multiple of the base step",
                                 variable=variable,
                                 expected=f"{what} integer multiple of {h:g} s")
    return n


def run_ticks(stop_time: float, start_time: float, h: float, *,
              allow_zero: bool = True) -> tuple[float, int]:
    """(t0, ticks) of a run from ``start_time`` to ``stop_time``, or refuse with one
    line: a start time that is not a non-negative number, a stop time (from 0) or a
    run length (from another start) that is not a multiple of ``h``."""
    try:
        t0 = float(start_time)
    except (TypeError, ValueError):
        t0 = math.nan
    if not (math.isfinite(t0) and t0 >= 0):
        raise ConfigurationError("master", f"start time {start_time!r} is refused",
                                 variable="start_time", expected="a non-negative time in s")
    if t0 == 0.0:
        return t0, to_ticks("master", "stop time", stop_time, h, allow_zero=allow_zero)
    try:  # the ticks count the run's length from its start
        length = float(stop_time) - t0
    except (TypeError, ValueError):
        length = stop_time  # refused by to_ticks as not a number
    return t0, to_ticks("master", "run length", length, h, allow_zero=allow_zero)


class Master:
    """Steps components on the tick grid, moves values along connections, calls observers.

    Parameters
    ----------
    h : float
        Base step in seconds (default 1 ms). Every period, delay and stop time must be
        a whole multiple of it.
    seed : int
        Seeds every noise modifier (one child of ``numpy.random.SeedSequence(seed)``
        per modifier, in the order the connections were made): the same system and
        seed give the same bits, run after run.
    coupling : {"feedthrough", "jacobi"}
        How values pass between components inside a tick: ``"feedthrough"`` (default)
        evaluates the components with feedthrough at t_k in the order of their
        connections, so a reference reaches the plant's step from t_k; ``"jacobi"`` is
        libcosim's fixed-step algorithm, every component stepping on the values of
        t_k (docs/semantics.md, "Couplings").

    Raises
    ------
    ConfigurationError
        for a base step that is not a positive number, or an unknown coupling.

    Examples
    --------
    >>> from cosim.core.master import Master
    >>> from cosim.blocks.sources import FunctionBlock
    >>> m = Master(h=0.001)
    >>> src = m.add(FunctionBlock("ramp", lambda t, u: {"y": 2.0 * t}, [], ["y"]))
    >>> r = m.run(0.01)
    >>> float(r["ramp.y"][-1])
    0.02
    """

    def __init__(self, h: float = 1e-3, seed: int = 0, coupling: str = "feedthrough"):
        if not (isinstance(h, (int, float)) and h > 0 and math.isfinite(h)):
            raise ConfigurationError("master", f"base step {h!r}", variable="h",
                                     expected="a positive number of seconds")
        self.coupling = coupling
        self.h = float(h)
        self.t0 = 0.0  # the start time of the run (s), set by run()
        self.seed = int(seed)
        self.components: dict[str, Component] = {}
        self.period: dict[str, int] = {}
        self.connections: list[Connection] = []
        self.observers: list = []
        self.manipulators: list = []
        self.applied: list = []
        self.pacer = None
        self._out: dict[str, list] = {}
        self._in: dict[str, list] = {}

    @property
    def coupling(self) -> str:
        """``"feedthrough"`` or ``"jacobi"`` (see the class's parameters); settable
        between runs."""
        return self._coupling

    @coupling.setter
    def coupling(self, value: str) -> None:
        if value not in COUPLINGS:
            raise ConfigurationError("master", f"coupling {value!r} is unknown",
                                     variable="coupling",
                                     expected=" or ".join(f"'{c}'" for c in COUPLINGS))
        self._coupling = value

    # --- building -------------------------------------------------------------------
    def add(self, component: Component, period: float | None = None) -> Component:
        """Add ``component``, stepped every ``period`` seconds (default: the base step).

        Parameters
        ----------
        component : Component
            Anything with the component protocol (``cosim.core.component``).
        period : float, optional
            Sample period in seconds, a whole multiple of ``h``.

        Returns
        -------
        Component
            ``component`` itself, for chaining.

        Raises
        ------
        ConfigurationError
            for a duplicate name or a period that is not a positive multiple of ``h``.
        """
        name = component.name
        if name in self.components:
            raise ConfigurationError(name, "a component of this name exists already",
                                     expected="unique component names")
        ticks = 1 if period is None else to_ticks(name, "period", period, self.h,
                                                  allow_zero=False)
        self.components[name] = component
        self.period[name] = ticks
        return component

    def _resolve(self, signal: str, side: str):
        comp_name, _, port = signal.partition(".")
        if comp_name not in self.components or not port:
            raise ConfigurationError(comp_name or signal, f"unknown signal '{signal}'",
                                     variable=signal,
                                     expected="COMPONENT.PORT with a component among: "
                                     + ", ".join(self.components))
        comp = self.components[comp_name]
        idx = comp.output_index(port) if side == "out" else comp.input_index(port)
        return comp, idx

    def connect(self, src: str, dst: str, delay: float = 0.0, modifiers=()) -> Connection:
        """Connect output ``src`` ("comp.port") to input ``dst``.

        Parameters
        ----------
        src, dst : str
            "component.port" of an output and of an input.
        delay : float
            Seconds, a whole multiple of ``h``: a value produced at t arrives at t + delay.
        modifiers : sequence of Modifier
            Applied in order when ``dst`` samples (noise, quantisation, saturation).

        Returns
        -------
        Connection

        Raises
        ------
        ConfigurationError
            for an unknown component or port, an input connected twice, or a delay that
            is not a non-negative multiple of ``h``.
        """
        s, si = self._resolve(src, "out")
        d, di = self._resolve(dst, "in")
        for c in self.connections:
            if c.dst is d and c.dst_port == di:
                raise ConfigurationError(d.name, "input is connected twice", variable=dst,
                                         expected="one connection per input")
        ticks = to_ticks(d.name, f"delay of {dst}", delay, self.h, allow_zero=True)
        conn = Connection(s, si, d, di, ticks, list(modifiers))
        self.connections.append(conn)
        return conn

    def to_ssp(self, path, stop_time: float | None = None, start_time: float = 0.0) -> str:
        """Write this system as an SSP archive (every component an FMU); see
        :func:`cosim.ssp.to_ssp`, which this calls. Returns the path."""
        # the SSP layer sits above the core; the method is its entry point on the master
        writer = importlib.import_module("cosim.ssp.writer")
        return writer.to_ssp(self, path, stop_time=stop_time, start_time=start_time)

    def observe(self, observer) -> None:
        """Add an observer (``start(master, n_end)``, ``observe(tick)``, ``finish(tick)``)."""
        self.observers.append(observer)

    def manipulate(self, manipulator) -> None:
        """Add a manipulator: ``due(tick)`` returns the ``(input, value)`` pairs to apply
        at the start of that tick (see ``manipulations`` of :meth:`run`)."""
        self.manipulators.append(manipulator)

    def _manipulate(self, tick: int, target: str, value) -> None:
        comp_name, _, name = target.partition(".")
        comp = self.components.get(comp_name)
        setter = getattr(comp, "set_parameter", None)
        if setter is None:
            raise ConfigurationError(comp_name or target, f"cannot manipulate '{target}'",
                                     variable=target, time=self.t0 + tick * self.h,
                                     expected="COMPONENT.NAME of a component with "
                                     "set_parameter (a reference, an FMU)")
        setter(name, value)

    # --- read access for observers ---------------------------------------------------
    @property
    def output_values(self) -> dict[str, list]:
        """Component name -> its outputs as published at the current tick (read only)."""
        return self._out

    @property
    def input_values(self) -> dict[str, list]:
        """Component name -> its inputs as last delivered (read only)."""
        return self._in

    # --- running ---------------------------------------------------------------------
    def _ft_order(self):
        """(order, None): the feedthrough components in the order their zero-delay
        connections need; (None, names): the components left in an algebraic loop."""
        ft = [c for c in self.components.values() if c.feedthrough]
        deps = {c.name: set() for c in ft}
        for conn in self.connections:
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

    def _order(self) -> list[Component]:
        order, loop = self._ft_order()
        if loop is not None:
            links = sorted(f"{c.src.name}.{c.src.outputs[c.src_port]} -> "
                           f"{c.dst.name}.{c.dst.inputs[c.dst_port]}"
                           for c in self.connections if c.delay == 0
                           and c.src.name in loop and c.dst.name in loop)
            raise ConfigurationError(loop[0], "algebraic loop through feedthrough "
                                     "components " + ", ".join(loop) + ": "
                                     + ", ".join(links),
                                     expected="a delay or a component without "
                                     "feedthrough in every loop, or the jacobi coupling")
        return order

    def _breaks_loop(self, c, loop) -> bool:
        """Whether ``c``'s outputs in ``loop`` do not depend on its inputs: it names
        its ``feedthrough_outputs`` (an FMU, by its ModelStructure), some outputs are
        not among them, and none of those that are feeds a component of the loop."""
        if not partly_feedthrough(c):
            return False
        fo = c.feedthrough_outputs
        return not any(conn.src is c and conn.delay == 0 and conn.dst.name in loop
                       and c.outputs[conn.src_port] in fo for conn in self.connections)

    def _recorder(self, record, every: int) -> Recorder | None:
        if record is False:
            return None
        if record is None:  # every output of every component, as FMPy records by default
            signals = [f"{c.name}.{o}" for c in self.components.values() for o in c.outputs]
            return Recorder(signals, decimation=every)
        if isinstance(record, dict):
            return Recorder(list(record.values()), names=list(record), decimation=every)
        if isinstance(record, str):
            record = [record]
        return Recorder(list(record), decimation=every)

    def _reseed(self) -> None:
        """Fresh noise streams: the same seed gives the same draws at every run."""
        seeds = np.random.SeedSequence(self.seed)
        for conn in self.connections:
            for m in conn.modifiers:
                if getattr(m, "needs_rng", False):
                    m.bind(np.random.default_rng(seeds.spawn(1)[0]))
                m.reset()

    def run(self, stop_time: float, record=None, every: int = 1, progress=False,
            start_time: float = 0.0, real_time: float | None = None,
            manipulations=None) -> Result:
        """Run from ``start_time`` (default 0) to ``stop_time``, afresh: every component
        and modifier resets.

        Parameters
        ----------
        stop_time : float
            Seconds; ``stop_time - start_time`` a multiple of ``h``; the record holds
            t = start_time .. stop_time inclusive.
        record : None, False, list of str or dict of str to str
            What to record: ``None`` (default) every output of every component, named
            "comp.port"; a list of "comp.port" (outputs or inputs as delivered); a dict
            ``{column: "comp.port"}`` to record under other names; ``False`` nothing.
        every : int
            Record every ``every``-th tick.
        progress : bool or callable
            ``True`` shows a progress bar on a terminal; a callable gets
            ``(tick, n_end)`` every 100 ticks.
        start_time : float
            The run's start time (s).
        real_time : float, optional
            Pace the ticks to the wall clock at this factor of real time (1: real time),
            sleeping between them (:class:`cosim.core.pacing.Pacer`); a late tick is
            counted, never skipped. ``result.metrics["real_time"]`` then holds
            ``factor``, ``achieved_factor``, ``late_ticks``, ``max_lateness_s``.
        manipulations : list of (tick, input, value), optional
            Settings changed during the run (libcosim's manipulators): at the start of
            ``tick``, before anything samples, ``component.set_parameter(name, value)``
            for ``input`` = ``"component.name"``. What a run applied (these and those of
            the manipulators added by :meth:`manipulate`, a live view's clicks) is
            ``result.manipulations``: replayed, the run gives the same bits.

        Returns
        -------
        Result
            The recorded signals, ``status="ok"``, the wall time.

        Raises
        ------
        ConfigurationError
            for a refused stop time, an unknown recorded signal, an algebraic loop, or a
            component that refuses its set-up; ``exc.result`` holds what was recorded.
        SimulationError
            when a component fails or returns a non-finite output during the run;
            ``exc.result`` holds every row up to the last complete tick.
        """
        h = self.h
        self._tick = 0
        rec = None
        observers: list = []
        pacer = None
        error = None
        bar = None
        comps = list(self.components.values())
        # the wall time is the step loop's (set-up, an FMU's instantiation or a child
        # process's start, is not stepping); a run that fails in set-up has none
        self._t_loop = None
        self._ended = None  # the RunEnded of a component that ended the run itself
        self.applied = []   # the manipulations this run applied
        declared = self._uncouple(comps)
        try:
            self.t0, n_end = run_ticks(stop_time, start_time, h)
            if int(every) != every or every < 1:
                raise ConfigurationError("master", f"every={every!r}", variable="every",
                                         expected="a positive integer")
            rec = self._recorder(record, int(every))
            observers = ([rec] if rec is not None else []) + list(self.observers)
            if real_time is not None:  # last: the tick waits after everything observed it
                from cosim.core.pacing import Pacer
                pacer = Pacer(real_time)
                observers.append(pacer)
            self.pacer = pacer
            manips = ([Schedule(manipulations, self)] if manipulations else []) \
                + list(self.manipulators)
            applied = self.applied
            if progress is True:
                from cosim.core.progress import TickProgress
                bar = progress = TickProgress("run")
            elif progress is False:
                progress = None
            ft = self._prepare(comps)
            self._t_loop = _time.perf_counter()
            if manips:
                for k in self._ticks(comps, ft, n_end, observers, progress):
                    for m in manips:
                        for target, value in m.due(k):
                            self._manipulate(k, target, value)
                            applied.append((k, target, value))
            else:
                for _ in self._ticks(comps, ft, n_end, observers, progress):
                    pass
        except RunEnded as exc:  # an observer ended the run (the live view's stop)
            self._ended = exc
        except CosimError as exc:
            error = exc
        except KeyboardInterrupt:  # Ctrl-C: a failure like any other, the record kept
            error = Interrupted("master", "interrupted by the user",
                                time=self.t0 + self._tick * h)
        finally:
            k = self._tick
            for ob in observers:
                try:
                    ob.finish(k)
                except Exception:  # an observer must not hide the run's own error
                    pass
            for c in comps:
                try:
                    c.terminate()
                except Exception:  # terminate must not hide the run's own error
                    pass
            if bar is not None:
                bar.close()
            self._restore(declared)
        wall = 0.0 if self._t_loop is None else _time.perf_counter() - self._t_loop
        status = "ok" if error is None else getattr(error, "status", "failed")
        if error is None and self._ended is not None:
            status = self._ended.status
        if rec is not None:
            result = rec.result(status, error, wall)
            result.h = h
            result._t_end = self.t0 + k * h
        else:
            result = Result(h, [], {}, status=status, error=error, wall_s=wall,
                            t_end=self.t0 + k * h, t0=self.t0)
        # what the components report of their events, by time: a Model Exchange FMU's
        # (time, kind), a contact plant's (time, phase before, phase after)
        result.events = sorted(((c.name, e[0], " -> ".join(map(str, e[1:])))
                                for c in comps for e in getattr(c, "events", ())),
                               key=lambda e: e[1])
        if pacer is not None:
            result.metrics["real_time"] = pacer.report()
        result.manipulations = list(self.applied)
        self.pacer = None
        if error is None and self._ended is not None:  # a normal end, told once
            e = self._ended
            result.metrics.update({"status_at_s": self.t0 + k * h, "ended_by": e.component,
                                   "end_message": e.detail})
        if error is not None:
            error.result = result
            raise error
        return result

    def _prepare(self, comps) -> list[Component]:
        """Fresh noise, the order of the feedthrough components, every component set up
        (at ``self.t0``); returns that order."""
        self._reseed()
        ft = self._order()
        for c in comps:
            c.t0 = self.t0  # time is t0 + tick * h for every component
        for c in comps:
            try:
                c.setup(self.h)
            except CosimError:
                raise
            except Exception as exc:  # the component's own failure, with its name
                raise SimulationError(c.name, f"set-up failed: {type(exc).__name__}: "
                                      f"{exc}", time=0.0) from exc
        return ft

    def steps(self, start_time: float = 0.0):
        """The system stepped tick by tick, for a component that holds a master (an SSP
        system as a plant): a generator that sets every component up, then yields the
        tick k at the start of each tick, with the outputs of t_k published
        (:attr:`output_values`) and before any component samples, so that inputs from
        outside (written into :attr:`input_values` of an input no connection feeds) act
        from t_k on; resuming it runs the tick. Closing it ends the components. No
        observers, no stop: the holder decides when to stop.
        """
        comps = list(self.components.values())
        self._ended = None
        declared = self._uncouple(comps)
        try:
            self.t0 = float(start_time)
            ft = self._prepare(comps)
            yield from self._ticks(comps, ft, None, [], None)
        finally:
            for c in comps:
                try:
                    c.terminate()
                except Exception:  # terminate must not hide the holder's own error
                    pass
            self._restore(declared)

    def _uncouple(self, comps) -> list:
        """Set the components' feedthrough flags as the coupling steps them for one run
        and return the declared ones (for :meth:`_restore`). Under jacobi every
        component is stepped as one without feedthrough (an FMU then reads its outputs
        after its step). Under feedthrough, where the declared flags close an algebraic
        loop, a component of the loop whose outputs in the loop do not depend on its
        inputs (:meth:`_breaks_loop`: a plant FMU whose contact force depends on the
        plate's acceleration of the instant, its position not) is stepped as one
        without feedthrough, which the loop then goes through; a loop that no such
        component breaks is refused by :meth:`_order` (docs/semantics.md, "FMUs")."""
        declared = [(c, c.feedthrough) for c in comps]
        if self.coupling == "jacobi":
            for c in comps:
                c.feedthrough = False
            return declared
        while True:
            _, loop = self._ft_order()
            breaker = None if loop is None else next(
                (c for c in comps if c.feedthrough and c.name in loop
                 and self._breaks_loop(c, loop)), None)
            if breaker is None:
                return declared
            breaker.feedthrough = False

    @staticmethod
    def _restore(declared) -> None:
        for c, flag in declared:
            c.feedthrough = flag

    def _settle(self, comps, conns_in, out, inb) -> None:
        """The start values along the connections, as libcosim's initialisation: as many
        rounds as components, each setting every input from the outputs of the round
        before and reading the outputs again (``settle()``, where a component has it),
        so a chain of feedthrough components starts from its sources' values."""
        settling = [c for c in comps if hasattr(c, "settle")]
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
                                          time=self.t0) from exc
                out[c.name] = list(c.get_outputs())

    def _ticks(self, comps, ft, n_end, observers, progress):
        """The step loop, as a generator: yields each tick k once its plants' outputs
        of t_k are published, before anything samples (n_end None: no end)."""
        h = self.h
        plants = [c for c in comps if not c.feedthrough]
        conns_in = {c.name: [] for c in comps}
        conns_out = {c.name: [] for c in comps}
        for conn in self.connections:
            conns_in[conn.dst.name].append(conn)
            if conn.delay:
                conns_out[conn.src.name].append(conn)
        out, inb = self._out, self._in
        out.clear()
        inb.clear()
        for c in comps:
            out[c.name] = list(c.get_outputs())
            inb[c.name] = list(getattr(c, "w", [0.0] * len(c.inputs)))
        if self.coupling == "jacobi":
            self._settle(comps, conns_in, out, inb)
        for conn in self.connections:
            conn.start(out[conn.src.name][conn.src_port])
            if not conn.src.feedthrough:
                conn.publish(0, out[conn.src.name][conn.src_port])
        for ob in observers:
            ob.start(self, n_end)

        # per component: its plain connections (no delay, no modifier) as index triples,
        # copied without a call, and the others, which go through Connection.value_at
        plain = {c.name: [(conn.dst_port, conn.src.name, conn.src_port)
                          for conn in conns_in[c.name]
                          if conn.plain] for c in comps}
        other = {c.name: [conn for conn in conns_in[c.name] if not conn.plain]
                 for c in comps}

        def deliver(c, buf, plain_c, other_c, k):
            for dp, sn, sp in plain_c:
                buf[dp] = out[sn][sp]
            for conn in other_c:
                buf[conn.dst_port] = conn.value_at(k, out[conn.src.name][conn.src_port])
            c.set_inputs(buf)

        stop = [n_end if n_end is not None else math.inf]
        isfinite = math.isfinite

        def step(c, k, n, publish):
            try:
                c.do_step(k, n)
            except RunEnded as exc:
                # the component ended the run: its outputs stand for its end; the run
                # stops at the last tick it reached (the step's end where it got there)
                if self._ended is None:
                    self._ended = exc
                t = (exc.time if exc.time is not None else self.t0 + k * h) - self.t0
                at = round(t / h)
                stop[0] = min(stop[0], max(k, at if abs(at - t / h) < 1e-9 else int(t / h)))
            except CosimError:
                raise
            except Exception as exc:  # a component's own failure becomes data with a name
                raise SimulationError(c.name, f"step failed: {exc}",
                                      time=self.t0 + k * h) from exc
            y = c.get_outputs()
            # a sum is finite when every term is (a NaN or an inf makes it NaN or inf):
            # the element-wise search only for a sum that is not (or that overflowed)
            total = sum(y)
            if total - total != 0.0 and not all(map(isfinite, y)):
                i = next(i for i, v in enumerate(y) if not isfinite(v))
                valid = k if c.feedthrough else k + n
                raise SimulationError(c.name, "output is not finite",
                                      variable=c.outputs[i], time=self.t0 + valid * h,
                                      expected="a finite value")
            if publish:
                valid = k if c.feedthrough else k + n
                for conn in publish:
                    conn.publish(valid, y[conn.src_port])
            return list(y)

        # per component, what its tick needs, looked up once: period, input buffer,
        # connections in and the delayed connections it publishes to
        def sched(cs):
            return [(c, self.period[c.name], c.name, inb[c.name], plain[c.name],
                     other[c.name], conns_out[c.name]) for c in cs]

        ft_sched, pl_sched = sched(ft), sched(plants)
        # A plant's step from t_k computes its outputs at t_{k+p}: they are held back
        # and published at tick k + p, so a zero-delay reader never sees them early.
        pending: dict[str, list] = {}
        k = 0
        while True:
            if pending:
                for c, p, name, _, _, _, _ in pl_sched:
                    if k % p == 0 and name in pending:
                        out[name] = pending.pop(name)
            yield k
            for c, p, name, buf, pl, ot, pub in ft_sched:
                if k % p == 0:
                    deliver(c, buf, pl, ot, k)
                    out[name] = step(c, k, p, pub)
            for c, p, name, buf, pl, ot, pub in pl_sched:
                if k % p == 0:
                    deliver(c, buf, pl, ot, k)
            for ob in observers:
                ob.observe(k)
            if k >= stop[0]:
                break
            for c, p, name, buf, pl, ot, pub in pl_sched:
                if k % p == 0:
                    pending[name] = step(c, k, p, pub)
            k += 1
            self._tick = k
            if progress is not None and k % 100 == 0:
                progress(k, n_end)
