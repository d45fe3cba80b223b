"""FMI 2.0 and FMI 3.0 as two adapters over one version-neutral instance.

Where the two standards differ for this package -- fmpy's classes and callbacks, the C
types of the value references and Reals, the trailing ``nValues`` of FMI 3's array-aware
calls, Configuration Mode, the start time, ``doStep``'s arguments and how an FMU says it
ended the simulation, the Model Exchange calls -- :class:`FMI2` and :class:`FMI3` each
say it once. :class:`~cosim.fmi.archive.FMUFile` chooses one by the model description's
``fmiVersion`` (``file.standard``); :mod:`cosim.fmi.instance`,
:mod:`cosim.fmi.cosim_slave` and :mod:`cosim.fmi.model_exchange` ask it, and branch on
no version (as FMPy's per-version classes and the Reference-FMUs' shared core do).
"""

from __future__ import annotations

from ctypes import byref

__all__ = ["Standard", "FMI2", "FMI3", "standard_of", "fmi2_logger", "register_log_target",
           "unregister_log_target"]


class Standard:
    """The protocol of an adapter (see the module's docstring)."""

    #: the FMI version this adapter speaks ("2.0" or "3.0")
    version: str
    #: fmpy's suffix of the Real accessors (``setReal`` / ``setFloat64``)
    real: str
    #: the name of the Co-Simulation step, for messages
    step_function: str

    def port_type(self, var) -> str | None:
        """fmpy's set/get suffix for a port variable (``setReal``, ``setInt32``, ...),
        or None for a type that cannot be a port (String, Binary, Clock)."""
        raise NotImplementedError

    def vr_space(self, var) -> str:
        """The space a value reference is unique in."""
        raise NotImplementedError

    def platform(self) -> str:
        """The binaries folder of this machine."""
        raise NotImplementedError

    def arrays(self) -> bool:
        """Whether variables may be arrays."""
        return False

    def instantiate_function(self, me: bool) -> str:
        raise NotImplementedError

    def ctypes(self):
        """(value reference type, Real type) of the C calls."""
        raise NotImplementedError

    def real_functions(self, fmu):
        """``(set, get)``: fmpy's raw C calls of the Reals."""
        raise NotImplementedError

    def real_args(self, component, vrs, n: int, buf, nv: int) -> tuple:
        """The arguments of a raw Real call on ``n`` value references ``vrs`` and the
        buffer ``buf`` of ``nv`` values, made once and passed as they are at every
        step."""
        raise NotImplementedError

    def configure(self, fmu, structural, set_value) -> set:
        """Set the structural parameters where the standard wants them before the rest;
        returns the names it set."""
        raise NotImplementedError

    def make(self, kw: dict, me: bool, instance):
        """fmpy's object for the FMU and the call that instantiates it."""
        raise NotImplementedError

    def begin(self, fmu, t0: float) -> None:
        """What comes before the settings (FMI 2's experiment set-up)."""

    def enter_initialization(self, fmu, t0: float) -> None:
        raise NotImplementedError

    # Co-Simulation
    def step_call(self, fmu):
        """``(doStep, extra arguments after (component, t, dt), terminate flag or
        None)``."""
        raise NotImplementedError

    def ended_after_refusal(self, fmu, exc, flag) -> bool:
        """Whether a refused step was the FMU ending the simulation."""
        raise NotImplementedError

    # Model Exchange
    def counts(self, fmu, md) -> tuple[int, int]:
        """(continuous states, event indicators)."""
        raise NotImplementedError

    def derivatives(self, fmu):
        raise NotImplementedError

    def discrete_states(self, fmu):
        """The event iteration's update: (need, terminate, _, _, defined, t_next)."""
        raise NotImplementedError

    def needs_completed_step(self, me) -> bool:
        raise NotImplementedError


class FMI2(Standard):
    version = "2.0"
    real = "Real"
    step_function = "fmi2DoStep"

    def port_type(self, var) -> str | None:
        t = var.type
        if t in ("Real", "Integer", "Boolean"):
            return t
        return "Integer" if t == "Enumeration" else None

    def vr_space(self, var) -> str:
        # FMI 2.0 numbers value references per base type
        return "Integer" if var.type == "Enumeration" else var.type

    def platform(self) -> str:
        import fmpy
        return fmpy.platform

    def instantiate_function(self, me: bool) -> str:
        return "fmi2Instantiate"

    def ctypes(self):
        from fmpy import fmi2
        return fmi2.fmi2ValueReference, fmi2.fmi2Real

    def real_functions(self, fmu):
        return fmu.fmi2SetReal, fmu.fmi2GetReal

    def real_args(self, component, vrs, n: int, buf, nv: int) -> tuple:
        return component, vrs, n, buf

    def make(self, kw: dict, me: bool, instance):
        from fmpy import calloc, fmi2, free
        fmu = (fmi2.FMU2Model if me else fmi2.FMU2Slave)(**kw)
        cb = fmi2.fmi2CallbackFunctions()
        cb.logger = fmi2_logger()
        cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(free)
        instance._env = register_log_target(instance)
        cb.componentEnvironment = instance._env
        try:
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(byref(cb))  # formats the FMU's printf-style messages
        except Exception:  # pragma: no cover - the proxy is part of fmpy's wheels
            pass
        instance._callbacks = cb
        return fmu, lambda: fmu.instantiate(callbacks=cb)

    def configure(self, fmu, structural, set_value) -> set:
        return set()  # set with the others, in their order

    def begin(self, fmu, t0: float) -> None:
        fmu.setupExperiment(startTime=t0)

    def enter_initialization(self, fmu, t0: float) -> None:
        fmu.enterInitializationMode()

    def step_call(self, fmu):
        return fmu.fmi2DoStep, (1,), None

    def ended_after_refusal(self, fmu, exc, flag) -> bool:
        from fmpy import fmi2
        if exc.status != fmi2.fmi2Discard:
            return False
        try:
            return bool(fmu.getBooleanStatus(fmi2.fmi2Terminated))
        except Exception:  # the status is optional: no answer means "not ended"
            return False

    def counts(self, fmu, md) -> tuple[int, int]:
        return md.numberOfContinuousStates, md.numberOfEventIndicators

    def derivatives(self, fmu):
        return fmu.getDerivatives

    def discrete_states(self, fmu):
        return fmu.newDiscreteStates()

    def needs_completed_step(self, me) -> bool:
        return not getattr(me, "completedIntegratorStepNotNeeded", False)


