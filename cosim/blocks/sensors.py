"""Sensors as sampled components; their imperfections are connection modifiers.

:class:`Sampler` samples its inputs at its period and holds them (feedthrough). The
noise, quantisation and delay of a real sensor are put on the connections into and out
of it (cosim.core.connection), never inside the model. :func:`camera` and
:func:`touch_panel` wire the presets of the seeds:

* Rentsch §2.3 camera: synchronous 250 ms, or asynchronous 200 ms with about 70 ms of
  processing delay; 2 mm standard deviation of the position (§4.4, Fig 4.26), pixel
  quantisation (``pixel`` m per pixel).
* Ker eq 2 touch panel: 10 ms, 0.1 mm resolution.
"""

from __future__ import annotations

from cosim.core.component import Component
from cosim.core.connection import GaussianNoise, Quantize

__all__ = ["Sampler", "attach_sampler", "camera", "touch_panel"]


class Sampler(Component):
    """Samples its inputs at its period and holds them; its outputs are named as its
    inputs."""

    feedthrough = True

    def __init__(self, name: str, signals: tuple[str, ...]):
        self.name = name
        self.inputs = tuple(signals)
        self.outputs = tuple(signals)
        self.w = [0.0] * len(signals)
        self._y = list(self.w)

    def setup(self, h):
        self.h = h
        self.w = [0.0] * len(self.inputs)
        self._y = list(self.w)

    def set_inputs(self, values):
        self.w = list(values)

    def do_step(self, tick, n):
        self._y = list(self.w)

    def get_outputs(self):
        return self._y


def _modifiers(sigma: float, resolution: float):
    mods = []
    if sigma > 0:
        mods.append(GaussianNoise(sigma))
    if resolution > 0:
        mods.append(Quantize(resolution))
    return mods


def attach_sampler(master, name: str, sources: dict[str, str], period: float,
                   sigma: float = 0.0, resolution: float = 0.0) -> Sampler:
    """Add a Sampler measuring ``sources`` (port -> "comp.port") every ``period`` seconds,
    with noise of standard deviation ``sigma`` and quantisation ``resolution`` on the
    connections into it."""
    s = master.add(Sampler(name, tuple(sources)), period=period)
    for port, src in sources.items():
        master.connect(src, f"{name}.{port}", modifiers=_modifiers(sigma, resolution))
    return s


def camera(master, plant: str = "plant", period: float = 0.25, sigma: float = 0.002,
           pixel: float = 0.0, name: str = "camera") -> Sampler:
    """Add Rentsch's camera (§2.3, §4.4): the ball position sampled every ``period``.

    Parameters
    ----------
    master : Master
        The system to add it to; ``plant`` must be in it already.
    plant : str
        Component whose outputs ``u``, ``v`` are measured.
    period : float
        Frame period (s): 0.25 synchronous, 0.2 asynchronous in the seeds.
    sigma : float
        Standard deviation of the position noise (m; 2 mm in §4.4).
    pixel : float
        Quantisation step (m per pixel; 0: none).
    name : str
        Component name; its outputs are ``NAME.u``, ``NAME.v``.

    Returns
    -------
    Sampler

    Examples
    --------
    >>> import cosim
    >>> m = cosim.Master()
    >>> p = m.add(cosim.plant("full"))
    >>> cam = cosim.camera(m, period=0.2, sigma=0.002, pixel=0.001)
    >>> cam.outputs
    ('u', 'v')
    """
    return attach_sampler(master, name, {"u": f"{plant}.u", "v": f"{plant}.v"}, period,
                          sigma, pixel)


def touch_panel(master, plant: str = "plant", period: float = 0.01, resolution: float = 1e-4,
                sigma: float = 0.0, name: str = "touch") -> Sampler:
    """Add Ker's touch panel (eq 2): the ball position every 10 ms at 0.1 mm resolution.

    Parameters
    ----------
    master : Master
        The system to add it to; ``plant`` must be in it already.
    plant : str
        Component whose outputs ``u``, ``v`` are measured.
    period : float
        Sample period (s).
    resolution : float
        Quantisation step (m).
    sigma : float
        Standard deviation of added noise (m).
    name : str
        Component name.

    Returns
    -------
    Sampler
    """
    return attach_sampler(master, name, {"u": f"{plant}.u", "v": f"{plant}.v"}, period,
                          sigma, resolution)
