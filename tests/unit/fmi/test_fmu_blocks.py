"""The seeds' discrete blocks as FMUs (models/fmu/servo, state_feedback, ref_*), each
against its Python form: the servo with its limits active, the state feedback, the
references, and the whole LQR loops with every component an FMU."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cosim
from cosim.fmi import fmu
from cosim.models.fmu.build import build
from cosim.studies.export import fmu_loop


def _drive(comp, cmds, h=1e-3):
    """Step a component alone as the master steps one with feedthrough: inputs, then
    the outputs of the sample instant, then the step."""
    comp.t0 = 0.0
    comp.setup(h)
    out = []
    for k, c in enumerate(cmds):
        comp.set_inputs(list(c))
        comp.do_step(k, 1)
        out.append(list(comp.get_outputs()))
    comp.terminate()
    return np.array(out)


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("params", [cosim.ServoParams(),
                                    cosim.ServoParams(wn=80.0, rate_max=1.0, accel_max=40.0,
                                                      angle_max=0.2)])
def test_the_servo_fmu_is_the_python_servo_to_the_bit(version, params):
    rng = np.random.default_rng(3)
    cmds = np.repeat(rng.uniform(-0.5, 0.5, size=(60, 2)), 25, axis=0)  # held, saturating
    py = _drive(cosim.PlateServo(params=params, alpha0=0.01, beta0=-0.02), cmds)
    c = fmu(build("servo", version).path, name="servo", settings={
        "wn": params.wn, "zeta": params.zeta, "angle_max": params.angle_max,
        "rate_max": params.rate_max, "accel_max": params.accel_max, "h": 1e-3,
        "alpha0": 0.01, "beta0": -0.02})
    assert c.feedthrough  # declared: its outputs depend on the commands of the instant
    ours = _drive(c, cmds)
    assert np.array_equal(py, ours)
    assert np.abs(py[:, 1]).max() == pytest.approx(params.rate_max)  # a limit was active


def test_the_state_feedback_fmu_is_the_python_law():
    from cosim.controllers.state_feedback import StateFeedback
    K_u, K_v = (-3.16, -1.04), (3.1, 1.1)
    py = StateFeedback(K_u, -3.3, K_v, 3.2)
    c = fmu(build("state_feedback", "2.0").path, name="controller", settings={
        "K_u1": K_u[0], "K_u2": K_u[1], "k0_u": -3.3, "K_v1": K_v[0], "K_v2": K_v[1],
        "k0_v": 3.2})
    x = np.random.default_rng(1).normal(size=(50, 6))
    assert np.array_equal(_drive(py, x), _drive(c, x))


@pytest.mark.parametrize("spec", [
    {"kind": "step", "t0": 0.5, "u_from": 0.0, "u_to": 0.1, "v_from": -0.05, "v_to": 0.1},
    {"kind": "sine", "amplitude": 0.1, "freq_hz": 0.5, "axis": "v", "offset": 0.01},
    {"kind": "circle", "radius": 0.1, "period": 4.0, "u_c": 0.02, "v_c": -0.01}])
def test_the_reference_fmus_are_the_python_references(spec):
    from cosim.studies import references
    from cosim.studies.export import _REFERENCE_FMUS, _reference_settings
    f_u, f_v = references.make(spec)
    c = fmu(build(_REFERENCE_FMUS[spec["kind"]], "2.0").path, name="reference",
            settings=_reference_settings(spec))
    assert not c.feedthrough  # no inputs: a source, its outputs at the step's end
    m = cosim.Master(h=1e-3)
    m.add(c, period=0.01)
    r = m.run(2.0)
    t = r.time
    want_u = np.array([f_u(10 * math.floor(round(x / 1e-3) / 10) * 1e-3) for x in t])
    want_v = np.array([f_v(10 * math.floor(round(x / 1e-3) / 10) * 1e-3) for x in t])
    # held over each 10 ms period; the FMU's clock is a sum of steps (a few ulp)
    assert np.abs(r["reference.u_ref"] - want_u).max() <= 1e-15
    assert np.abs(r["reference.v_ref"] - want_v).max() <= 1e-15


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("scenario, tol", [("lqr-step", 0.0), ("rentsch-lqr-sine", 1e-12)])
def test_the_lqr_loops_with_every_component_an_fmu(scenario, tol, version):
    r = cosim.run_scenario(scenario, plant="fmu:reduced")
    m = fmu_loop(scenario, "fmu:reduced", version=version)
    assert {type(c).__name__ for c in m.components.values()} == {"CoSimulationFMU"}
    q = m.run(m.stop_time, record=["plant.u", "plant.v", "servo.beta"])
    for ours, theirs in (("plant.u", "u"), ("plant.v", "v"), ("servo.beta", "beta")):
        assert np.abs(q[ours] - r[theirs]).max() <= tol, ours
    assert np.ptp(q["plant.v"]) > 0.05


def test_a_loop_without_fmu_twins_is_refused_by_name():
    with pytest.raises(cosim.ConfigurationError, match=r"component 'camera'.* which has no "
                       r"FMU twin"):
        fmu_loop("rentsch-sync", "fmu:reduced")
