"""The component protocol and the adapter that turns an analytic model into a plant.

A component is anything the master can step (libcosim's slave, FMI's co-simulation
slave): it has a name, named real inputs and outputs, and five calls

    setup(h)                 once, with the base step h (s)
    set_inputs(values)       all inputs, in the order of ``inputs``
    do_step(tick, n)         advance from t = tick*h to (tick + n)*h
    get_outputs()            all outputs, in the order of ``outputs``
    terminate()              once, at the end (also after a failure)

``feedthrough`` says when outputs are valid. A component with feedthrough (a discrete
controller, a sensor, a reference, the servo) samples its inputs at t_k and its outputs
after ``do_step(k, n)`` are the values it holds over [t_k, t_{k+n}). A component without
feedthrough (a plant) has outputs that depend on its state only: after ``do_step(k, n)``
they are the values at t_{k+n}.
"""

from __future__ import annotations

import math
from typing import Sequence

from .errors import BallOffPlate, ConfigurationError, SimulationError


class Component:
    """Base class with the protocol and by-name helpers; subclasses override the calls."""

    name: str = "component"
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    feedthrough: bool = False

    def setup(self, h: float) -> None:
        self.h = h

    def set_inputs(self, values: Sequence[float]) -> None:
        raise NotImplementedError

    def do_step(self, tick: int, n: int) -> None:
        raise NotImplementedError

    def get_outputs(self) -> Sequence[float]:
        raise NotImplementedError

    def terminate(self) -> None:
        pass

    # convenience, not used in the step loop
    def get(self, name: str) -> float:
        return self.get_outputs()[self.output_index(name)]

    def output_index(self, name: str) -> int:
        try:
            return self.outputs.index(name)
        except ValueError:
            raise ConfigurationError(self.name, "no such output", variable=name,
                                     expected="one of: " + ", ".join(self.outputs)) from None

    def input_index(self, name: str) -> int:
        try:
            return self.inputs.index(name)
        except ValueError:
            raise ConfigurationError(self.name, "no such input", variable=name,
                                     expected="one of: " + ", ".join(self.inputs)) from None


class ModelPlant(Component):
    """An analytic model (``cosim.models``) integrated by classic RK4.

    Each communication step of n ticks is split into ``substeps`` RK4 steps per tick.
    Kinematic inputs (angle, rate, acceleration) are extrapolated inside the step by
    their Taylor polynomial from the values held at the step's start, so the plate
    moves with constant angular acceleration over a tick (FMI's input-derivative
    extrapolation); force inputs are held (ZOH).
    """

    feedthrough = False

    def __init__(self, model, name: str = "plant", initial: dict | None = None,
                 initial_inputs: dict | None = None, substeps: int = 1):
        self.model = model
        self.name = name
        self.inputs = tuple(model.inputs)
        self.outputs = tuple(model.outputs)
        self.initial = dict(initial or {})
        if substeps < 1 or int(substeps) != substeps:
            raise ConfigurationError(name, f"substeps={substeps!r}", variable="substeps",
                                     expected="a positive integer")
        self.substeps = int(substeps)
        w0 = [0.0] * len(self.inputs)
        for k, val in (initial_inputs or {}).items():
            w0[self.input_index(k)] = float(val)
        self.w = w0
        self._kinematic = model.input_kind == "kinematic"
        try:
            self.x = [float(v) for v in model.initial_state(self.initial, self.w)]
        except KeyError as exc:
            raise ConfigurationError(name, str(exc.args[0]), variable="initial") from None
        self._y = model.output(self.x, self.w)

    def setup(self, h: float) -> None:
        self.h = h

    def set_inputs(self, values):
        self.w = list(values)

    def _inputs_at(self, tau: float):
        """Inputs at tau seconds after the step's start (Taylor for angle triples)."""
        w = self.w
        if not self._kinematic or tau == 0.0:
            return w
        out = list(w)
        for i in range(0, len(w), 3):
            a, ad, add = w[i], w[i + 1], w[i + 2]
            out[i] = a + ad * tau + 0.5 * add * tau * tau
            out[i + 1] = ad + add * tau
        return out

    def do_step(self, tick: int, n: int) -> None:
        f = self.model.rhs
        s = self.h / self.substeps
        x = self.x
        nx = len(x)
        steps = n * self.substeps
        for j in range(steps):
            t0 = j * s
            w0 = self._inputs_at(t0)
            wm = self._inputs_at(t0 + 0.5 * s)
            w1 = self._inputs_at(t0 + s)
            k1 = f(x, w0)
            k2 = f([x[i] + 0.5 * s * k1[i] for i in range(nx)], wm)
            k3 = f([x[i] + 0.5 * s * k2[i] for i in range(nx)], wm)
            k4 = f([x[i] + s * k3[i] for i in range(nx)], w1)
            x = [x[i] + s / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]) for i in range(nx)]
        self.x = x
        w_end = self._inputs_at(n * self.h)
        self._y = y = self.model.output(x, w_end)
        t_end = (tick + n) * self.h
        if not all(math.isfinite(v) for v in y):
            bad = next(nm for nm, v in zip(self.outputs, y) if not math.isfinite(v))
            raise SimulationError(self.name, "output is not finite", variable=bad, time=t_end,
                                  expected="a finite value")
        off = self.model.off_plate(y)
        if off is not None:
            var, val, half = off
            raise BallOffPlate(self.name, f"ball left the plate at {var}={val:.4f} m",
                               variable=var, time=t_end, expected=f"|{var}| <= {half} m")

    def get_outputs(self):
        return self._y


class Constant(Component):
    """A source that holds constant outputs."""

    feedthrough = True

    def __init__(self, name: str, values: dict[str, float]):
        self.name = name
        self.outputs = tuple(values)
        self._y = [float(v) for v in values.values()]

    def set_inputs(self, values):
        pass

    def do_step(self, tick, n):
        pass

    def get_outputs(self):
        return self._y


class Signal(Component):
    """A source whose outputs are functions of time, sampled at its ticks.

    ``functions`` maps output names to callables f(t) -> float; t is computed from the
    integer tick (t = tick * h), never accumulated.
    """

    feedthrough = True

    def __init__(self, name: str, functions: dict):
        self.name = name
        self.outputs = tuple(functions)
        self._f = list(functions.values())
        self._y = [0.0] * len(self._f)

    def setup(self, h):
        self.h = h
        self._y = [float(f(0.0)) for f in self._f]

    def set_inputs(self, values):
        pass

    def do_step(self, tick, n):
        t = tick * self.h
        self._y = [float(f(t)) for f in self._f]

    def get_outputs(self):
        return self._y
