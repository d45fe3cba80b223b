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

    # --- the native tick loop (cosim.core.native) -----------------------------------
    def native(self):
        """The step in C: this instance and the functions fmpy loaded, its ports in
        the groups its own step moves them in (FMI 3: Float64 ports only), where fmpy
        logs no calls and the class steps as this one."""
        cls = type(self)
        v = self.file.standard.version[0]
        if (self._fmu is None or self._fmu.fmiCallLogger is not None
                or (v == "3" and (self._in_other or self._out_other))
                or any(getattr(cls, m) is not getattr(CoSimulationFMU, m)
                       for m in ("do_step", "set_inputs", "get_outputs"))):
            return None
        import ctypes
        from cosim.core.component import Native, NativeGroup
        dll = self._fmu.dll
        vt = type(self._vr_in)._type_

        def group(kind, io, vr, nvr, nv, ports, pos=None, lo=0.0, hi=0.0):
            t = "Float64" if kind == "Real" and v == "3" else kind
            name = f"fmi{v}{io}{t}"
            return NativeGroup(kind, name, ctypes.cast(getattr(dll, name),
                                                       ctypes.c_void_p).value,
                               vr, nvr, nv, list(ports), pos, lo, hi)
        ins, outs = [], []
        if self._n_in:
            ins.append(group("Real", "Set", self._vr_in, self._n_in, len(self._buf_in),
                             self._in_real))
        for _, vrs, idx, t in self._in_other:  # FMI 2: Integer (and Enumeration), Boolean
            lo, hi = self._int_range.get(t, (0, 0))
            ins.append(group(t, "Set", (vt * len(vrs))(*vrs), len(vrs), len(vrs), idx,
                             lo=float(lo), hi=float(hi)))
        if self._n_out:
            outs.append(group("Real", "Get", self._vr_out, self._n_out, len(self._buf_out),
                              self._out_real, self._out_where))
        for _, vrs, pos, idx, nv in self._out_other:
            outs.append(group(_type_of(self, idx[0]), "Get", (vt * len(vrs))(*vrs),
                              len(vrs), nv, idx, pos))
        step = ctypes.cast(getattr(dll, f"fmi{v}DoStep"), ctypes.c_void_p).value
        return Native(fmi=int(v), instance=self._fmu.component, step=step, inputs=ins,
                      outputs=outs, terminate=self._terminate)

    def native_outputs(self, y: list) -> None:
        self._y = y

    def native_failed(self, event: str, function: str, status: int, tick: int,
                      n: int) -> None:
        if event == "terminate":  # the step went well and asked to end the simulation
            self._ended(self.t0 + (tick + n) * self.h)
        if event == "step":  # raises: the end it asked for, or the refusal
            self._refused(self._call_error(function=f"fmi{self.file.standard.version[0]}"
                                           "DoStep", status=status), tick, n)
        raise self._call_error(function=function, status=status)

    def _refused(self, exc, tick: int, n: int):
        if self.file.standard.ended_after_refusal(self._fmu, exc, self._terminate):
            self._ended(self.t0 + (tick + n) * self.h)
        self._step_failed(exc, self.t0 + tick * self.h)


def _type_of(fmu: CoSimulationFMU, port: int) -> str:
    """The FMI 2 type an output port is read as (Integer for an Enumeration)."""
    return fmu.file.standard.port_type(fmu.ports.out_vars[port])
