"""The multibody plant against the analytic hierarchy in the scenarios compare-models runs."""

import numpy as np

from cosim.studies.scenarios import SCENARIOS
from cosim.studies.systems import build


UNBOUNDED = {"plate.half_u": float("inf"), "plate.half_v": float("inf")}


def _u(scn, plant, h):
    # a numerical comparison over the whole run: past the rig's edge too
    m, rec = build(SCENARIOS[scn], plant, UNBOUNDED, h=h)
    m.run(SCENARIOS[scn].stop_time)
    return rec.column("u")[:: round(1e-3 / h)]


def test_exudyn_and_full_model_converge_together_on_rentschs_wave():
    """Rentsch's 20 deg two-pulse wave (plate rates up to 5.5 rad/s, u(0) = 0.6 m): the
    two plants of the same physics differ only by the multibody plant's time
    discretisation (generalized-alpha), which is second order in the tick (measured
    9.9e-4 m at 1 ms; 2.0e-3 m before the plant carried the ball over the inputs' plate
    jumps)."""
    d = [np.abs(_u("plate-wave", "exudyn", h) - _u("plate-wave", "full", h)).max()
         for h in (1e-3, 5e-4)]
    assert d[0] < 1.5e-3
    assert 3.5 < d[0] / d[1] < 4.5


def test_exudyn_and_full_model_agree_in_the_lqr_closed_loop():
    m1, r1 = build(SCENARIOS["lqr-step"], "exudyn")
    m2, r2 = build(SCENARIOS["lqr-step"], "full")
    m1.run(5.0)
    m2.run(5.0)
    dev = np.hypot(r1.column("u") - r2.column("u"), r1.column("v") - r2.column("v"))
    assert dev.max() < 2e-6
