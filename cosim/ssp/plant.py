"""An SSP system as one component: a plant (or any block) made of FMUs.

The system's top-level connectors are the component's ports: its ``input`` connectors
its inputs (``alpha``, ``alpha_dot``, ... for a plate plant), its ``output`` connectors
its outputs (``u``, ``v``, ...), each fed through the connections inside (with their
transformations). Inside, the system runs on its own master (:func:`load_ssp`) at the
outer base step, tick by tick (:meth:`~cosim.core.master.Master.steps`): a step of the
component from t_k over n ticks holds its inputs and runs n inner ticks. To the outer
master it is a component without feedthrough: its outputs after the step are the
values at t_{k+n}, as a plant's.

Settings are the top-level parameter connectors by name (``ball.m``, ``u0``, ...), or
``component.parameter``; an unknown one is refused by :func:`load_ssp`.
"""

from __future__ import annotations

from cosim.core.component import Component
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.ssp.reader import SSPError, read_ssp

__all__ = ["SystemComponent", "is_ssp"]


def is_ssp(kind: str) -> bool:
    """Whether a plant name is an SSP file (``.ssp`` archive or ``.ssd``)."""
    return isinstance(kind, str) and kind.endswith((".ssp", ".ssd"))


class SystemComponent(Component):
    """The SSP at ``path`` as a component named ``name`` (see the module's docstring).

    Parameters
    ----------
    path : str
        ``.ssp``, ``.ssd`` or a folder holding one.
    name : str
        The component's name.
    settings : dict, optional
        Top-level parameter connectors (or ``component.parameter``) by name.
    initial_inputs : dict, optional
        The inputs at t = 0, by connector name.
    coupling, isolate
        As :func:`cosim.ssp.load_ssp` (the coupling inside the system).
    """

    feedthrough = False

    def __init__(self, path, name: str = "plant", settings: dict | None = None,
                 initial_inputs: dict | None = None, coupling: str | None = None,
                 isolate: bool | None = None):
        self.name, self.path = name, str(path)
        self._settings, self._coupling, self._isolate = dict(settings or {}), coupling, isolate
        system = read_ssp(self.path)  # checked now, before any FMU is loaded
        self._external = [(link.src, link.dst, link.modifiers) for link in system.links
                          if link.external]
        self.inputs = tuple(n for n, c in system.connectors.items() if c.kind == "input")
        self.outputs = tuple(n for n, c in system.connectors.items()
                             if c.kind == "output" and n in system.outputs)
        missing = [n for n, c in system.connectors.items()
                   if c.kind == "output" and n not in system.outputs]
        if missing:
            raise SSPError(system.file, f"connector '{missing[0]}'", "the top-level output "
                           "is fed by no component", expected="a connection from a "
                           "component's output")
        if not self.outputs:
            raise SSPError(system.file, "connectors", "the system has no top-level output",
                           expected="output connectors on the top-level system")
        start = dict(initial_inputs or {})
        for n in start:
            if n not in self.inputs:
                raise ConfigurationError(name, f"no input '{n}'", variable=n,
                                         expected="one of: " + ", ".join(self.inputs))
        self.w = [float(start.get(n, 0.0)) for n in self.inputs]
        self._y = [0.0] * len(self.outputs)
        self._steps = None
        self.master = None
        self._build(h=None)  # refuses bad settings now, not at the first run

    def _build(self, h):
        from cosim.ssp.system import load_ssp
        # the inputs at t0 are start values of the inputs they feed (an FMU's outputs at
        # t0, a contact force, may depend on them)
        value = dict(zip(self.inputs, self.w))
        starts = {}
        for src, dst, mods in self._external:
            v = float(value[src])
            for mod in mods:
                v = mod.apply(v)
            starts[dst] = v
        m = load_ssp(self.path, coupling=self._coupling, h=h,
                     settings={**starts, **self._settings}, isolate=self._isolate)
        system = m.ssp
        self._in = [[(link.dst.split(".", 1), link.modifiers) for link in system.links
                     if link.external and link.src == n] for n in self.inputs]
        self._out = [(system.outputs[n][0].split(".", 1), system.outputs[n][1])
                     for n in self.outputs]
        self.master = m
        return m

    def setup(self, h: float) -> None:
        self.terminate()
        self.h = h
        m = self._build(h)
        self._steps = m.steps(self.t0)
        next(self._steps)  # set up, outputs of t0 published
        self._push(self.w)
        self._pull()

    def _push(self, values) -> None:
        inb = self.master.input_values
        for value, targets in zip(values, self._in):
            for (comp, port), mods in targets:
                v = float(value)
                for mod in mods:
                    v = mod.apply(v)
                inb[comp][self.master.components[comp].input_index(port)] = v

    def _pull(self) -> None:
        out = self.master.output_values
        y = []
        for (comp, port), mods in self._out:
            v = out[comp][self.master.components[comp].output_index(port)]
            for mod in mods:
                v = mod.apply(v)
            y.append(v)
        self._y = y

    def set_inputs(self, values) -> None:
        self.w = list(values)
        self._push(self.w)

    def do_step(self, tick: int, n: int) -> None:
        try:
            for _ in range(n):
                next(self._steps)
        except StopIteration:  # a component inside ended the system's run
            raise SimulationError(self.name, f"{self.path}: the system ended its run",
                                  time=self.t0 + tick * self.h) from None
        self._pull()

    def get_outputs(self):
        return self._y

    def terminate(self) -> None:
        if self._steps is not None:
            steps, self._steps = self._steps, None
            steps.close()
