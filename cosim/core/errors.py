"""Error types of the co-simulation.

Every error names the component, and where it applies the variable, the time and
what was expected, so that the CLI can print it as one line. Configuration errors
(bad input, refused at set-up) exit with status 2, simulation failures with 1.
"""

from __future__ import annotations


class CosimError(Exception):
    """Base of all co-simulation errors; carries the component's name."""

    exit_code = 1
    #: the record of the run it ended (a cosim.core.result.Result), set by the master
    result = None

    def __init__(self, component: str, message: str, *, variable: str | None = None,
                 time: float | None = None, expected: str | None = None):
        self.component = component
        self.variable = variable
        self.time = time
        self.expected = expected
        self.detail = message
        parts = [f"component '{component}'"]
        if variable is not None:
            parts.append(f"variable '{variable}'")
        if time is not None:
            parts.append(f"t={time:.3f} s")
        text = ", ".join(parts) + ": " + message
        if expected is not None:
            text += f" (expected {expected})"
        super().__init__(text)

    def __reduce__(self):
        # keyword-only arguments do not survive pickle's default for exceptions; the
        # error crosses to and from child processes (cosim.core.pipe) as its attributes
        # (its run's record stays behind: it belongs to the process that ran it)
        state = {k: v for k, v in self.__dict__.items() if k != "result"}
        return _rebuild, (type(self), self.args, state)


def _rebuild(cls, args, state):
    exc = cls.__new__(cls)
    Exception.__init__(exc, *args)
    exc.__dict__.update(state)
    return exc


class ConfigurationError(CosimError, ValueError):
    """A scenario, signal, period, delay or file refused at set-up."""

    exit_code = 2


class SimulationError(CosimError, RuntimeError):
    """A component failed during the run (NaN, failed step, ...)."""

    exit_code = 1


class RunEnded(CosimError):
    """A component ended the run itself at ``time`` (an FMU's ``terminateSimulation``):
    a normal end, not a failure. The master stops there and returns its rows with
    ``Result.status == "ended"``; it is raised only out of a component's step."""

    exit_code = 0
    status = "ended"


class Stopped(RunEnded):
    """The user stopped the run (the live view's stop button): a normal end at the tick
    it was asked at, the rows kept, ``Result.status == "stopped"``; raised by an
    observer."""

    status = "stopped"


class Interrupted(SimulationError):
    """The user stopped the run (Ctrl-C): ended like a failure, the rows so far kept."""

    exit_code = 130
    status = "failed"


class SimulationFailed(SimulationError):
    """A study (a sweep point, a comparison) whose run failed; names the model."""


def inputs_refused(component, exc: Exception, time: float) -> SimulationError:
    """The error of ``component`` whose ``set_inputs`` failed at ``time`` with ``exc``
    (an FMU that refused its inputs), named as a failed step is, with the component's
    last message where it keeps one (an FMU's log)."""
    last = getattr(component, "last_message", None)
    said = f": {last()}" if callable(last) else ""
    return SimulationError(component.name, f"setting the inputs failed: {exc}{said}",
                           time=time, expected="inputs the component accepts")
