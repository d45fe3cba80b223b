"""An SSP system as one component: a plant (or any block) made of FMUs.

The system's top-level connectors are the component's ports: its ``input`` connectors
its inputs, its ``output`` connectors its outputs, each fed through the connections inside (with their
transformations). Inside, the system runs on its own master (:func:`load_ssp`) at the
outer base step, tick by tick (:meth:`~cosim.core.master.Master.stepping`): a step of the
component from t_k over n ticks holds its inputs and runs n inner ticks. To the outer
master it is a component without feedthrough: its outputs after the step are the
values at t_{k+n}, as a plant's.

Settings are the top-level parameter connectors by name (``mass``, ``x0``, ...), or
``component.parameter``; an unknown one is refused by :func:`load_ssp`.
"""

from __future__ import annotations

from cosim.core.component import Component
from cosim.core.connection import apply_chain
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.fmi.instance import step_as_plant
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
    coupling, isolate, step_timeout
        As :func:`cosim.ssp.load_ssp` (the coupling inside the system).
    """

    feedthrough = False

    def __init__(self, path, name: str = "plant", settings: dict | None = None,
                 initial_inputs: dict | None = None, coupling: str | None = None,
                 isolate: bool | None = None, step_timeout: float = 10.0):
        self.name, self.path = name, str(path)
        self._settings, self._coupling, self._isolate = dict(settings or {}), coupling, isolate
        self._step_timeout = step_timeout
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
        self._w0 = [float(start.get(n, 0.0)) for n in self.inputs]
        self.w = list(self._w0)
        self._y = [0.0] * len(self.outputs)
        self._steps = None
        self.master = None
        self._build(h=None)  # refuses bad settings now, not at the first run

    def _build(self, h):
        """The system's master at the base step ``h`` (None: the SSD's), its FMUs'
        inputs starting from the initial inputs (an FMU's outputs at t0, a contact
        force, may depend on them)."""
        from cosim.ssp.system import load_ssp
        value = dict(zip(self.inputs, self._w0))
        starts = {dst: apply_chain(mods, value[src]) for src, dst, mods in self._external}
        m = load_ssp(self.path, coupling=self._coupling, h=h,
                     settings={**starts, **self._settings}, isolate=self._isolate,
                     step_timeout=self._step_timeout)
        system = m.ssp
        for c in m.components.values():  # the system is a plant: so are its FMUs
            step_as_plant(c)

        def port(signal, side):
            comp, name = signal.split(".", 1)
            c = m.components[comp]
            return comp, (c.input_index(name) if side == "in" else c.output_index(name))
        # per input the inner inputs it feeds, per output its source: (component, index,
        # modifiers), looked up once, not every tick
        self._in = [[(*port(link.dst, "in"), link.modifiers) for link in system.links
                     if link.external and link.src == n] for n in self.inputs]
        self._out = [(*port(system.outputs[n][0], "out"), system.outputs[n][1])
                     for n in self.outputs]
        self.master = m

    def setup(self, h: float) -> None:
        self.terminate()
        self.h = h
        self.w = list(self._w0)  # every run from the initial inputs
        if self.master.h != h:
            self._build(h)
        self._run = self.master.stepping(self.t0)
        self._steps = self._run.steps()
        next(self._steps)  # set up, outputs of t0 published
        self._push(self.w)
        self._pull()

    def _push(self, values) -> None:
        inb = self._run.input_values
        for value, targets in zip(values, self._in):
            for comp, i, mods in targets:
                inb[comp][i] = apply_chain(mods, float(value))

    def _pull(self) -> None:
        out = self._run.output_values
        self._y = [apply_chain(mods, out[comp][i]) for comp, i, mods in self._out]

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
