"""A Co-Simulation FMU as a component: the FMU integrates itself in ``doStep``.

Each tick costs one call that sets all inputs (at ``set_inputs``), the step, and one call
that gets all outputs. A component without feedthrough (a plant) publishes the outputs
after ``doStep``: the values at the step's end. One with feedthrough (a controller or
sensor that declares its outputs depend on its inputs) publishes the outputs read after
its inputs are set and before ``doStep``: the values at the sample instant, held until the
next (see docs/semantics.md).

A step the FMU refuses (Discard, Error, Fatal) ends the run with a SimulationError that
carries the FMU's last log message; this master does not retry a step with a smaller size.
An FMU that asks to end the simulation (FMI 2: Discard with the Terminated status, FMI 3:
``terminateSimulation``) ends it through :func:`cosim.fmi.instance.end_of_simulation`.
"""

from __future__ import annotations


from cosim.fmi.archive import CS
from cosim.fmi.instance import FMUInstance

__all__ = ["CoSimulationFMU"]


class CoSimulationFMU(FMUInstance):
    """An FMU stepped through its Co-Simulation interface (FMI 2.0 or 3.0).

    Parameters are those of :class:`cosim.fmi.instance.FMUInstance`.
    """

    kind = CS

    def _start(self) -> None:
        from fmpy.fmi1 import FMICallException
        # looked up here, not in every step (an except clause is evaluated only when
        # something is raised)
        self._call_error = FMICallException
        self._do_step_c, self._step_args, self._terminate = \
            self.file.standard.step_call(self._fmu)

    def set_inputs(self, values) -> None:
        self.w = self._win = values
        self._push_inputs()

    def settle(self) -> None:
        """Outputs for the inputs just set, at the start time, without a step (the
        start values the jacobi coupling propagates; FMI allows reading them there)."""
        self._pull_outputs()

    def evaluate(self, tick: int) -> None:
        """Outputs for the inputs just set, at the communication point of ``tick``,
        without a step (FMI allows reading them there): an algebraic loop's iteration."""
        self._pull_outputs()

    def do_step(self, tick: int, n: int) -> None:
        h, t0 = self.h, self.t0
        comp = self._fmu.component
        if self.feedthrough:
            self._pull_outputs()
        if self.clock is None:
            t = t0 + tick * h
            # from a start time the step ends on the grid, t0 + (tick + n) h, as fmpy
            dt = n * h if t0 == 0.0 else (t0 + (tick + n) * h) - t
        else:  # the coupling's arithmetic (jacobi: libcosim's nanoseconds)
            t, dt = self.clock(tick, n)
        try:
            self._do_step_c(comp, t, dt, *self._step_args)
            if self._terminate is not None and self._terminate.value:  # FMI 3's flag
                self._ended(t0 + (tick + n) * h)
        except self._call_error as exc:
            self._refused(exc, tick, n)
        if not self.feedthrough:
            self._pull_outputs()

    def _refused(self, exc, tick: int, n: int):
        if self.file.standard.ended_after_refusal(self._fmu, exc, self._terminate):
            self._ended(self.t0 + (tick + n) * self.h)
        self._step_failed(exc, self.t0 + tick * self.h)