class FMI3(Standard):
    version = "3.0"
    real = "Float64"
    step_function = "fmi3DoStep"
    #: the types a port may have
    PORT_TYPES = ("Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32",
                  "UInt32", "Int64", "UInt64", "Boolean")

    def port_type(self, var) -> str | None:
        if var.type == "Enumeration":
            return "Int64"  # FMI 3.0 enumerations are Int64 at the API
        return var.type if var.type in self.PORT_TYPES else None

    def vr_space(self, var) -> str:
        return ""  # FMI 3.0 numbers value references across all variables

    def platform(self) -> str:
        import fmpy
        return fmpy.platform_tuple

    def arrays(self) -> bool:
        return True

    def instantiate_function(self, me: bool) -> str:
        return "fmi3Instantiate" + ("ModelExchange" if me else "CoSimulation")

    def ctypes(self):
        from fmpy import fmi3
        return fmi3.fmi3ValueReference, fmi3.fmi3Float64

    def real_functions(self, fmu):
        return fmu.fmi3SetFloat64, fmu.fmi3GetFloat64

    def real_args(self, component, vrs, n: int, buf, nv: int) -> tuple:
        return component, vrs, n, buf, nv  # nValues: an array counts its elements

    def make(self, kw: dict, me: bool, instance):
        from fmpy import fmi3
        fmu = (fmi3.FMU3Model if me else fmi3.FMU3Slave)(**kw)

        def log3(env, status, category, message):
            instance.on_log(status, category, message)
        return fmu, lambda: fmu.instantiate(logMessage=log3)

    def configure(self, fmu, structural, set_value) -> set:
        if structural:  # FMI 3 sets them in Configuration Mode, before the rest
            fmu.enterConfigurationMode()
            for var, val in structural:
                set_value(var.name, val)
            fmu.exitConfigurationMode()
        return {var.name for var, _ in structural}

    def enter_initialization(self, fmu, t0: float) -> None:
        fmu.enterInitializationMode(startTime=t0)

    def step_call(self, fmu):
        from fmpy import fmi3
        flags = [fmi3.fmi3Boolean() for _ in range(3)]
        t_last = fmi3.fmi3Float64()
        extra = (fmi3.fmi3Boolean(True),) + tuple(byref(b) for b in flags) + (byref(t_last),)
        # flags: eventHandlingNeeded, terminateSimulation, earlyReturn
        return fmu.fmi3DoStep, extra, flags[1]

    def ended_after_refusal(self, fmu, exc, flag) -> bool:
        return bool(flag.value)

    def counts(self, fmu, md) -> tuple[int, int]:
        return fmu.getNumberOfContinuousStates(), fmu.getNumberOfEventIndicators()

    def derivatives(self, fmu):
        return fmu.getContinuousStateDerivatives

    def discrete_states(self, fmu):
        return fmu.updateDiscreteStates()

    def needs_completed_step(self, me) -> bool:
        return bool(getattr(me, "needsCompletedIntegratorStep", True))


def standard_of(version: str) -> Standard:
    """The adapter of an FMU of ``fmiVersion`` ``version`` (2.0, or 3.x)."""
    return FMI3() if version.startswith("3.") else FMI2()


# FMI 2 loggers are variadic; fmpy formats the messages in a native proxy that forwards to
# ONE process-wide Python callback (the last one given to addLoggerProxy). So there is one
# logger for all instances, never freed, that finds the instance by its environment
# pointer and passes any other FMU's messages on to fmpy's default printer.
_LOG_TARGETS: dict = {}
_LOG_IDS = iter(range(1, 1 << 62))
_FMI2_LOGGER = None


def _dispatch_fmi2_log(env, instance, status, category, message):
    target = _LOG_TARGETS.get(env)
    if target is not None:
        target.on_log(status, category, message)
    else:
        from fmpy.fmi1 import printLogMessage
        printLogMessage(env, instance, status, category, message)


def fmi2_logger():
    """The process-wide FMI 2 logger callback (made once, kept alive for the process)."""
    global _FMI2_LOGGER
    if _FMI2_LOGGER is None:
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE
        _FMI2_LOGGER = fmi2CallbackLoggerTYPE(_dispatch_fmi2_log)
    return _FMI2_LOGGER


def register_log_target(target) -> int:
    """An environment pointer value whose FMI 2 messages go to ``target.on_log``."""
    env = next(_LOG_IDS)
    _LOG_TARGETS[env] = target
    return env


def unregister_log_target(env) -> None:
    _LOG_TARGETS.pop(env, None)
