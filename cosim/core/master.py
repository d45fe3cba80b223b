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

The master is the system: its components, periods, connections, observers and
manipulators. How a tick is stepped is its coupling's (:mod:`cosim.core.coupling`);
what lives only while it runs is a run's (:mod:`cosim.core.run`).
"""

from __future__ import annotations

import math

from cosim.core.component import Component
from cosim.core.connection import Connection
from cosim.core.coupling import COUPLINGS, Coupling, FixedStep, coupling as _coupling
from cosim.core.errors import ConfigurationError
from cosim.core.observers import Recorder
from cosim.core.result import Result
from cosim.core.run import Run
from cosim.core.ticks import run_ticks, to_ticks
from cosim.core.timing import Timing

__all__ = ["Master", "to_ticks", "run_ticks", "COUPLINGS"]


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
    coupling : {"feedthrough", "jacobi", "implicit", "strong"}
        How values pass between components inside a tick: ``"feedthrough"`` (default)
        evaluates the components with feedthrough at t_k in the order of their
        connections, so a reference reaches the plant's step from t_k; ``"jacobi"`` is
        libcosim's fixed-step algorithm, every component stepping on the values of
        t_k (docs/semantics.md, "Couplings"); ``"implicit"`` iterates each step of a
        loop through a plant with state rollback (docs/semantics.md, "The implicit
        coupling"); ``"strong"`` integrates the Model Exchange FMUs together as one ODE
        ("The strong coupling").
    loops : {None, "fixed-point", "newton"}
        An algebraic loop of components with feedthrough: refused (None, the default),
        or solved at every tick by fixed-point iteration or Newton's method
        (:mod:`cosim.core.loops`; ``result.metrics["loops"]`` gives the iterations).
    loop_tol, loop_max_iter
        The loops' relative tolerance (default 1e-12) and iteration limit (100).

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

    def __init__(self, h: float = 1e-3, seed: int = 0,
                 coupling: str | Coupling = "feedthrough", loops: str | None = None,
                 loop_tol: float = 1e-12, loop_max_iter: int = 100):
        if not (isinstance(h, (int, float)) and h > 0 and math.isfinite(h)):
            raise ConfigurationError("master", f"base step {h!r}", variable="h",
                                     expected="a positive number of seconds")
        self._loop_options = {"loops": loops, "loop_tol": loop_tol,
                              "loop_max_iter": loop_max_iter}
        self.coupling = coupling
        self.h = float(h)
        self.seed = int(seed)
        self.components: dict[str, Component] = {}
        self.period: dict[str, int] = {}
        self.connections: list[Connection] = []
        self.observers: list = []
        self.manipulators: list = []
        self.timing: dict = {}  # component name -> Timing (cosim.core.timing)

    @property
    def coupling(self) -> Coupling:
        """The :class:`~cosim.core.coupling.Coupling` the system is stepped by (its
        ``name``: ``"feedthrough"`` or ``"jacobi"``); set by name or as an object,
        between runs."""
        return self._coupling

    @coupling.setter
    def coupling(self, value: str | Coupling) -> None:
        if isinstance(value, str) and value in COUPLINGS and \
                issubclass(COUPLINGS[value], FixedStep):  # by name: with the master's loops
            self._coupling = COUPLINGS[value](**self._loop_options)
        else:
            self._coupling = _coupling(value)

    @property
    def loops(self) -> str | None:
        """How algebraic loops are solved (None: refused; ``"fixed-point"``,
        ``"newton"``); set between runs, for the coupling chosen by name."""
        return self._loop_options["loops"]

    @loops.setter
    def loops(self, value: str | None) -> None:
        self._loop_options["loops"] = value
        if isinstance(self._coupling, FixedStep):
            self.coupling = self._coupling.name

    # --- building -------------------------------------------------------------------
    def add(self, component: Component, period: float | None = None,
            timing=None) -> Component:
        """Add ``component``, stepped every ``period`` seconds (default: the base step).

        Parameters
        ----------
        component : Component
            Anything with the component protocol (``cosim.core.component``).
        period : float, optional
            Sample period in seconds, a whole multiple of ``h``.
        timing : Timing, optional
            When a sampled component really samples and publishes: jitter, latency,
            dropped samples (:class:`cosim.core.timing.Timing`; docs/semantics.md,
            "Timing"). Default: exactly on its ticks.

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
        if timing is not None and not isinstance(timing, Timing):  # refused before added
            raise ConfigurationError(name, f"timing={timing!r}", variable="timing",
                                     expected="a cosim.Timing")
        self.components[name] = component
        self.period[name] = ticks
        if timing is not None:
            self.retime(name, timing)
        return component

    def retime(self, name: str, timing) -> None:
        """Give the component ``name``, added already, the timing ``timing``
        (:class:`cosim.core.timing.Timing`; None: exactly on its ticks again)."""
        if name not in self.components:
            raise ConfigurationError(name, "no such component for a timing",
                                     variable="timing", expected="one of: "
                                     + ", ".join(self.components))
        if timing is None:
            self.timing.pop(name, None)
            return
        if not isinstance(timing, Timing):
            raise ConfigurationError(name, f"timing={timing!r}", variable="timing",
                                     expected="a cosim.Timing")
        self.timing[name] = timing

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

    def observe(self, observer) -> None:
        """Add an observer (:class:`cosim.core.protocols.Observer`: ``start(run, n_end)``,
        ``observe(tick)``, ``finish(tick)``)."""
        self.observers.append(observer)

    def manipulate(self, manipulator) -> None:
        """Add a manipulator: ``due(tick)`` returns the ``(input, value)`` pairs to apply
        at the start of that tick (see ``manipulations`` of :meth:`run`)."""
        self.manipulators.append(manipulator)

    def recorder(self, record, every: int) -> Recorder | None:
        """The :class:`Recorder` of ``record`` (see :meth:`run`), None for ``False``."""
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
        return Run(self).execute(stop_time, record, every, progress, start_time,
                                 real_time, manipulations)

    def stepping(self, start_time: float = 0.0) -> Run:
        """The system stepped tick by tick, for a component that holds a master (an SSP
        system as a plant): a :class:`~cosim.core.run.Run` whose ``steps()`` is a
        generator that sets every component up, then yields the tick k at the start of
        each tick, with the outputs of t_k published (``output_values``) and before any
        component samples, so that inputs from outside (written into ``input_values``
        of an input no connection feeds) act from t_k on; resuming it runs the tick.
        Closing it ends the components. No observers, no stop: the holder decides when
        to stop.
        """
        return Run(self, float(start_time))
