"""``ssp export``: a named scenario's closed loop written as an SSP archive.

The scenario's master is built as :func:`cosim.studies.systems.build` builds it for a
run; then each of the seeds' Python blocks is replaced by its C twin, built as an FMU by
:mod:`cosim.models.fmu.build` from ``models/fmu`` (:func:`fmu_loop`): the reference source
(``ref_step``, ``ref_sine``, ``ref_circle``), the LQR state feedback
(``state_feedback``, the design's gains as parameters) and the plate servo (``servo``).
The plant must be an FMU already (``fmu:reduced``, a user's FMU). A component with no
C twin (an observer-based or backstepping controller, a camera with noise) or a delay on
a connection is refused, naming it. :func:`cosim.ssp.to_ssp` writes the result.
"""

from __future__ import annotations

from cosim.blocks.servo import PlateServo
from cosim.blocks.sources import Signal
from cosim.controllers.state_feedback import StateFeedback
from cosim.core.errors import ConfigurationError
from cosim.core.master import Master
from cosim.ssp.writer import fmu_of, to_ssp
from cosim.studies import scenarios, systems

__all__ = ["export_scenario", "fmu_loop"]

#: the reference kinds of the scenarios and the FMU of each
_REFERENCE_FMUS = {"step": "ref_step", "sine": "ref_sine", "circle": "ref_circle"}


def _reference_settings(spec: dict) -> dict:
    out = {k: v for k, v in spec.items() if k != "kind"}
    if spec["kind"] == "sine":
        out["axis_u"] = out.pop("axis", "v") == "u"
    return out


def _twin(c, scn, h: float, version: str):
    """The FMU twin of one of the scenario's components (the component itself if it is
    an FMU already)."""
    from cosim.fmi import fmu
    from cosim.models.fmu.build import build
    if fmu_of(c) is not None:
        return c
    if isinstance(c, Signal) and c.name == "reference":
        spec = getattr(c, "spec", scn.reference)
        return fmu(build(_REFERENCE_FMUS[spec["kind"]], version).path, name=c.name,
                   settings=_reference_settings(spec))
    if type(c) is StateFeedback:
        (ku1, ku2), (kv1, kv2) = c.K_u, c.K_v
        return fmu(build("state_feedback", version).path, name=c.name, settings={
            "K_u1": ku1, "K_u2": ku2, "k0_u": c.k0_u, "K_v1": kv1, "K_v2": kv2,
            "k0_v": c.k0_v})
    if type(c) is PlateServo:
        return systems.servo_twin(c, h, version)
    raise ConfigurationError(c.name, f"is a {type(c).__name__}, which has no FMU twin",
                             variable="component", expected="the reference, the LQR state "
                             "feedback, the servo and an FMU plant (scenarios without a "
                             "camera, an observer or a backstepping controller)")


def fmu_loop(name: str, plant: str | None = None, settings: dict | None = None,
             h: float = 1e-3, seed: int = 0, version: str = "2.0") -> Master:
    """Scenario ``name``'s loop with every component an FMU (see the module's docstring).

    Raises
    ------
    ConfigurationError
        An unknown scenario, a component without an FMU twin (named).
    """
    if name not in scenarios.SCENARIOS:
        raise ConfigurationError("ssp export", f"unknown scenario '{name}'",
                                 variable="scenario",
                                 expected="one of: " + ", ".join(scenarios.SCENARIOS))
    scn = scenarios.SCENARIOS[name]
    built, _ = systems.build(scn, plant, settings, h=h, seed=seed)
    m = Master(h=built.h, seed=seed, coupling=built.coupling)
    for cname, c in built.components.items():
        m.add(_twin(c, scn, built.h, version), period=built.period[cname] * built.h)
    for conn in built.connections:
        src = f"{conn.src.name}.{conn.src.outputs[conn.src_port]}"
        dst = f"{conn.dst.name}.{conn.dst.inputs[conn.dst_port]}"
        m.connect(src, dst, delay=conn.delay * built.h, modifiers=conn.modifiers)
    m.stop_time = scn.stop_time
    return m


def export_scenario(name: str, path, plant: str | None = None, settings: dict | None = None,
                    coupling: str = "feedthrough", h: float = 1e-3, seed: int = 0) -> str:
    """Write scenario ``name`` on ``plant`` as an SSP at ``path``; return the path.

    Raises
    ------
    ConfigurationError
        An unknown scenario, or a component or connection SSP cannot hold (named).
    """
    m = fmu_loop(name, plant, settings, h=h, seed=seed)
    m.coupling = coupling
    return to_ssp(m, path, stop_time=m.stop_time, name=name)
