"""A Model Exchange FMU as a component: the master's side integrates it.

The FMU's derivatives are integrated by scipy's DOP853 (tight tolerances by default),
step by step inside each communication step; its event indicators are watched after
every solver step and a sign change is located on the solver's dense output (brentq),
then handled by the FMU's event iteration, as are time events and the steps after which
the FMU asks for one (``completedIntegratorStep``). Each instance integrates alone with
its inputs as delivered at the step's start, so several connected Model Exchange FMUs
are stepped like any other components.

Events follow the standard: a state event is an event indicator changing its domain (from
z > 0 to z <= 0, or from z < 0 to z >= 0; leaving z = 0 is no crossing), located by
brentq on the dense output and placed on the far side of the crossing, within
``EVENT_TOL`` of it, so the FMU sees the new domain and the root is never found twice; a
time event at the FMU's ``nextEventTime``; a step event when ``completedIntegratorStep``
asks for one; an input event when a discrete input (a discrete Real, an Integer, a
Boolean) changes, which FMI allows in event mode only: it is set there, at the step's
start, and the continuous Real inputs alone in continuous-time mode. Each event goes
into ``events`` as (time, kind), which the master returns in ``Result.events``. An FMU whose events come closer than ``EVENT_TOL`` or more than
``MAX_EVENTS_PER_STEP`` in one communication step chatters: the run fails, naming it.

Inputs are held over the step (zero-order hold), unless the component is given an
``input_motion``: an object whose ``bind(inputs)`` returns ``motion(w, tau)``, the inputs
``tau`` seconds into a step from the held ``w``. A plant whose inputs are a motion
known between the ticks passes its own (the project's plants do, from
``cosim.plants``); a user's FMU in any other role gets none. A component with feedthrough publishes its outputs at the step's start (with the
inputs just set), one without at its end.
"""

from __future__ import annotations

from ctypes import c_double

import numpy as np

from cosim.core.errors import SimulationError
from cosim.fmi.archive import ME
from cosim.fmi.instance import FMUInstance

__all__ = ["ModelExchangeFMU", "EVENT_TOL", "MAX_EVENTS_PER_STEP"]

#: how close to its crossing a state event is placed (s); also the shortest time two
#: events may be apart before the FMU counts as chattering
EVENT_TOL = 1e-12
#: more events than this in one communication step: the FMU chatters
MAX_EVENTS_PER_STEP = 10_000


def _crossed(before, after):
    """Indices of the indicators whose domain changed from ``before`` to ``after``."""
    return np.flatnonzero(((before > 0) & (after <= 0)) | ((before < 0) & (after >= 0)))


