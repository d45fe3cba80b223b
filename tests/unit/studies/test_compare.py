"""The first closed loop (Rentsch §4.2 LQR at 10 ms through the servo) and compare-models."""

import json
import subprocess
import sys

import numpy as np
import pytest

from cosim.studies.compare import DEFAULT_SUITE, compare_models
from cosim.studies.run import run_scenario
from cosim.controllers import lqr_axis
from cosim.models import Ball
from cosim.studies.scenarios import SCENARIOS
from cosim.studies.systems import build

HOLLOW = Ball(m=0.01, r=0.02, hollow=True)


def test_lqr_gains_are_rentschs():
    d = lqr_axis(HOLLOW, q=10.0, r=1.0, axis="v")
    assert d.K == pytest.approx((-3.16, -1.04), abs=0.005)   # Rentsch §4.2
    assert d.k0 == pytest.approx(-3.16, abs=0.005)
    du = lqr_axis(HOLLOW, q=10.0, r=1.0, axis="u")
    assert du.K == pytest.approx((3.16, 1.04), abs=0.005)    # u'' = +c g beta: signs flip
    assert all(p.real < 0 for p in d.poles)


def test_controller_samples_every_10ms_and_servo_keeps_alpha_smooth():
    master, rec = build(SCENARIOS["lqr-step"], "full")
    master.run(2.0)
    cmd = rec.column("alpha_cmd")
    change = np.flatnonzero(np.diff(cmd)) + 1
    assert len(change) > 20 and np.all(change % 10 == 0)     # ZOH at 10 ms
    alpha = rec.column("alpha")
    rate = np.diff(alpha) / 1e-3
    assert np.abs(rate).max() <= 5.2 + 1e-9                  # rate limit
    # the command jumps by ~0.3 rad at the step; the plate angle never does
    assert np.abs(np.diff(cmd)).max() > 0.2
    assert np.abs(np.diff(alpha)).max() < 5.3e-3


def test_compare_models_report(default_suite):
    s = default_suite          # lqr-step is the suite's first scenario
    tmp_path = default_suite.out_dir
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["scenario"] == "lqr-step" and on_disk["reference"] == "exudyn"
    assert set(on_disk["models"]) == {"exudyn", "full", "reduced", "linear", "linear-di"}
    assert on_disk["scenarios"]["lqr-step"]["models"] == on_disk["models"]
    assert (tmp_path / "lqr-step.png").stat().st_size > 10_000
    # the workers' time beside the runs': the per-scenario files (a CSV and a PNG each),
    # none of it counted as a run
    assert 0.0 < on_disk["files_s"] < on_disk["sim_s"]
    assert not any("/files" in k for k in s.run_walls)
    report = (tmp_path / "report.md").read_text()
    assert "## lqr-step" in report and "| linear-di |" in report
    m = s["models"]
    assert m["exudyn"]["max_dev_m"] == 0.0
    # the multibody plant and the analytic full model are the same physics
    assert m["full"]["max_dev_m"] < 1e-5
    # the physical plants keep rolling; the reduced model and the double integrators,
    # which drop r alpha'' (Rentsch eq 3.69/3.71), imply by their own motion a friction
    # demand above mu = 0.4 where the servo's acceleration jumps at the reference step
    for name in ("exudyn", "full", "linear"):
        assert m[name]["status"] == "ok" and m[name]["max_friction_demand"] < 0.4, name
    for name in ("reduced", "linear-di"):
        assert m[name]["status"] == "slip" and 0.5 <= m[name]["status_at_s"] < 0.52, name
    for name, r in m.items():
        assert r["final_error_m"] < 1e-4, name                # every model settles on the step
        assert r["rms_dev_m"] <= r["max_dev_m"]
    # the linearised full model keeps the r*alpha'' term of the contact offset, which the
    # reduced model and the double integrators drop (Rentsch §3.4): it stays closer
    assert m["linear"]["max_dev_m"] < 0.5 * m["reduced"]["max_dev_m"]
    assert m["linear"]["max_dev_m"] < 0.5 * m["linear-di"]["max_dev_m"]
    # and the models differ by millimetres, not by nothing and not by the step itself
    assert 1e-4 < m["reduced"]["max_dev_m"] < 0.02


