"""One run of a system: its state, apart from the system (libcosim's execution).

A :class:`Run` holds what lives only while a system runs: the tick reached, the tables
of the values of the current tick, the pacer, the manipulations applied, how the run
ended. :meth:`cosim.core.master.Master.run` makes one per run and returns its
:class:`~cosim.core.result.Result`; observers get it in ``start`` (the read-only view of
:class:`cosim.core.protocols.Observer`). The stepping itself is the coupling's
(:mod:`cosim.core.coupling`).
"""

from __future__ import annotations

import time as _time

import numpy as np

from cosim.core.component import overrides
from cosim.core.errors import ConfigurationError, CosimError, Interrupted, RunEnded, \
    SimulationError
from cosim.core.manipulation import Schedule
from cosim.core.pacing import Pacer
from cosim.core.progress import TickProgress
from cosim.core.result import Result
from cosim.core.ticks import run_ticks
from cosim.core.timing import TIMING_KEY

__all__ = ["Run"]


class Run:
    """The state of one run of ``system`` (a :class:`~cosim.core.master.Master`).

    Attributes
    ----------
    system : Master
        What runs; ``components``, ``connections``, ``period``, ``h`` and ``coupling``
        are its own.
    t0 : float
        The run's start time (s).
    tick : int
        The tick reached.
    output_values, input_values : dict of str to list
        Component name -> its outputs as published at the current tick, its inputs as
        last delivered (read only, for observers).
    pacer : Pacer or None
        The wall-clock pacing of a real-time run.
    applied : list of (tick, input, value)
        The manipulations applied so far.
    ended : RunEnded or None
        What ended the run before its stop time (a component, the live view's stop).
    timing : dict of str to TimingSchedule
        The timed components' schedules for this run (:mod:`cosim.core.timing`): each
        counts its ``samples`` and ``dropped`` ones.
    """

    def __init__(self, system, t0: float = 0.0):
        self.system = system
        self.coupling = system.coupling
        self.components = system.components
        self.connections = system.connections
        self.period = system.period
        self.h = system.h
        self.t0 = t0
        self.tick = 0
        self.output_values: dict[str, list] = {}
        self.input_values: dict[str, list] = {}
        self.pacer: Pacer | None = None
        self.applied: list = []
        self.ended: RunEnded | None = None
        #: component name -> its timing for this run (cosim.core.timing.TimingSchedule)
        self.timing: dict = {}
        # the wall time is the step loop's (set-up, an FMU's instantiation or a child
        # process's start, is not stepping); a run that fails in set-up has none
        self._t_loop: float | None = None
        self._declared: list = []
        #: whether stretches may run in C (:mod:`cosim.core.native`): a run to its stop
        #: time may, a held one (:meth:`steps`) yields every tick to its holder
        self.native = False
        #: the manipulations the run applies (None: not known to the coupling)
        self.manipulators_due: list | None = None
        #: the ticks stepped in C
        self.native_ticks = 0

    # --- the parts of a run, in order -----------------------------------------------
    def _assign(self, comps) -> None:
        """The coupling sets the flags it steps the components by, for this run; the
        declared ones come back in :meth:`_release`."""
        self._declared = [(c, c.feedthrough) for c in comps]
        self.coupling.assign(comps, self.connections, periods=self.period)

    def _release(self, comps) -> None:
        for c in comps:
            try:
                c.terminate()
            except Exception:  # terminate must not hide the run's own error
                pass
        for c, flag in self._declared:
            c.feedthrough = flag
            c.clock = None

    def _reseed(self) -> None:
        """Fresh noise streams: one child of ``SeedSequence(seed)`` per modifier that
        draws, in the order of the connections; the same seed gives the same draws."""
        seeds = np.random.SeedSequence(self.system.seed)
        for conn in self.connections:
            for m in conn.modifiers:
                if m.needs_rng:
                    m.bind(np.random.default_rng(seeds.spawn(1)[0]))
                m.reset()

    def _prepare(self, comps, n_end: int | None) -> list:
        """Fresh noise, the coupling's order, the timings of a run of ``n_end`` ticks
        (None: without an end), every component set up at ``t0``; returns that order."""
        self._reseed()
        order = self.coupling.order(comps, self.connections)
        self.timing = self._timing(n_end)
        clock = self.coupling.clock(self.h, self.t0)
        kinds: dict = {}
        for c in comps:
            c.t0 = self.t0  # time is t0 + tick * h for every component
            c.clock = clock
            kinds.setdefault(type(c), []).append(c)
        for kind, members in kinds.items():
            gather = getattr(kind, "gather", None)   # a component need not subclass ours
            if gather is not None:
                gather(members, self.period)
        for c in comps:
            try:
                c.setup(self.h)
            except CosimError:
                raise
            except Exception as exc:  # the component's own failure, with its name
                raise SimulationError(c.name, f"set-up failed: {type(exc).__name__}: "
                                      f"{exc}", time=0.0) from exc
        return order

    def _timing(self, n_end: int | None) -> dict:
        """The timing schedules of this run: each from a stream of its own,
        ``SeedSequence(seed, spawn_key=(TIMING_KEY, i))`` with ``i`` the component's
        place in the system, so that the noise modifiers' streams stay as they are."""
        out = {}
        names = list(self.components)
        for name, timing in self.system.timing.items():
            comp = self.components[name]
            if not comp.feedthrough:
                raise ConfigurationError(name, "a timing for a component stepped without "
                                         f"feedthrough (coupling {self.coupling.name})",
                                         variable="timing", expected="a sampled component "
                                         "(feedthrough) under the feedthrough coupling")
            seq = np.random.SeedSequence(self.system.seed,
                                         spawn_key=(TIMING_KEY, names.index(name)))
            out[name] = timing.schedule(name, self.h, self.period[name],
                                        np.random.default_rng(seq), ticks=n_end)
        return out

    def manipulate(self, tick: int, target: str, value) -> None:
        """Apply ``value`` to ``target`` ("component.name") at the start of ``tick``."""
        comp_name, _, name = target.partition(".")
        comp = self.components.get(comp_name)
        if comp is None or not overrides(comp, "set_parameter"):
            raise ConfigurationError(comp_name or target, f"cannot manipulate '{target}'",
                                     variable=target, time=self.t0 + tick * self.h,
                                     expected="COMPONENT.NAME of a component with "
                                     "set_parameter (a reference, an FMU)")
        comp.set_parameter(name, value)
        self.applied.append((tick, target, value))

    # --- a whole run -----------------------------------------------------------------
    def execute(self, stop_time, record=None, every: int = 1, progress=False,
                start_time: float = 0.0, real_time=None, manipulations=None) -> Result:
        """The run of :meth:`cosim.core.master.Master.run` (its parameters, returns and
        raises)."""
        comps = list(self.components.values())
        rec, observers, bar, error = None, [], None, None
        self._assign(comps)
        try:
            self.t0, n_end = run_ticks(stop_time, start_time, self.h)
            if int(every) != every or every < 1:
                raise ConfigurationError("master", f"every={every!r}", variable="every",
                                         expected="a positive integer")
            rec = self.system.recorder(record, int(every))
            observers = ([rec] if rec is not None else []) + list(self.system.observers)
            if real_time is not None:  # last: the tick waits after everything observed it
                self.pacer = Pacer(real_time)
                observers.append(self.pacer)
            manips = ([Schedule(manipulations, self.system)] if manipulations else []) \
                + list(self.system.manipulators)
            if progress is True:
                bar = progress = TickProgress("run")
            elif progress is False:
                progress = None
            order = self._prepare(comps, n_end)
            self.native, self.manipulators_due = True, manips
            self._t_loop = _time.perf_counter()
            self._loop(order, n_end, observers, manips, progress)
        except RunEnded as exc:  # an observer ended the run (the live view's stop)
            self.ended = exc
        except CosimError as exc:
            error = exc
        except KeyboardInterrupt:  # Ctrl-C: a failure like any other, the record kept
            error = Interrupted("master", "interrupted by the user",
                                time=self.t0 + self.tick * self.h)
        finally:
            for ob in observers:
                try:
                    ob.finish(self.tick)
                except Exception:  # an observer must not hide the run's own error
                    pass
            self._release(comps)
            if bar is not None:
                bar.close()
        result = self._result(rec, error, comps)
        if error is not None:
            error.result = result
            raise error
        return result

    def _loop(self, order, n_end, observers, manips, progress) -> None:
        ticks = self.coupling.ticks(self, order, n_end, observers, progress)
        if manips:
            for k in ticks:
                for m in manips:
                    for target, value in m.due(k):
                        self.manipulate(k, target, value)
        else:
            for _ in ticks:
                pass

    def _result(self, rec, error, comps) -> Result:
        h, k = self.h, self.tick
        wall = 0.0 if self._t_loop is None else _time.perf_counter() - self._t_loop
        status = "ok" if error is None else getattr(error, "status", "failed")
        if error is None and self.ended is not None:
            status = self.ended.status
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
                                for c in comps for e in c.events), key=lambda e: e[1])
        if self.pacer is not None:
            result.metrics["real_time"] = self.pacer.report()
        if self.native_ticks:
            result.metrics["native_ticks"] = self.native_ticks
        report = self.coupling.loop_report()
        if report:  # the loops solved at every tick (cosim.core.loops, cosim.core.implicit)
            result.metrics["loops"] = report
            result.loops = self.coupling.loop_traces()
        result.manipulations = list(self.applied)
        if error is None and self.ended is not None:  # a normal end, told once
            e = self.ended
            result.metrics.update({"status_at_s": self.t0 + k * h, "ended_by": e.component,
                                   "end_message": e.detail})
        return result

    # --- a run without an end, for a holder ----------------------------------------
    def steps(self):
        """The system stepped tick by tick (see :meth:`Master.stepping`)."""
        comps = list(self.components.values())
        self._assign(comps)
        try:
            order = self._prepare(comps, None)
            yield from self.coupling.ticks(self, order, None, [], None)
        finally:
            self._release(comps)
