"""Named scenarios, `run`, and the figures of merit against independent computations."""

import json
import math
import subprocess
import sys

import control
import numpy as np
import pytest

from cosim.controllers import lqr_axis, plate_axis_plant
from cosim.core.errors import ConfigurationError
from cosim.studies.metrics import tracking_metrics
from cosim.models import Ball
from cosim.studies.run import run_named
from cosim.studies.scenarios import SCENARIOS
from cosim.studies.systems import build

HOLLOW = Ball(m=0.01, r=0.02, hollow=True)


def test_lqr_sine_ideal_actuator_matches_the_sampled_closed_loop(tmp_path):
    """--no-servo on the double integrator: the measured amplitude ratio equals the
    10 ms zero-order-hold closed loop computed by python-control (c2d), and is close
    to Rentsch's continuous 0.88 (§4.2, Fig 4.18)."""
    s = run_named("rentsch-lqr-sine", str(tmp_path), plant="linear-di", servo=False,
                  plot=False)
    d = lqr_axis(HOLLOW, 10.0, 1.0, axis="v")
    plant_d = control.c2d(plate_axis_plant(HOLLOW, "v"), 0.01, method="zoh")
    A, B, C = (np.asarray(x) for x in (plant_d.A, plant_d.B, plant_d.C))
    K = np.atleast_2d(d.K)
    cl = control.ss(A - B @ K, B * d.k0, C, 0, 0.01)
    expected = abs(complex(cl(np.exp(1j * math.pi * 0.01))))
    assert s["amplitude_ratio"] == pytest.approx(expected, abs=2e-3)
    cont = control.ss(np.array([[0, 1], [0, 0]]) - np.array([[0], [-HOLLOW.c * 9.81]]) @ K,
                      np.array([[0], [-HOLLOW.c * 9.81]]) * d.k0, [[1, 0]], 0)
    assert abs(complex(cont(1j * math.pi))) == pytest.approx(0.88, abs=0.005)
    assert s["amplitude_ratio"] == pytest.approx(0.88, abs=0.015)


def test_no_servo_is_refused_for_plants_that_need_angle_derivatives():
    with pytest.raises(ConfigurationError,
                       match=r"component 'full', variable 'servo': without the servo the "
                             r"plate angle reaches the plant without its derivatives \(expected "
                             r"a plant that needs no angle derivatives \(linear-di\)\)"):
        build(SCENARIOS["rentsch-lqr-sine"], "full", servo=False)


def test_run_writes_trajectory_summary_and_plot(tmp_path):
    s = run_named("lqr-step", str(tmp_path), plant="reduced")
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    for key in ("settling_time_s", "max_error_after_2s_m", "rms_error_m", "max_abs_angle_rad",
                "saturated", "paper_claim"):
        assert key in on_disk
    assert on_disk["plant"] == "reduced" and "Rentsch §4.2" in on_disk["paper_claim"]
    assert 0.5 < s["settling_time_s"] < 2.5 and not s["saturated"]
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:7] == ["time", "u", "v", "u_dot", "v_dot", "u_ref", "v_ref"]
    assert {"alpha_cmd", "beta_cmd"} <= set(header)
    assert (tmp_path / "run.png").stat().st_size > 10_000


def test_settling_time_is_the_last_exit_from_the_band():
    t = np.arange(0, 5.001, 0.001)
    u = np.where(t < 1.0, 0.0, 0.1 * (1 - np.exp(-(t - 1.0) / 0.1)))
    m = tracking_metrics(t, u, 0 * t, np.full_like(t, 0.1), 0 * t)
    # 0.1 exp(-(t-1)/0.1) = 5e-3  ->  t = 1 + 0.1 ln 20
    assert m["settling_time_s"] == pytest.approx(1 + 0.1 * math.log(20), abs=1e-3)
    assert m["final_error_m"] < 1e-6


def test_scenarios_and_run_cli(tmp_path):
    r = subprocess.run([sys.executable, "-m", "cosim", "scenarios"], capture_output=True,
                       text=True)
    assert r.returncode == 0 and all(n in r.stdout for n in SCENARIOS)
    assert len(r.stdout.strip().splitlines()) == len(SCENARIOS)
    r = subprocess.run([sys.executable, "-m", "cosim", "run", "nope", "--out", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "unknown scenario 'nope'" in r.stderr
