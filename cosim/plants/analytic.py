"""The adapter that turns an analytic model (``cosim.models``) into a plant component."""

from __future__ import annotations

import math

import numpy as np

from cosim.core.component import Component
from cosim.core.errors import SimulationError
from cosim.models.compiled import stepper
from cosim.models.motion import extrapolate, kinematic_triples
from cosim.core.settings import parse_int
from cosim.models.plate import ensure_on_plate
from cosim.models.contact import MU_DEFAULT, parse_contact_mu

__all__ = ["ModelPlant"]


class ModelPlant(Component):
    """An analytic model (``cosim.models``) integrated by classic RK4.

    Each communication step of n ticks is split into ``substeps`` RK4 steps per tick.
    Kinematic inputs (angle, rate, acceleration) are extrapolated inside the step by
    their Taylor polynomial from the values held at the step's start
    (:func:`cosim.models.motion.extrapolate`), so the plate moves with constant angular
    acceleration over a tick (FMI's input-derivative extrapolation); force inputs are
    held (ZOH). RK4's stages sample that motion at 0, h/2 and h with Simpson's weights,
    and the per-tick rule of sources that know the motion
    (:func:`cosim.models.motion.tick_triple`) is exact in that sum, which puts these
    plants within a few um of the continuous-input solution even on Rentsch's 20 deg
    wave (tests/unit/models/test_tick_motion.py). Every ``setup`` restarts from the initial state.

    Parameters
    ----------
    model : PlantModel
        The equations.
    name : str
        Component name.
    initial : dict, optional
        Initial conditions by the model's names (``u0``, ``v0``, ...).
    initial_inputs : dict, optional
        Inputs at t = 0 (the plate's initial angle, for the initial spin).
    substeps : int
        RK4 steps per tick.
    contact_mu : float
        Coulomb coefficient of the contact (setting ``contact.mu``, default 0.4). The
        models keep the ball rolling whatever it needs; the value is only exposed as
        ``contact_mu`` so that the run summaries can tell when the demand |F_t| / F_n
        (outputs F_n, F_t) exceeds it.

    Raises
    ------
    ConfigurationError
        for an unknown initial condition or input, a bad ``substeps`` or ``contact_mu``.
    """

    feedthrough = False

    def __init__(self, model, name: str = "plant", initial: dict | None = None,
                 initial_inputs: dict | None = None, substeps: int = 1,
                 contact_mu: float = MU_DEFAULT):
        self.model = model
        self.name = name
        self.inputs = tuple(model.inputs)
        self.outputs = tuple(model.outputs)
        self.initial = dict(initial or {})
        self.substeps = parse_int("substeps", substeps, name)
        self.contact_mu = parse_contact_mu(contact_mu, name)
        w0 = [0.0] * len(self.inputs)
        for k, val in (initial_inputs or {}).items():
            w0[self.input_index(k)] = float(val)
        self._w0 = w0
        self._triples = (kinematic_triples(self.inputs) if model.input_kind == "kinematic"
                         else [])
        self._half = model.half_sizes
        self._pos = [self.outputs.index(n) for n in model.position] if self._half else []
        self._edges = tuple(zip(self._pos, self._half)) if self._half else ()
        self._x0 = [float(v) for v in model.initial_state(self.initial, w0)]
        self._rk4 = None
        self.reset()

    def reset(self) -> None:
        """Back to the initial state and inputs."""
        self.w = list(self._w0)
        self.x = list(self._x0)
        self._y = self.model.output(self.x, self.w)

    def setup(self, h: float) -> None:
        self.h = h
        self._rk4 = stepper(self.model)   # the loop below on the model's C twin, or None
        self.reset()

    def set_inputs(self, values):
        self.w = list(values)

    def do_step(self, tick: int, n: int) -> None:
        s = self.h / self.substeps
        steps = n * self.substeps
        w, tr = self.w, self._triples
        if self._rk4 is not None:   # the same loop compiled (cosim.models.compiled)
            self.x = x = self._rk4.step(self.x, w, tr, steps, s)
            self._output(tick, n, x, extrapolate(w, tr, s) if steps == 1
                         else extrapolate(w, tr, n * self.h))
            return
        f = self.model.rhs
        # (0.5 * s) * k and (s / 6) * (...) are how Python groups the classic form's
        # products, so hoisting them changes no bit
        hs, s6 = 0.5 * s, s / 6.0
        x = self.x
        for j in range(steps):
            t0 = j * s
            w0 = extrapolate(w, tr, t0)
            wm = extrapolate(w, tr, t0 + 0.5 * s)
            w1 = extrapolate(w, tr, t0 + s)
            k1 = f(x, w0)
            k2 = f([a + hs * b for a, b in zip(x, k1)], wm)
            k3 = f([a + hs * b for a, b in zip(x, k2)], wm)
            k4 = f([a + s * b for a, b in zip(x, k3)], w1)
            x = [a + s6 * (p + 2.0 * (q + r) + t) for a, p, q, r, t in zip(x, k1, k2, k3, k4)]
        self.x = x
        # one RK4 step a tick (the default) ends at t0 + s = 0.0 + h = n h exactly: its
        # last stage's inputs are the step end's
        self._output(tick, n, x, w1 if steps == 1 else extrapolate(w, tr, n * self.h))

    def _output(self, tick: int, n: int, x, we) -> None:
        """The outputs at the step's end (state ``x``, inputs ``we``), checked."""
        # the plate models' contact force from the C twin, where there is one
        F = self._rk4.reaction if self._rk4 is not None else None
        self._y = y = (self.model.output(x, we) if F is None
                       else self.model.output(x, we, F(x, we)))
        total = sum(y)  # finite when every output is: the search only when it is not
        if total - total != 0.0 and not all(math.isfinite(v) for v in y):
            bad = next(nm for nm, v in zip(self.outputs, y) if not math.isfinite(v))
            raise SimulationError(self.name, "output is not finite", variable=bad,
                                  time=self.t0 + (tick + n) * self.h,
                                  expected="a finite value")
        for i, hh in self._edges:
            if not abs(y[i]) <= hh:
                ensure_on_plate(self.name, [(self.outputs[i], y[i]) for i in self._pos],
                                self._half, self.t0 + (tick + n) * self.h)

    def get_outputs(self):
        return self._y

    # --- the strong coupling's ODE hooks (cosim.core.strong): the model's equations as
    # --- one part of a system integrated as one ODE (the inputs moving as in a step)
    def ode_begin(self, tick: int):
        return np.array(self.x, dtype=float)

    def ode_load(self, t: float, x, t0: float) -> list:
        self._tl, self._xl = t, list(x)
        self._wl = extrapolate(self.w, self._triples, t - t0)
        self._y = self.model.output(self._xl, self._wl)
        return self._y

    def ode_derivatives(self):
        return np.asarray(self.model.rhs(self._xl, self._wl), dtype=float)

    def ode_indicators(self):
        return np.zeros(0)

    def ode_next_event(self):
        return None

    def ode_completed(self, t: float) -> bool:
        return False

    def ode_event(self, t: float, x, kind: str, t0: float):
        return np.asarray(x, dtype=float)

    def ode_commit(self, x) -> None:
        self.x = [float(v) for v in x]
        y = self._y
        for i, hh in self._edges:
            if not abs(y[i]) <= hh:
                ensure_on_plate(self.name, [(self.outputs[i], y[i]) for i in self._pos],
                                self._half, self._tl)
