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

Time is ``t0 + tick * h``: ``t0`` is the run's start time (0 unless the run says
otherwise), set by the master on every component before ``setup``; a component whose
behaviour depends on the time (an FMU, a source, a function block) reads it.

Optional hooks, declared on :class:`Component` with defaults that do nothing:

    w                        the inputs before the first ``set_inputs`` (None: zeros)
    feedthrough_outputs      the outputs that depend on its inputs of the same instant
                             (an FMU, by its ModelStructure; None: all of them, where
                             ``feedthrough``); one that is feedthrough in part
                             (:func:`partly_feedthrough`) can be stepped as one without
                             (docs/semantics.md, "FMUs")
    settle()                 read the outputs again after its inputs were set, before
                             the first step (the jacobi coupling's start values)
    evaluate(tick)           the outputs for the inputs just set at tick ``tick``,
                             without a step (an algebraic loop's iteration,
                             :mod:`cosim.core.loops`)
    save_state() -> s,       the state, saved and put back (the implicit coupling's
    restore_state(s),        iterated steps, :mod:`cosim.core.implicit`); free_state
    free_state(s)            releases a saved one
    set_parameter(name, v)   change a setting during a run (a manipulation)
    events                   what happened during the run: (time, what, ...) tuples
    clock                    how the run reckons a step's time (None: t0 + tick * h;
                             a component that passes time on, an FMU, uses it)
    native() -> Native,      its step as the native tick loop makes it (an FMU's C
    native_outputs(y),       functions, :mod:`cosim.core.native`); None where it has
    native_failed(...)       none. The outputs read there handed back, and the error
                             of a call that failed there raised as its own step would
    gather(members, periods) a class method, called once per run before the set-ups
                             with the run's components of the class and their periods
                             (ticks): what they must agree on before they start (the
                             child process isolated FMUs share)

A hook is there when a subclass overrides it (:func:`overrides`); the master asks
nothing else of a component.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from cosim.core.errors import ConfigurationError

__all__ = ["Component", "Native", "NativeGroup", "Remote", "partly_feedthrough",
           "overrides"]


def partly_feedthrough(component) -> bool:
    """Whether ``component`` names its ``feedthrough_outputs`` and some outputs are not
    among them (they depend on its state only)."""
    fo = component.feedthrough_outputs
    return fo is not None and len(fo) < len(component.outputs)


def overrides(component, hook: str) -> bool:
    """Whether ``component``'s class overrides the optional ``hook`` of
    :class:`Component` (``settle``, ``evaluate``, ``save_state``, ``set_parameter``)."""
    return getattr(type(component), hook) is not getattr(Component, hook)


@dataclass(frozen=True)
class NativeGroup:
    """Ports moved in one C call (:mod:`cosim.core.native`): ``kind`` "Real", "Integer"
    or "Boolean", the call's ``function`` name and ``address``, its value references
    ``vr`` (a ctypes array) and their counts of references and of values, the port of
    each entry, for outputs each entry's position among the values (None: its own),
    and for integer inputs the range the type holds."""

    kind: str
    function: str
    address: int
    vr: object
    nvr: int
    nv: int
    ports: list
    pos: list | None = None
    lo: float = 0.0
    hi: float = 0.0


@dataclass(frozen=True)
class Native:
    """A component's step in C (:mod:`cosim.core.native`): a Co-Simulation FMU's
    instance, the address of its ``DoStep``, its input and output groups in the order
    its own step calls them (:class:`NativeGroup`), and for FMI 3 the
    ``terminateSimulation`` flag the step writes (a ctypes ``c_bool`` the component
    reads when told the step asked to end)."""

    fmi: int
    instance: int
    step: int
    inputs: list
    outputs: list
    terminate: object = None


@dataclass(frozen=True)
class Remote:
    """A component's step in C in another process (an isolated FMU's child): ``host``
    the component whose process it is, ``slot`` this one's place there. The native loop
    runs there over all of that process's components (:mod:`cosim.core.native`)."""

    host: object
    slot: int


class Component:
    """Base class with the protocol and by-name helpers; subclasses override the calls."""

    name: str = "component"
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    feedthrough: bool = False
    #: the run's start time (s), set by the master before ``setup``
    t0: float = 0.0
    #: the inputs before the first ``set_inputs``, in the order of ``inputs`` (None: 0)
    w: list | None = None
    #: the outputs that depend on the inputs of the same instant (None: not named)
    feedthrough_outputs: frozenset | None = None
    #: (time, what, ...) of what happened during the last run, in order
    events: tuple | list = ()
    #: how a step's time is reckoned, set by the run before ``setup``: None for
    #: ``t0 + tick * h``, else ``clock(tick, n) -> (t, dt)`` (the jacobi coupling's
    #: libcosim arithmetic, :class:`cosim.core.ticks.NanosecondClock`)
    clock = None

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

    # optional hooks (see the module's docstring); a subclass overrides what it has
    def settle(self) -> None:
        """Read the outputs again for the inputs just set, before the first step."""

    def evaluate(self, tick: int) -> None:
        """The outputs for the inputs just set, at tick ``tick``, without a step."""

    def save_state(self):
        """The component's state, to be put back by :meth:`restore_state`."""

    def restore_state(self, state) -> None:
        """Put back a state :meth:`save_state` gave."""

    def free_state(self, state) -> None:
        """Release a saved state (nothing by default)."""

    def set_parameter(self, name: str, value) -> None:
        """Change the setting ``name`` during a run."""
        raise ConfigurationError(self.name, f"cannot set '{name}' during a run",
                                 variable=name, expected="a component with set_parameter")

    def native(self) -> Native | None:
        """The component's step in C, or None (the default): stepped by Python."""
        return None

    @classmethod
    def gather(cls, members: list, periods: dict) -> None:
        """Before a run's set-ups: its components of this class (``members``, in the
        system's order) and their periods in ticks (nothing by default)."""

    def native_outputs(self, y: list) -> None:
        """The outputs the native loop read (what ``get_outputs`` returns next)."""

    def native_failed(self, event: str, function: str, status: int, tick: int,
                      n: int) -> None:
        """Raise what the component's own ``set_inputs`` (``event`` "set") or
        ``do_step`` ("get", "step", "terminate") raises where its call ``function``
        returned ``status`` in the native loop."""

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