def test_same_scenario_same_seed_same_bits():
    a = run_scenario("lqr-step", "reduced", seed=1)
    b = run_scenario("lqr-step", "reduced", seed=1)
    assert a.signals == b.signals and len(a) == 5001
    for s in a.signals:
        assert a[s].tobytes() == b[s].tobytes(), s


def test_default_suite_checks_rentschs_41_claims_in_parallel(default_suite):
    s = default_suite.summary()
    assert set(DEFAULT_SUITE) == set(s["scenarios"])
    assert s["scenarios"]["beam-wave"]["reference"] == "beam"
    claims = s["claims"]
    # the full model tilted by beta alone is the beam (Rentsch p. 23): same numbers
    beam = {c["claim"].split(": ", 1)[1]: c["numbers"] for c in claims
            if c["claim"].startswith("beam:")}
    plate = {c["claim"].split(": ", 1)[1]: c["numbers"] for c in claims
             if c["claim"].startswith("plate:")
             and c["numbers"].get("models", [c["numbers"].get("model")])[0] == "full"}
    assert beam.keys() == plate.keys() and len(beam) == 4
    for k in beam:
        for key, val in beam[k].items():
            if isinstance(val, float):
                assert plate[k][key] == pytest.approx(val, rel=1e-9), (k, key)
    assert s["scenarios"]["plate-wave"]["reference"] == "exudyn"
    assert len(claims) == 12
    for c in claims:
        # a claim about the motion after the wave cannot be checked where a ball has
        # left the (assumed 1 m) beam by then; every claim that can be checked holds
        if c["holds"] is None:
            assert None in c["numbers"].values(), c
        else:
            assert c["holds"], c
    # the two claims that compare gaps over a common horizon are checkable on every pair
    gaps = [c for c in claims if "over_s" in c["numbers"]]
    assert len(gaps) == 6 and all(c["holds"] for c in gaps)
    # the same rows in this process, without workers (and without the physical ball)
    serial = compare_models(["beam-wave", "lqr-step"], jobs=1, physical=False)
    for name in ("beam-wave", "lqr-step"):
        for m, row in serial["scenarios"][name]["models"].items():
            par = s["scenarios"][name]["models"][m]
            assert {k: v for k, v in par.items() if not k.startswith("physical")} == row


