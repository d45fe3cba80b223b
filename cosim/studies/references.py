"""Reference trajectories for the ball position, as functions of time (s -> m).

Each returns a pair of callables (u_ref(t), v_ref(t)).
"""

from __future__ import annotations

import math

from cosim.blocks.sources import Signal
from cosim.core.errors import ConfigurationError


def step(t0: float, u_from: float, u_to: float, v_from: float, v_to: float):
    return (lambda t: u_to if t >= t0 else u_from), (lambda t: v_to if t >= t0 else v_from)


def sine(amplitude: float, freq_hz: float, axis: str = "v", offset: float = 0.0):
    w = 2 * math.pi * freq_hz
    f = (lambda t: offset + amplitude * math.sin(w * t))
    zero = (lambda t: 0.0)
    return (f, zero) if axis == "u" else (zero, f)


def circle(radius: float, period: float, u_c: float = 0.0, v_c: float = 0.0):
    w = 2 * math.pi / period
    return (lambda t: u_c + radius * math.cos(w * t)), (lambda t: v_c + radius * math.sin(w * t))


def make(spec: dict):
    """Build a reference pair from a plain dict: {"kind": "step"|"sine"|"circle", ...}."""
    kind = spec["kind"]
    args = {k: v for k, v in spec.items() if k != "kind"}
    return BUILDERS[kind](**args)


#: the reference of each kind
BUILDERS = {"step": step, "sine": sine, "circle": circle}

#: per kind, the parameters that place the reference on the plate: what a click on the
#: live view's plate sets (u, v) -- a step's target, a circle's centre, a sine's offset
SET_POINT = {"step": ("u_to", "v_to"), "circle": ("u_c", "v_c"), "sine": ("offset",)}


class Reference(Signal):
    """The scenario's reference as a source (outputs ``u_ref``, ``v_ref``) whose
    parameters can be changed during a run (``set_parameter``, a manipulation): a step's
    ``u_to``, a circle's ``u_c``, ... (``spec`` as :func:`make` takes it)."""

    def __init__(self, name: str, spec: dict):
        self.spec = dict(spec)
        self._initial = dict(spec)
        super().__init__(name, dict(zip(("u_ref", "v_ref"), make(self.spec))))

    def setup(self, h):
        self.spec = dict(self._initial)  # every run starts from the scenario's own
        self._f = list(make(self.spec))
        super().setup(h)

    def set_parameter(self, name: str, value) -> None:
        import inspect
        builder = BUILDERS[self.spec["kind"]]
        numeric = [p for p in inspect.signature(builder).parameters if p != "axis"]
        if name not in numeric:
            raise ConfigurationError(self.name, f"no parameter '{name}' of the "
                                     f"{self.spec['kind']} reference", variable=name,
                                     expected="one of: " + ", ".join(numeric))
        self.spec[name] = float(value)
        self._f = list(make(self.spec))

    def set_point(self, u: float, v: float) -> list[tuple[str, float]]:
        """The manipulations that put this reference at (u, v) on the plate."""
        keys = SET_POINT[self.spec["kind"]]
        if len(keys) == 2:
            return [(f"{self.name}.{keys[0]}", u), (f"{self.name}.{keys[1]}", v)]
        return [(f"{self.name}.{keys[0]}", u if self.spec.get("axis") == "u" else v)]
