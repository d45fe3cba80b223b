"""Every analytic plant (cosim/models) also as an FMU built from C (models/fmu): each the
C twin of its Python form, equal to it on the seeds' experiments.

The Python plants integrate with classic RK4 at ``substeps`` per tick, the FMUs at
``rk4.h_max`` (set here through the same ``substeps`` setting), with the same plate
motion inside a step; the C is written term for term in the Python's order and built
with -ffp-contract=off, so in Co-Simulation the two agree to round-off, and in Model
Exchange (the master's integrator on the FMU's derivatives) to its round-off too.
"""

from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.models.fmu import build as fmu_build
from cosim.plants import registry
from cosim.plants.fmu_plants import BUILT, PREFIXES

#: (plant, scenario, settings): Rentsch §4.1's open-loop experiments on the plate and the
#: beam, his §4.2 LQR loop, Ker's backstepping loop, each cut to its first seconds
CASES = [
    ("full", "plate-wave", {"omega_w0": 0.3}),
    ("full", "lqr-step", {}),
    ("reduced", "plate-step", {}),
    ("linear", "plate-sine", {}),
    ("linear-di", "lqr-step", {}),
    ("beam", "beam-wave", {}),
    ("beam", "beam-step-u0.0", {}),
    ("beam-linear", "beam-sine", {}),
    ("ker", "ker-test1", {}),
    ("ker-decoupled", "ker-test1", {}),
    ("ker-full", "ker-test1", {"omega_w0": 0.2}),
]
STOP = 2.0


def _run(plant, scenario, settings, stop=STOP):
    return cosim.run_scenario(scenario, plant=plant, stop_time=stop, raise_on_failure=False,
                              settings={**settings, "substeps": 2})


def test_every_analytic_plant_has_an_fmu_twin():
    analytic = {name for name, e in registry.REGISTRY.items()
                if ":" not in name and not name.startswith("exudyn")}
    assert analytic == set(BUILT)
    for pre in PREFIXES:
        for name in BUILT:
            twin, entry = registry.REGISTRY[name], registry.REGISTRY[f"{pre}:{name}"]
            assert (entry.input_kind, entry.needs_angle_derivatives) == \
                (twin.input_kind, twin.needs_angle_derivatives)


@pytest.mark.parametrize("plant, scenario, settings", CASES,
                         ids=[f"{p}-{s}" for p, s, _ in CASES])
def test_the_fmu_is_its_python_form(plant, scenario, settings):
    ref = _run(plant, scenario, settings)
    cols = ref.signals      # the ball, the plate or forces, the contact force, the loop's
    assert max(np.abs(ref[c]).max() for c in ("u", "v")) > 1e-3   # the ball moved
    for pre in ("fmu", "fmu3", "fmu-me"):
        got = _run(f"{pre}:{plant}", scenario, settings)
        # the same rows, and the same end (a ball off the plate ends both at one tick)
        assert (got.signals, len(got), got.status) == (cols, len(ref), ref.status), pre
        # CS is the same arithmetic: to 1e-12 m (0.0 where measured); ME is integrated
        # by the master's DOP853 at its tolerance, not the Python form's RK4, so it
        # differs by RK4's truncation error (2.5e-11 m on the 20 deg wave)
        tol = 1e-12 if pre != "fmu-me" else 1e-10
        for c in cols:
            err = float(np.abs(got[c] - ref[c]).max())
            scale = max(1.0, float(np.abs(ref[c]).max()))  # m for positions
            assert err <= tol * scale, (pre, c, err)


def test_the_full_model_fmu_keeps_its_spin_and_reports_the_rolling_rates():
    """The spin is a state that starts relative to the plate's own normal rate (the
    model's ``initialize`` callback, fed by the inputs at the start): with the plate
    turning at the start, omega_w(0) = alpha' sin(beta) + omega_w0, as in Python."""
    w0 = {"alpha_dot": 0.4, "beta": 0.1}
    py = registry.plant("full", {"omega_w0": "0.25"}, initial_inputs=w0)
    for pre in ("fmu", "fmu3"):
        c = registry.plant(f"{pre}:full", {"omega_w0": "0.25"}, initial_inputs=w0)
        c.setup(1e-3)
        py.setup(1e-3)
        y, yp = dict(zip(c.outputs, c.get_outputs())), dict(zip(py.outputs, py.get_outputs()))
        assert y["omega_w"] == yp["omega_w"] == 0.4 * np.sin(0.1) + 0.25
        assert y["omega_u"] == yp["omega_u"] == pytest.approx(0.4 * np.cos(0.1))
        c.terminate()


def test_the_beam_fmu_has_one_plate_axis_and_ends_at_its_end():
    """The beam has one position and one event indicator: the ball past the beam's end
    (Rentsch §4.1's sine, 1 m half-length) ends the run at the tick the Python beam ends
    it in CS, at the located crossing within that tick in ME."""
    errs = {}
    for plant in ("beam", "fmu:beam", "fmu3-me:beam"):
        res = cosim.run_scenario("beam-sine", plant=plant, raise_on_failure=False,
                                 settings={"substeps": 2})
        assert res.status == "off-plate", plant
        errs[plant] = res.error
    assert all(e.variable == "u" for e in errs.values())
    assert errs["fmu:beam"].time == errs["beam"].time == pytest.approx(2.238, abs=1e-9)
    assert errs["beam"].time - 1e-3 < errs["fmu3-me:beam"].time < errs["beam"].time
    assert "ball left the plate at t = 2.23" in str(errs["fmu3-me:beam"])
    from fmpy import read_model_description
    md = read_model_description(str(fmu_build.build("beam", "2.0").path))
    assert md.numberOfEventIndicators == 1
