"""The three protocols a master runs, in one place (libcosim's slave, observer and
manipulator interfaces).

- :class:`~cosim.core.component.Component` (the base class in
  :mod:`cosim.core.component`): what is stepped, five calls and the optional hooks
  listed there.
- :class:`Observer`: reads a run, never writes it (:class:`cosim.core.observers.Recorder`,
  the live view, a pacer).
- :class:`Manipulator`: changes settings at the start of a tick
  (:class:`cosim.core.manipulation.Schedule`, the live view's clicks).

An observer or a manipulator needs no base class: anything with these calls will do
(``typing.Protocol``); ``isinstance(x, Observer)`` checks the calls are there.
"""

from __future__ import annotations

from typing import Iterable, Protocol, runtime_checkable

from cosim.core.component import Component

__all__ = ["Component", "Observer", "Manipulator"]


@runtime_checkable
class Observer(Protocol):
    """Reads a run: ``start`` before the first tick, ``observe`` at every tick after
    the components due at it have sampled, ``finish`` once at the end (also after a
    failure).

    ``start`` gets the run (:class:`cosim.core.run.Run`): its ``components``,
    ``connections``, ``period``, ``h``, ``t0``, and ``output_values`` /
    ``input_values``, the tables of the values of the current tick, read only. An
    observer may end the run by raising :class:`cosim.core.errors.RunEnded` from
    ``observe``.
    """

    def start(self, run, n_end: int | None) -> None: ...

    def observe(self, tick: int) -> None: ...

    def finish(self, tick: int) -> None: ...


@runtime_checkable
class Manipulator(Protocol):
    """Changes settings during a run: ``due(tick)`` returns the ``(input, value)``
    pairs (``input`` = ``"component.name"``) applied at the start of ``tick``, before
    anything samples, as ``component.set_parameter(name, value)``."""

    def due(self, tick: int) -> Iterable[tuple[str, float]]: ...
