"""The fixed-step multi-rate co-simulation master.

Time is an integer tick count; t = tick * h with the base step h (1 ms by default).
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
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from cosim.core.component import Component
from cosim.core.connection import Connection
from cosim.core.errors import ConfigurationError, CosimError, SimulationError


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


@dataclass
class RunResult:
    ticks: int          # last tick reached (t = ticks * h)
    h: float
    wall_s: float
    error: CosimError | None = None

    @property
    def time(self) -> float:
        return self.ticks * self.h


class Master:
    """Steps components on the tick grid, moves values along connections, calls observers."""

    def __init__(self, h: float = 1e-3, seed: int = 0):
        if not (h > 0 and math.isfinite(h)):
            raise ConfigurationError("master", f"base step {h!r}", variable="h",
                                     expected="a positive number of seconds")
        self.h = float(h)
        self.seed = int(seed)
        self._seeds = np.random.SeedSequence(self.seed)
        self.components: dict[str, Component] = {}
        self.period: dict[str, int] = {}
        self.connections: list[Connection] = []
        self.observers: list = []
        self._out: dict[str, list] = {}
        self._in: dict[str, list] = {}

    # --- building -------------------------------------------------------------------
    def add(self, component: Component, period: float | None = None) -> Component:
        """Add a component with its period in seconds (default: the base step)."""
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
        """Connect output ``src`` ("comp.port") to input ``dst`` with a delay in seconds."""
        s, si = self._resolve(src, "out")
        d, di = self._resolve(dst, "in")
        for c in self.connections:
            if c.dst is d and c.dst_port == di:
                raise ConfigurationError(d.name, "input is connected twice", variable=dst,
                                         expected="one connection per input")
        ticks = to_ticks(d.name, f"delay of {dst}", delay, self.h, allow_zero=True)
        mods = list(modifiers)
        for m in mods:
            if getattr(m, "needs_rng", False):
                m.bind(np.random.default_rng(self._seeds.spawn(1)[0]))
        conn = Connection(s, si, d, di, ticks, mods)
        self.connections.append(conn)
        return conn

    def observe(self, observer) -> None:
        self.observers.append(observer)

    # --- read access for observers ---------------------------------------------------
    @property
    def output_values(self) -> dict[str, list]:
        """Component name -> its outputs as last published (read only)."""
        return self._out

    @property
    def input_values(self) -> dict[str, list]:
        """Component name -> its inputs as last delivered (read only)."""
        return self._in

    # --- running ---------------------------------------------------------------------
    def _order(self) -> list[Component]:
        ft = [c for c in self.components.values() if c.feedthrough]
        deps = {c.name: set() for c in ft}
        for conn in self.connections:
            if conn.delay == 0 and conn.src.feedthrough and conn.dst.feedthrough:
                deps[conn.dst.name].add(conn.src.name)
        order, done = [], set()
        while len(order) < len(ft):
            ready = [c for c in ft if c.name not in done and deps[c.name] <= done]
            if not ready:
                loop = sorted(n for n in deps if n not in done)
                raise ConfigurationError(loop[0], "algebraic loop through feedthrough "
                                         "components " + ", ".join(loop),
                                         expected="a delay or a plant in every loop")
            for c in ready:
                order.append(c)
                done.add(c.name)
        return order

    def run(self, stop_time: float, progress=None) -> RunResult:
        """Run from t = 0 to ``stop_time`` (a multiple of h). Errors are re-raised after
        the observers have finished, so everything recorded so far is kept."""
        n_end = to_ticks("master", "stop time", stop_time, self.h, allow_zero=True)
        h = self.h
        comps = list(self.components.values())
        for c in comps:
            c.setup(h)
        ft = self._order()
        plants = [c for c in comps if not c.feedthrough]
        conns_in = {c.name: [] for c in comps}
        conns_out = {c.name: [] for c in comps}
        for conn in self.connections:
            conns_in[conn.dst.name].append(conn)
            if conn.delay:
                conns_out[conn.src.name].append(conn)
        out, inb = self._out, self._in
        for c in comps:
            out[c.name] = list(c.get_outputs())
            inb[c.name] = list(getattr(c, "w", [0.0] * len(c.inputs)))
        for conn in self.connections:
            conn.start(out[conn.src.name][conn.src_port])
            if not conn.src.feedthrough:
                conn.publish(0, out[conn.src.name][conn.src_port])
        for ob in self.observers:
            ob.start(self, n_end)

        def deliver(c, k):
            buf = inb[c.name]
            for conn in conns_in[c.name]:
                buf[conn.dst_port] = conn.value_at(k, out[conn.src.name][conn.src_port])
            c.set_inputs(buf)

        def step(c, k, n, valid):
            try:
                c.do_step(k, n)
            except CosimError:
                raise
            except Exception as exc:  # a component's own failure becomes data with a name
                raise SimulationError(c.name, f"step failed: {exc}", time=k * h) from exc
            y = c.get_outputs()
            for i, v in enumerate(y):
                if not math.isfinite(v):
                    raise SimulationError(c.name, "output is not finite",
                                          variable=c.outputs[i], time=valid * h,
                                          expected="a finite value")
            out[c.name] = y
            for conn in conns_out[c.name]:
                conn.publish(valid, y[conn.src_port])

        ft_sched = [(c, self.period[c.name]) for c in ft]
        pl_sched = [(c, self.period[c.name]) for c in plants]
        observers = self.observers
        k = 0
        t0 = _time.perf_counter()
        error = None
        try:
            while True:
                for c, p in ft_sched:
                    if k % p == 0:
                        deliver(c, k)
                        step(c, k, p, k)
                for c, p in pl_sched:
                    if k % p == 0:
                        deliver(c, k)
                for ob in observers:
                    ob.observe(k)
                if k >= n_end:
                    break
                for c, p in pl_sched:
                    if k % p == 0:
                        step(c, k, p, k + p)
                k += 1
                if progress is not None and k % 100 == 0:
                    progress(k, n_end)
        except CosimError as exc:
            error = exc
        finally:
            for ob in observers:
                ob.finish(k)
            for c in comps:
                try:
                    c.terminate()
                except Exception:  # terminate must not hide the run's own error
                    pass
        result = RunResult(k, h, _time.perf_counter() - t0, error)
        if error is not None:
            error.result = result
            raise error
        return result
