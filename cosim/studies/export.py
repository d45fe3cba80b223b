"""``ssp export``: a named scenario's closed loop written as an SSP archive.

The scenario's master is built as :func:`cosim.studies.scenarios.build` builds it for a
run, then written by :func:`cosim.ssp.to_ssp` with the scenario's stop time; a component
that is not an FMU is refused by name.
"""

from __future__ import annotations

from cosim.core.errors import ConfigurationError
from cosim.ssp.writer import to_ssp
from cosim.studies import scenarios

__all__ = ["export_scenario"]


def export_scenario(name: str, path, plant: str | None = None, settings: dict | None = None,
                    coupling: str = "feedthrough", h: float = 1e-3, seed: int = 0) -> str:
    """Write scenario ``name`` on ``plant`` as an SSP at ``path``; return the path.

    Raises
    ------
    ConfigurationError
        An unknown scenario, or a component or connection SSP cannot hold (named).
    """
    if name not in scenarios.SCENARIOS:
        raise ConfigurationError("ssp export", f"unknown scenario '{name}'",
                                 variable="scenario",
                                 expected="one of: " + ", ".join(scenarios.SCENARIOS))
    scn = scenarios.SCENARIOS[name]
    master, _ = scenarios.build(scn, plant, settings, h=h, seed=seed)
    master.coupling = coupling
    return to_ssp(master, path, stop_time=scn.stop_time, name=scn.name)
