"""The papers' experiments as scenarios: timing to the millisecond, stability, figures."""

import dataclasses

import numpy as np
import pytest

from cosim.core.errors import ConfigurationError
from cosim.studies.run import run_named
from cosim.studies.scenarios import SCENARIOS
from cosim.studies.systems import build

ROBOT = [n for n, s in SCENARIOS.items() if s.family == "robot"]


def _changes(x):
    return np.flatnonzero(np.diff(x)) + 1


def test_async_command_reaches_the_servo_70ms_after_each_image():
    scn = SCENARIOS["rentsch-async"]
    m, rec = build(scn, "linear-di")
    m.run(3.0)
    ticks = _changes(rec.column("alpha_cmd"))      # as delivered to the servo
    assert len(ticks) >= 10
    assert set(ticks % 200) == {70}


def test_sync_command_changes_only_at_camera_samples():
    m, rec = build(SCENARIOS["rentsch-sync"], "linear-di")
    m.run(3.0)
    ticks = _changes(rec.column("alpha_cmd"))
    assert len(ticks) >= 5 and set(ticks % 250) == {0}


def test_delay_not_shorter_than_the_period_is_refused():
    scn = dataclasses.replace(SCENARIOS["rentsch-async"],
                              controller={"kind": "rentsch-4.5", "tau": 0.2})
    with pytest.raises(ConfigurationError, match=r"input delay tau=0.2 s with sample period "
                                                 r"T=0.2 s"):
        build(scn, "full")


def test_period_not_a_multiple_of_the_base_step_is_refused():
    scn = dataclasses.replace(SCENARIOS["lqr-step"], controller_period=0.012)
    build(scn, "full")                              # 12 ticks of 1 ms
    with pytest.raises(ConfigurationError, match=r"component 'reference', variable 'period': "
                                                 r"period 0.0125 s is not a multiple of the "
                                                 r"base step"):
        build(dataclasses.replace(scn, controller_period=0.0125), "full")


@pytest.mark.parametrize("name", ROBOT)
def test_robot_scenarios_are_stable_on_the_full_model(tmp_path, name):
    s = run_named(name, str(tmp_path), plot=False)
    # stable, to the end; Rentsch's camera loops need the plate to pull the ball down
    # (test_contact_is_lost_where_the_plate_would_have_to_pull_the_ball), which the
    # glued model goes on through and the summary says
    assert s["error"] is None and s["status"] in ("ok", "contact-lost")
    assert s["max_abs_angle_rad"] < 0.35
    if SCENARIOS[name].reference["kind"] == "step":
        assert s["final_error_m"] < 0.03, s        # back near the reference
    else:                                          # tracking: the error must not grow
        import csv
        rows = list(csv.DictReader(open(tmp_path / "trajectory.csv")))
        err = np.array([np.hypot(float(r["u"]) - float(r["u_ref"]),
                                 float(r["v"]) - float(r["v_ref"])) for r in rows])
        q = len(err) // 4
        assert err[3 * q:].max() <= 1.2 * err[2 * q:3 * q].max()
        assert err[2 * q:].max() < 0.2             # bounded by twice the amplitude (0.1 m)


def test_ker_test1_settles_within_3s(tmp_path):
    s = run_named("ker-test1", str(tmp_path), plot=False)
    assert s["status"] == "ok" and s["settling_time_s"] <= 3.0   # Ker §VI.1


def test_ker_test3_tracks_the_circle_within_20mm_after_2s(tmp_path):
    s = run_named("ker-test3", str(tmp_path), plot=False)
    assert s["status"] == "ok" and s["max_error_after_2s_m"] < 0.020   # Ker §VI.3


def test_ker_test2_visits_the_four_points(tmp_path):
    assert run_named("ker-test2", str(tmp_path), plot=False)["status"] == "ok"
    import csv
    rows = list(csv.DictReader(open(tmp_path / "trajectory.csv")))
    at = {round(float(r["time"]), 3): (float(r["u"]), float(r["v"])) for r in rows}
    for t, p in ((19.0, (0.1, 0.1)), (39.0, (-0.1, 0.1)), (59.0, (-0.1, -0.1)),
                 (79.0, (0.1, -0.1))):
        assert np.hypot(at[t][0] - p[0], at[t][1] - p[1]) < 5e-3, (t, at[t])


def test_ker_scenario_refuses_an_angle_driven_plant():
    with pytest.raises(ConfigurationError, match="drives the plate by forces"):
        build(SCENARIOS["ker-test1"], "full")


@pytest.mark.parametrize("name, lost", [
    ("lqr-step", None), ("rentsch-lqr-sine", None), ("rentsch-circle", None),
    ("plate-sine", None), ("plate-step-u0.0", None),
    ("rentsch-sync", 0.50), ("rentsch-async", 0.27), ("plate-step", 0.055),
    ("plate-wave", 0.055), ("plate-pulse", 0.055), ("plate-wave-10deg", 0.057),
    ("plate-wave-u0.4", 0.057)])
def test_contact_is_lost_where_the_plate_would_have_to_pull_the_ball(name, lost):
    """The full model's own motion implies the normal force (Newton for the ball centre,
    models/contact.py); where the surface under the ball accelerates away faster than g
    the glued model needs the plate to pull, and the run says so at that tick. Where
    contact holds, nothing is flagged. (Times from the issue's multiplier/estimate
    columns, to the tick of a 1 ms grid: 0.50, 0.27, 0.051-0.057 s.)"""
    from cosim.studies.run import run_scenario
    r = run_scenario(name, plant="full", raise_on_failure=False)
    m = r.metrics
    if lost is None:
        assert m["contact_lost_at_s"] is None and m["min_normal_force_n"] > 0
        assert r.status in ("ok", "off-plate")
    else:
        assert m["contact_lost_at_s"] == pytest.approx(lost, abs=6e-3)
        assert m["min_normal_force_n"] < 0
        # sliding comes first where the demand passes mu = 0.4 before the ball lifts
        assert r.status in ("contact-lost", "slip")
        assert m["status_at_s"] <= m["contact_lost_at_s"]