def test_compare_models_cli(tmp_path):
    r = subprocess.run([sys.executable, "-m", "cosim", "compare-models", "--scenario",
                        "lqr-step", "--out", "cm", "--no-progress", "--jobs", "1"],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "max_dev_m" in r.stdout and "linear-di" in r.stdout and "exudyn" in r.stdout
    assert "The physical ball (`exudyn-contact`) rolls throughout." in r.stdout
    r = subprocess.run([sys.executable, "-m", "cosim", "compare-models", "--models", "full,ker",
                        "--scenario", "lqr-step", "--out", "cm2", "--no-progress"],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 2 and "drives the plate by angles" in r.stderr
    assert not (tmp_path / "cm2").exists()


def test_a_users_fmu_joins_the_comparison(tmp_path):
    """An FMU given by its path (here a copy of the built reduced model) is compared like
    any model, its variables mapped by --map; it matches the Python form it came from."""
    import shutil
    from cosim.plants.fmu_plants import make_fmu_plant
    user = tmp_path / "user.fmu"
    shutil.copy(make_fmu_plant("fmu:reduced", {}).path, user)
    r = subprocess.run([sys.executable, "-m", "cosim", "compare-models", "--scenario",
                        "lqr-step", "--models", f"full,reduced,{user}", "--map", "u=u",
                        "--out", "cm", "--no-progress", "--jobs", "1", "--no-physical"],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "cm" / "summary.json").read_text())["models"]
    assert m[str(user)]["max_dev_m"] == pytest.approx(m["reduced"]["max_dev_m"], rel=1e-9)
    r = subprocess.run([sys.executable, "-m", "cosim", "compare-models", "--scenario",
                        "lqr-step", "--models", f"full,{user}", "--map", "u=ball_u",
                        "--out", "cm2", "--no-progress"], cwd=tmp_path, capture_output=True,
                       text=True)
    assert r.returncode == 2 and "ball_u" in r.stderr and r.stderr.count("\n") == 1
    assert not (tmp_path / "cm2").exists()


# --- the report people look at: error bars, statuses, summary, shared motion -----------

def test_report_has_the_references_error_bar_verdicts_and_every_trajectory(default_suite):
    c, tmp_path = default_suite, default_suite.out_dir
    s = json.loads((tmp_path / "summary.json").read_text())
    lqr = s["scenarios"]["lqr-step"]
    # Exudyn's own error (Richardson from 2 solver steps per tick) is sub-micrometre here,
    # and the full model's deviation from it is no larger: not a finding
    assert 1e-8 < lqr["reference_uncertainty_m"] < 2e-6
    assert lqr["models"]["full"]["resolved"] is False
    assert lqr["models"]["reduced"]["resolved"] is True
    # the beam experiment runs off the (assumed) 1 m beam: stopped there, said so
    beam = s["scenarios"]["beam-sine"]["models"]
    assert beam["beam"]["status"] == "off-plate"
    u = c.runs["beam-sine"]["beam"]["u"]
    assert 0.99 < abs(u[-1]) <= 1.0 and beam["beam"]["status_at_s"] < 20.0
    assert beam["beam"]["t_end_s"] == pytest.approx(beam["beam"]["status_at_s"] - 1e-3, abs=2e-3)
    # the window ends where the first ball reaches the edge
    assert beam["beam-linear"]["window_s"][1] <= beam["beam-linear"]["t_end_s"]
    assert s["scenarios"]["beam-sine"]["physical"] is None       # no contact beam
    report = (tmp_path / "report.md").read_text()
    head = report.split("## lqr-step")[0]
    assert "![summary](summary.png)" in head and "**How to read this.**" in head
    assert "- reduced: within 1 mm of the rolling reference in " in head
    assert "lqr-step (8.13 mm)" in head.split("- reduced: ")[1].split("\n")[0]
    assert f"left the plate at t = {beam['beam']['status_at_s']:.3f} s" in report
    assert (tmp_path / "summary.png").stat().st_size > 10_000
    assert (tmp_path / "lqr-step.png").stat().st_size > 10_000
    for name in ("lqr-step", "beam-sine"):
        rows = (tmp_path / "trajectories" / f"{name}.csv").read_text().splitlines()
        assert len(rows) > 1000 and rows[0].startswith("time,u_ref,v_ref")


def test_camera_loop_headline_is_the_shared_plate_motion(default_suite):
    b = default_suite.scenarios["rentsch-sync"]
    assert b["headline"] == "shared motion"
    full, reduced, ref = b["models"]["full"], b["models"]["reduced"], b["models"]["exudyn"]
    # the rolling reference's ball would need the plate to pull it from 0.50 s on: the
    # window ends there, for every row, and the reference's error is taken over it
    assert ref["status"] == "contact-lost" and 0.5 <= ref["status_at_s"] < 0.502
    for r in (full, reduced):
        assert r["window_s"] == [0.0, pytest.approx(ref["status_at_s"] - 1e-3, abs=1e-9)]
        assert r["reference_uncertainty_m"] == b["reference_uncertainty_m"]
    # the 1 mm pixel makes the closed loops part at a flipped reading: their own figures,
    # under their own names, not the headline
    assert full["sensor_split_at_s"] is not None and full["sensor_split_at_s"] > 0.2
    assert full["closed_loop_max_dev_before_split_m"] < 1e-4 < full["closed_loop_max_dev_m"]
    # on the same plate motion the two same-physics plants stay together to within
    # Exudyn's own (second-order) error, and the reduced model does not
    assert full["max_dev_m"] < 2 * full["reference_uncertainty_m"] and not full["resolved"]
    assert reduced["max_dev_m"] > 10 * full["max_dev_m"] and reduced["resolved"]
    # the physical ball hops at the step and, never caught again, leaves the plate
    p = b["physical"]
    assert p["plant"] == "exudyn-contact" and p["outcome"] == "leaves the plate"
    assert p["lift_off_at_s"] == pytest.approx(ref["status_at_s"], abs=2e-3)
    assert p["landed_at_s"] > p["lift_off_at_s"] and 3.0 < p["off_plate_at_s"] < 5.0
    assert p["max_height_m"] > 0.1
    # against it, on its own plate motion, the rolling balls are decimetres off
    for r in (ref, full, reduced):
        assert r["physical_max_dev_m"] > 0.1
        assert r["physical_window_s"][1] <= p["off_plate_at_s"]


def test_a_failed_reference_marks_its_scenario_failed_and_the_report_is_written(tmp_path):
    from cosim.core.errors import SimulationError
    from cosim.plants import registry

    def broken(settings, name="plant", initial_inputs=None):
        p = registry.REGISTRY["full"].factory(settings, name, initial_inputs)
        step = p.do_step

        def do_step(tick, n):
            if tick == 100:
                raise SimulationError(name, "solver gave up", time=tick * 1e-3)
            step(tick, n)
        p.do_step = do_step
        return p

    registry.register(registry.PlantEntry("broken-test", "fails at 0.1 s", broken,
                                          "kinematic"))
    try:
        c = compare_models(["lqr-step"], models=["full", "reduced"], reference="broken-test",
                           physical=False)
        c.write(str(tmp_path), plot=False)
    finally:
        del registry.REGISTRY["broken-test"]
    b = c.scenarios["lqr-step"]
    assert b["status"] == "failed" and "solver gave up" in b["error"]
    assert all(r["status"] == "failed" for r in b["models"].values())
    assert "**The scenario failed**" in (tmp_path / "report.md").read_text()


def test_the_suite_against_the_physical_ball():
    """--reference exudyn-contact: the plate step throws the ball off the plate surface;
    the glued full model, which keeps it pressed on, is measured over the whole run
    against the ball that flies, and says itself where its assumption broke. The
    physical ball is then the reference: no second run of it."""
    c = compare_models(["plate-step"], models=["full"], reference="exudyn-contact")
    b = c.scenarios["plate-step"]
    assert b["reference"] == "exudyn-contact" and b["physical"]["plant"] == "exudyn-contact"
    assert set(c.run_walls) == {"plate-step/exudyn-contact", "plate-step/full",
                                "plate-step/fine/exudyn-contact",
                                "plate-step/coupling:2h"}  # full at 2 ms: the coupling
    ref, full = b["models"]["exudyn-contact"], b["models"]["full"]
    assert full["status"] in ("slip", "contact-lost") and full["status_at_s"] < 0.06
    assert "max_dev_after_window_m" not in full     # no window: the physics goes on
    assert full["window_s"][1] > 0.9 and full["max_dev_m"] > 1e-3
    assert full["physical_max_dev_m"] == full["max_dev_m"]
    assert ref["contact_lost_at_s"] is not None     # the physical ball did lift off
    assert b["physical"]["outcome"] == "lifts off" and b["physical"]["landed_at_s"] is None


def test_the_rolling_and_the_physical_multibody_ball_coincide_while_it_rolls(default_suite):
    """Two implementations of the same rolling physics: the multibody ball with a rolling
    constraint and the one with unilateral contact and friction, in a loop where the
    ball never lifts off nor slides, agree to rounding; the rolling reference's own error
    bar is far above that."""
    b = default_suite.scenarios["lqr-step"]
    assert b["physical"]["outcome"] == "rolls"
    assert b["models"]["exudyn"]["physical_max_dev_m"] < 1e-12
    assert b["models"]["exudyn"]["physical_window_s"] == [0.0, 5.0]
    assert b["models"]["full"]["physical_max_dev_m"] == pytest.approx(
        b["models"]["full"]["max_dev_m"], rel=1e-6)


def test_no_physical_leaves_the_physical_ball_out():
    c = compare_models(["plate-step"], models=["full"], physical=False)
    b = c.scenarios["plate-step"]
    assert b["physical"] is None and "physical_max_dev_m" not in b["models"]["full"]
    assert not any("contact" in k for k in c.run_walls)
    assert c["files_s"] == 0.0      # no out_dir: no files made
