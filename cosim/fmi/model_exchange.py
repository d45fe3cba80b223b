"""A Model Exchange FMU as a component: the master's side integrates it.

The FMU's derivatives are integrated by scipy's DOP853 (tight tolerances by default),
step by step inside each communication step; its event indicators are watched after
every solver step and a sign change is located on the solver's dense output (brentq),
then handled by the FMU's event iteration, as are time events and the steps after which
the FMU asks for one (``completedIntegratorStep``). Each instance integrates alone with
its inputs as delivered at the step's start, so several connected Model Exchange FMUs
are stepped like any other components.

Inputs are held over the step, except a kinematic triple (inputs named ``X``, ``X_dot``,
``X_ddot`` under our names): it is extrapolated by :func:`cosim.core.motion.extrapolate`,
the rule every kinematic plant uses. A component with feedthrough publishes its outputs
at the step's start (with the inputs just set), one without at its end.
"""

from __future__ import annotations

from ctypes import c_double

from cosim.core.errors import ConfigurationError, SimulationError
from cosim.core.motion import extrapolate
from cosim.fmi.archive import ME
from cosim.fmi.instance import FMUInstance

__all__ = ["ModelExchangeFMU", "kinematic_triples"]


def kinematic_triples(names) -> list[tuple[int, int, int]]:
    """Index triples (X, X_dot, X_ddot) among port names."""
    idx = {n: i for i, n in enumerate(names)}
    return [(idx[n], idx[n + "_dot"], idx[n + "_ddot"]) for n in names
            if n + "_dot" in idx and n + "_ddot" in idx]


class ModelExchangeFMU(FMUInstance):
    """An FMU integrated through its Model Exchange interface (FMI 2.0 or 3.0).

    Parameters
    ----------
    rtol, atol : float
        DOP853's tolerances (default 1e-10, 1e-12).
    **kw
        Those of :class:`cosim.fmi.instance.FMUInstance`.
    """

    kind = ME

    def __init__(self, file, name: str, *, rtol: float = 1e-10, atol: float = 1e-12, **kw):
        super().__init__(file, name, **kw)
        self.rtol, self.atol = float(rtol), float(atol)
        self.triples = kinematic_triples(self.inputs)

    def set_inputs(self, values) -> None:
        self.w = list(values)

    def _start(self) -> None:
        import numpy as np
        fmu, f = self._fmu, self.file
        self._event_iteration(0.0, initial=True)
        fmu.enterContinuousTimeMode()
        if f.fmi3:
            self._nx = fmu.getNumberOfContinuousStates()
            self._nz = fmu.getNumberOfEventIndicators()
            self._get_dx = fmu.getContinuousStateDerivatives
        else:
            self._nx = f.md.numberOfContinuousStates
            self._nz = f.md.numberOfEventIndicators
            self._get_dx = fmu.getDerivatives
        nx, nz = self._nx, self._nz
        self._xb = (c_double * max(nx, 1))()
        self._dxb = (c_double * max(nx, 1))()
        self._zb = (c_double * max(nz, 1))()
        self._xv = np.ctypeslib.as_array(self._xb)[:nx]
        self._dxv = np.ctypeslib.as_array(self._dxb)[:nx]
        self._zv = np.ctypeslib.as_array(self._zb)[:nz]
        fmu.getContinuousStates(self._xb, nx)
        self._x = self._xv.copy()
        self._z = self._indicators() if nz else None
        self._h_try = None
        self._t_event = self._next_event  # from the event iteration
        me = f.md.modelExchange
        if f.fmi3:
            self._needs_completed = bool(getattr(me, "needsCompletedIntegratorStep", True))
        else:
            self._needs_completed = not getattr(me, "completedIntegratorStepNotNeeded", False)

    def _event_iteration(self, t: float, initial: bool = False) -> None:
        fmu, f = self._fmu, self.file
        self._next_event = None
        while True:
            if f.fmi3:
                (need, terminate, _, _, defined, t_next) = fmu.updateDiscreteStates()
            else:
                (need, terminate, _, _, defined, t_next) = fmu.newDiscreteStates()
            if terminate:
                if initial:
                    raise ConfigurationError(self.name, f"{f.path}: the FMU ended the "
                                             f"simulation at initialisation: "
                                             f"{self.last_message()}", variable="initial",
                                             expected="a state the FMU accepts")
                self._ended(t)
            if defined:
                self._next_event = t_next
            if not need:
                return

    def _load(self, t: float, x, t0: float) -> None:
        fmu = self._fmu
        fmu.setTime(t)
        self._win = extrapolate(self.w, self.triples, t - t0)
        self._push_inputs()
        self._xv[:] = x
        fmu.setContinuousStates(self._xb, self._nx)

    def _rhs(self, t, x, t0):
        self._load(t, x, t0)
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
            self._step_failed(exc, tick * self.h)

    def _integrate(self, tick: int, n: int) -> None:
        import numpy as np
        from scipy.integrate import DOP853
        from scipy.optimize import brentq
        t0, t1 = tick * self.h, (tick + n) * self.h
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
            event_at = None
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
                    crossed = np.flatnonzero(np.sign(z) != np.sign(self._z))
                    if crossed.size:
                        dense = solver.dense_output()

                        def zi(tt, i):
                            self._load(tt, dense(tt), t0)
                            return self._indicators()[i]
                        roots = []
                        for i in crossed:
                            try:
                                roots.append(brentq(zi, t_prev, solver.t, args=(int(i),),
                                                    xtol=1e-12, rtol=1e-14))
                            except ValueError:  # touched zero without a sign change
                                roots.append(solver.t)
                        event_at = min(roots)
                        x = dense(event_at)
                        t = event_at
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
                        break
            else:
                x, t = solver.y.copy(), solver.t
            if event_at is not None or (self._t_event is not None and t == self._t_event):
                self._load(t, x, t0)
                fmu.enterEventMode()
                self._event_iteration(t)
                fmu.enterContinuousTimeMode()
                fmu.getContinuousStates(self._xb, self._nx)
                x = self._xv.copy()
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