class ModelExchangeFMU(FMUInstance):
    """An FMU integrated through its Model Exchange interface (FMI 2.0 or 3.0).

    Parameters
    ----------
    rtol, atol : float
        DOP853's tolerances (default 1e-10, 1e-12).
    input_motion : object, optional
        How the inputs move inside a step: ``input_motion.bind(inputs)`` returns
        ``motion(w, tau) -> inputs``. Default: held.
    **kw
        Those of :class:`cosim.fmi.instance.FMUInstance`.
    """

    kind = ME

    def __init__(self, file, name: str, *, rtol: float = 1e-10, atol: float = 1e-12,
                 input_motion=None, **kw):
        super().__init__(file, name, **kw)
        self.rtol, self.atol = float(rtol), float(atol)
        self._motion = None if input_motion is None else input_motion.bind(self.inputs)

    def set_inputs(self, values) -> None:
        self.w = list(values)

    def settle(self) -> None:
        """Outputs for the inputs just set, at the start time, without integrating."""
        self._load(self.t0, self._x, self.t0)
        self._pull_outputs()

    def evaluate(self, tick: int) -> None:
        """Outputs for the inputs just set, at tick ``tick`` on the state reached,
        without integrating: an algebraic loop's iteration."""
        t = self.t0 + tick * self.h
        self._load(t, self._x, t)
        self._pull_outputs()

    # --- the implicit coupling's rollback (cosim.core.implicit)
    def save_state(self):
        """The FMU's state and this integrator's (states, next time event, indicators,
        the events recorded so far)."""
        z = None if self._z is None else self._z.copy()
        return (super().save_state(), np.array(self._x), self._t_event, z,
                len(self.events), self._last_event, self._h_try)

    def restore_state(self, state) -> None:
        fmu_state, x, t_event, z, n_events, last, h_try = state
        super().restore_state(fmu_state)
        self._x, self._t_event, self._last_event, self._h_try = x.copy(), t_event, last, h_try
        self._z = None if z is None else z.copy()
        del self.events[n_events:]

    def free_state(self, state) -> None:
        super().free_state(state[0])

    # --- the strong coupling's ODE hooks (cosim.core.strong): the FMU as one part of
    # --- a system integrated as one ODE
    def ode_begin(self, tick: int):
        """The step from ``tick``: new discrete inputs handled (an ``input`` event);
        returns the continuous states there."""
        self._events_in_step = 0
        if self._discrete_in:
            self._discrete_inputs_event(self.t0 + tick * self.h)
        return np.array(self._x, dtype=float)

    def ode_load(self, t: float, x, t0: float) -> list:
        """Time, inputs (``w``) and states ``x`` set at ``t`` (``t0`` the step's start);
        the outputs there."""
        self._load(t, x, t0)
        self._pull_outputs()
        return self._y

    def ode_derivatives(self):
        """The derivatives at the point loaded last."""
        if not self._nx:
            return np.zeros(1)
        self._get_dx(self._dxb, self._nx)
        return self._dxv.copy()

    def ode_indicators(self):
        """The event indicators at the point loaded last."""
        return self._indicators() if self._nz else np.zeros(0)

    def ode_next_event(self):
        """The next time event (None: none)."""
        return self._t_event

    def ode_completed(self, t: float) -> bool:
        """After an accepted integrator step (loaded at its end): whether the FMU asks
        for an event (``completedIntegratorStep``)."""
        if not self._needs_completed:
            return False
        enter, terminate = self._fmu.completedIntegratorStep()
        if terminate:
            self._ended(t)
        return bool(enter)

    def ode_event(self, t: float, x, kind: str, t0: float):
        """An event at ``t`` with the states ``x`` (loaded): the FMU's event iteration;
        returns its states after it."""
        self._count_event(t, kind, t0)
        self._load(t, x, t0)
        self._fmu.enterEventMode()
        self._event_iteration(t)
        self._fmu.enterContinuousTimeMode()
        self._t_event = self._next_event
        return self._states()

    def ode_commit(self, x) -> None:
        """The step's end: its states kept, the outputs there already read."""
        self._x = np.asarray(x, dtype=float)
        if self._nz:
            self._z = self._indicators()

    def _start(self) -> None:
        fmu, f = self._fmu, self.file
        self._event_iteration(self.t0, initial=True)
        fmu.enterContinuousTimeMode()
        self._nx, self._nz = f.standard.counts(fmu, f.md)
        self._get_dx = f.standard.derivatives(fmu)
        nx, nz = self._nx, self._nz
        self._xb = (c_double * max(nx, 1))()
        self._dxb = (c_double * max(nx, 1))()
        self._zb = (c_double * max(nz, 1))()
        self._xv = np.ctypeslib.as_array(self._xb)[:nx]
        self._dxv = np.ctypeslib.as_array(self._dxb)[:nx]
        self._zv = np.ctypeslib.as_array(self._zb)[:nz]
        self._x = self._states()
        self._z = self._indicators() if nz else None
        self._h_try = None
        self._t_event = self._next_event  # from the event iteration
        self.events = []          # (time, kind) of every event, in order
        self._last_event = None
        self._split_inputs()
        self._needs_completed = f.standard.needs_completed_step(f.md.modelExchange)

    def _event_iteration(self, t: float, initial: bool = False) -> None:
        fmu, f = self._fmu, self.file
        self._next_event = None
        while True:
            (need, terminate, _, _, defined, t_next) = f.standard.discrete_states(fmu)
            if terminate:
                if initial:  # it never ran: a failed simulation, not a normal end
                    raise SimulationError(self.name, f"{f.path}: the FMU ended the "
                                          f"simulation at initialisation: "
                                          f"{self.last_message()}", time=t,
                                          expected="an FMU that starts")
                self._ended(t)
            if defined:
                self._next_event = t_next
            if not need:
                return

    def _split_inputs(self) -> None:
        """The continuous Real inputs, set in continuous-time mode, apart from the
        discrete ones (discrete Reals, Integers, Booleans), which FMI allows to change in
        event mode only."""
        f = self.file
        vt, rt = f.standard.ctypes()
        ins = self.ports.in_vars
        cont = [i for i in self._in_real if (ins[i].variability or "continuous") == "continuous"]
        self._discrete_in = [i for i in range(len(ins)) if i not in cont]
        self._cont_in = cont
        # an array's elements are consecutive ports on one value reference (FMI 3)
        vrs = list(dict.fromkeys(ins[i].valueReference for i in cont))
        self._vr_cont, self._n_cont = (vt * len(vrs))(*vrs), len(vrs)
        self._nv_cont = len(cont)
        self._buf_cont = (rt * len(cont))()
        self._cont_args = f.standard.real_args(self._fmu.component, self._vr_cont,
                                               self._n_cont, self._buf_cont, self._nv_cont)
        self._discrete_set = [self.w[i] for i in self._discrete_in]

    def _push_continuous(self) -> None:
        if not self._n_cont:
            return
        w = self._win
        self._buf_cont[:] = [w[i] for i in self._cont_in]
        self._c_set(*self._cont_args)

    def _discrete_inputs_event(self, t0: float) -> None:
        """New values of discrete inputs: set in event mode, the FMU's event iteration
        after them (an ``input`` event)."""
        now = [self.w[i] for i in self._discrete_in]
        if now == self._discrete_set:
            return
        fmu = self._fmu
        fmu.setTime(t0)
        fmu.enterEventMode()
        self._win = list(self.w)
        self._push_inputs()
        self._discrete_set = now
        self._count_event(t0, "input", t0)
        self._event_iteration(t0)
        fmu.enterContinuousTimeMode()
        self._x = self._states()
        self._t_event = self._next_event
        if self._nz:
            self._load(t0, self._x, t0)
            self._z = self._indicators()

    def _states(self):
        """The FMU's continuous states; an FMU without any is integrated on one dummy
        state x' = 0 (its time and state events found as for any other), and no FMI
        call is made with a zero size (FMI 3.0 FMUs may refuse one, as fmpy avoids)."""
        if not self._nx:
            return np.zeros(1)
        self._fmu.getContinuousStates(self._xb, self._nx)
        return self._xv.copy()

    def _load(self, t: float, x, t0: float) -> None:
        fmu = self._fmu
        fmu.setTime(t)
        self._win = self.w if self._motion is None else self._motion(self.w, t - t0)
        self._push_continuous()
        if self._nx:
            self._xv[:] = x
            fmu.setContinuousStates(self._xb, self._nx)

    def _rhs(self, t, x, t0):
        self._load(t, x, t0)
        if not self._nx:
            return np.zeros(1)
        self._get_dx(self._dxb, self._nx)
        return self._dxv.copy()

    def _indicators(self):
        self._fmu.getEventIndicators(self._zb, self._nz)
        return self._zv.copy()

    def do_step(self, tick: int, n: int) -> None:
        from fmpy.fmi1 import FMICallException
        try:
            self._integrate(tick, n)
        except FMICallException as exc:
            self._step_failed(exc, self.t0 + tick * self.h)

    def _locate(self, solver, t_prev: float, crossed, t0: float, brentq) -> float:
        """The earliest crossing among the indicators ``crossed`` in (t_prev, solver.t],
        placed where the indicator is in its new domain, at most EVENT_TOL past the
        crossing."""
        dense = solver.dense_output()
        before = self._z

        def z_at(tt):
            self._load(tt, dense(tt), t0)
            return self._indicators()

        first = solver.t
        for i in crossed:
            i = int(i)
            try:
                root = brentq(lambda tt: z_at(tt)[i], t_prev, solver.t, xtol=EVENT_TOL / 4,
                              rtol=4 * np.finfo(float).eps)
            except ValueError:  # the indicator reached zero at the step's end exactly
                root = solver.t
            # brentq may stop a hair before the crossing: step over it, never further
            # than the tolerance (and never past the solver's step)
            lo, hi, step = root, solver.t, EVENT_TOL / 4
            t_new = root
            while not _crossed(before[i:i + 1], z_at(t_new)[i:i + 1]).size:
                lo = t_new
                t_new = min(lo + step, hi)
                step *= 2
                if t_new >= hi:
                    t_new = hi
                    break
            first = min(first, t_new)
        return first

    def _count_event(self, t: float, kind: str, t0: float) -> None:
        """Record an event; refuse an FMU whose events chatter."""
        last = self._last_event
        self.events.append((t, kind))
        self._events_in_step += 1
        if last is not None and t - last < EVENT_TOL and kind != "time":
            raise SimulationError(self.name, f"{self.path}: events chatter, {kind} event "
                                  f"{t - last:.1e} s after the last one", time=t,
                                  expected=f"events at least {EVENT_TOL:g} s apart")
        if self._events_in_step > MAX_EVENTS_PER_STEP:
            raise SimulationError(self.name, f"{self.path}: events chatter, more than "
                                  f"{MAX_EVENTS_PER_STEP} in the step from t = {t0:g} s",
                                  time=t, expected=f"at most {MAX_EVENTS_PER_STEP} events "
                                  "in one communication step")
        self._last_event = t

    def _integrate(self, tick: int, n: int) -> None:
        from scipy.integrate import DOP853
        from scipy.optimize import brentq
        t0, t1 = self.t0 + tick * self.h, self.t0 + (tick + n) * self.h
        self._events_in_step = 0
        if self._discrete_in:
            self._discrete_inputs_event(t0)
        x, t = self._x, t0
        fmu = self._fmu
        if self.feedthrough:  # outputs at the sample instant, from the inputs just set
            self._load(t0, x, t0)
            self._pull_outputs()
        if self._nx == 0 and self._nz == 0 and self._t_event is None:
            t = t1  # nothing to integrate: outputs are functions of time and inputs
        while t < t1:
            t_stop = t1
            if self._t_event is not None and t < self._t_event < t1:
                t_stop = self._t_event
            solver = DOP853(lambda tt, xx: self._rhs(tt, xx, t0), t, x, t_stop,
                            rtol=self.rtol, atol=self.atol,
                            first_step=min(self._h_try or (t_stop - t), t_stop - t))
            event_at, kind = None, None
            while solver.status == "running":
                t_prev = solver.t
                msg = solver.step()
                if solver.status == "failed":
                    raise SimulationError(self.name, f"integration failed: {msg}",
                                          time=solver.t, expected="a successful step")
                self._h_try = getattr(solver, "h_abs", None) or self._h_try
                if self._nz:
                    self._load(solver.t, solver.y, t0)
                    z = self._indicators()
                    crossed = _crossed(self._z, z)
                    if crossed.size:
                        event_at = self._locate(solver, t_prev, crossed, t0, brentq)
                        x, t = solver.dense_output()(event_at), event_at
                        kind = "state"
                        break
                    self._z = z
                if self._needs_completed:
                    self._load(solver.t, solver.y, t0)
                    enter, terminate = fmu.completedIntegratorStep()
                    if terminate:
                        self._ended(solver.t)
                    if enter:
                        event_at = solver.t
                        x, t = solver.y.copy(), solver.t
                        kind = "step"
                        break
            else:
                x, t = solver.y.copy(), solver.t
            if event_at is None and self._t_event is not None and t == self._t_event:
                event_at, kind = t, "time"
            if event_at is not None:
                self._count_event(t, kind, t0)
                self._load(t, x, t0)
                fmu.enterEventMode()
                self._event_iteration(t)
                fmu.enterContinuousTimeMode()
                x = self._states()
                self._t_event = self._next_event
                if self._nz:
                    self._load(t, x, t0)
                    self._z = self._indicators()
                continue
        self._x = np.asarray(x, dtype=float)
        self._load(t1, self._x, t0)
        if self._nz:
            self._z = self._indicators()
        if not self.feedthrough:
            self._pull_outputs()
