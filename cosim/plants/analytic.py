"""The adapter that turns an analytic model (``cosim.models``) into a plant component."""

from __future__ import annotations

import math

from cosim.core.component import Component
from cosim.core.errors import BallOffPlate, ConfigurationError, SimulationError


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
