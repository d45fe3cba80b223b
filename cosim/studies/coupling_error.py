"""The coupling's own error in compare-models: each scenario's loop on the cheapest
twin of its rolling reference (an analytic plant) at the base step h and at 2h, every
period and delay the same in seconds (:func:`cosim.studies.deviation.coupling_uncertainty`
turns the two records into ``coupling_uncertainty_m``)."""

from __future__ import annotations

from cosim.plants.registry import REGISTRY

__all__ = ["H", "COUPLING_H", "COUPLING_2H", "coupling_twin", "coupling_runs"]


#: the base step of the comparison's runs (s), and the keys of the coupling's own runs
H = 1e-3
COUPLING_H, COUPLING_2H = "coupling:h", "coupling:2h"


def coupling_twin(scn) -> str:
    """The cheapest twin of a scenario's rolling reference, the plant the coupling's own
    error is measured on: the analytic ``full`` (``ker-full`` in Ker's scenarios, the
    nonlinear ``beam`` on the beam)."""
    if scn.family == "ker":
        return "ker-full"
    if scn.family == "open-loop" and REGISTRY[scn.default_plant].input_kind == "beam":
        return "beam"
    return "full"


def coupling_runs(scn, out_a: dict):
    """The twin's records at h and 2h (None where either failed or is missing)."""
    s, twin = scn.name, coupling_twin(scn)
    at_h = out_a.get((s, COUPLING_H)) or out_a.get((s, twin))
    at_2h = out_a.get((s, COUPLING_2H))
    if not all(c is not None and c.ran() for c in (at_h, at_2h)):
        return None
    return at_h.data, at_2h.data
