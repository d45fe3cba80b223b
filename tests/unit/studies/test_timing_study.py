"""The timing study (``python -m cosim timing``, cosim.timing_study): its Monte Carlo
mean against the exact jump-linear expectation, fixed timings against single runs,
seeded bits, the presets of Rentsch's camera loops, refusals in one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

import cosim
from cosim.cli.main import main
from cosim.core.errors import ConfigurationError
from cosim.studies.timing_study import linear_loop, timing_study
from cosim.studies.timings import parse_spec, parse_timing, preset

LQR_DI = dict(plant="linear-di", servo=False, progress=False)


def test_the_command_reports_the_exact_expectation_within_4_standard_errors(tmp_path):
    out = tmp_path / "t"
    assert main(["timing", "lqr-step", "--plant", "linear-di", "--no-servo",
                 "--jitter", "0:0.5,0.001:0.3,0.003:0.2", "--latency", "0.002:0.7,0.005:0.3",
                 "--drop", "0.1", "--runs", "40", "--jobs", "1", "--no-progress",
                 "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["ok"] == 40 and s["weights"] == {"q": 10.0, "r": 1.0, "from": "the LQR's design"}
    assert s["cost_se"] > 0.0  # the timing spreads the cost
    assert abs(s["cost_mean"] - s["expected_cost"]) < 4 * s["cost_se"]
    assert s["expected_cost"] != pytest.approx(
        timing_study("lqr-step", timing={}, runs=1, **LQR_DI)["expected_cost"], rel=1e-4)
    assert (out / "timing.png").stat().st_size > 10_000
    rows = (out / "runs.csv").read_text().splitlines()
    assert len(rows) == 41 and rows[0].startswith("seed,status,cost,settling_time_s")
    for q in ("q05", "q50", "q95"):
        assert s["cost"]["q05"] <= s["cost"][q] <= s["cost"]["q95"]


@pytest.mark.parametrize("timing", [{}, {"jitter": 0.003, "latency": 0.005}, {"drop": 1.0},
                                    {"jitter": 0.004, "latency": 0.005}])
def test_a_fixed_timing_costs_its_exact_expectation_in_every_run(timing):
    """A timing without draws: each run's cost (from the record, a reference step at
    0.5 s on both axes) is the jump-linear analysis' number to 1e-9."""
    s = timing_study("lqr-step", timing=timing, runs=2, **LQR_DI)
    assert s["cost"]["q05"] == s["cost"]["q95"]
    assert s["cost_mean"] == pytest.approx(s["expected_cost"], rel=1e-9, abs=0.0)


def test_the_same_seeds_give_the_same_bits_and_other_seeds_other_draws():
    kw = dict(timing={"jitter": ("uniform", 0.0, 0.004), "drop": 0.2}, runs=3, **LQR_DI)
    a, b = timing_study("lqr-step", **kw), timing_study("lqr-step", **kw)
    assert [r["cost"] for r in a.data] == [r["cost"] for r in b.data]
    c = timing_study("lqr-step", seed=3, **kw)
    assert len({r["cost"] for r in a.data + c.data}) == 6


def test_a_trace_replays_a_measured_timing(tmp_path):
    """A trace of jitter 3 ms and latency 5 ms on every sample is that fixed timing."""
    p = tmp_path / "trace.csv"
    p.write_text("sample,jitter_s,latency_s,dropped\n"
                 + "".join(f"{j},0.003,0.005,0\n" for j in range(501)))
    s = timing_study("lqr-step", timing={"trace": str(p)}, runs=1, **LQR_DI)
    fixed = timing_study("lqr-step", timing={"jitter": 0.003, "latency": 0.005}, runs=1,
                         **LQR_DI)
    assert s["cost_mean"] == fixed["cost_mean"]
    assert s["expected_cost"] is None and "a trace" in s["expected_cost_note"]


def test_where_the_loop_is_not_linear_the_exact_cost_says_why():
    late = timing_study("lqr-step", timing={"latency": 0.012}, runs=1, **LQR_DI)
    assert late["expected_cost"] is None and late["cost_mean"] > 0.0
    assert "a command pending across the end of its period" in late["expected_cost_note"]
    scn = cosim.SCENARIOS["lqr-step"]
    assert "the servo" in linear_loop(scn, "linear-di", True, None, {})
    assert "the plant full" in linear_loop(scn, "full", False, None, {})
    why = linear_loop(cosim.SCENARIOS["rentsch-sync"], "linear-di", False, None, {})
    assert "camera" in why and "not the LQR" in why


def test_the_presets_at_no_spread_are_the_scenarios_own_timing():
    """rentsch-async's preset carries the 70 ms the §4.5 design puts on its outputs, and
    replaces that delay: at spread 0 the run is the scenario's to the bit; with a
    spread the command comes 50 to 90 ms after the image."""
    for name in ("rentsch-async", "rentsch-sync"):
        a = cosim.run_scenario(name, plant="reduced", stop_time=3.0)
        b = cosim.run_scenario(name, plant="reduced", stop_time=3.0,
                               timing=preset(f"{name}:0"))
        assert all(np.array_equal(a[s], b[s]) for s in a.signals), name
    assert preset("rentsch-async") == {"latency": ("uniform", 0.05, 0.09)}
    assert preset("rentsch-sync:0.03") == {"latency": ("uniform", 0.0, 0.03)}
    c = cosim.run_scenario("rentsch-async", plant="reduced", stop_time=3.0,
                           timing=preset("rentsch-async"))
    assert not np.array_equal(a["beta_cmd"], c["beta_cmd"])


def test_run_takes_a_preset_and_records_it(tmp_path):
    out = tmp_path / "r"
    assert main(["run", "rentsch-async", "--plant", "reduced", "--stop-time", "1",
                 "--timing", "rentsch-async:0.01", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["timing"] == {"latency": ["uniform", 0.06, 0.08]}
    assert main(["run", "rentsch-async", "--timing", "camera-x", "--out", str(out)]) == 2


def test_the_timing_of_another_component():
    """The camera of rentsch-sync losing every frame: the controller sees the start
    value of the camera (0) throughout, believes the ball 0.4 m from where it is and
    drives it off the plate."""
    r = cosim.run_scenario("rentsch-sync", plant="reduced", stop_time=1.0,
                           timing={"drop": 1.0}, timed="camera", raise_on_failure=False)
    assert r.error is not None and "ball left the plate" in str(r.error) and len(r) > 100
    assert np.all(r["u_meas"] == 0.0) and np.all(r["v_meas"] == 0.0)
    with pytest.raises(ConfigurationError, match=r"component 'sensor', variable 'timing': "
                       r"no such component for a timing.*expected one of: reference"):
        cosim.run_scenario("rentsch-sync", plant="reduced", timing={"drop": 1.0},
                           timed="sensor")


@pytest.mark.parametrize("call, match", [
    (lambda: parse_spec("jitter", "0:0.5,0.001"), r"variable 'jitter'.*SECONDS:PROBABILITY"),
    (lambda: parse_spec("latency", "uniform:0"), r"expected uniform:LO:HI"),
    (lambda: parse_spec("latency", "fast"), r"latency 'fast' is not a number"),
    (lambda: parse_timing(drop="nan"), r"expected a finite number"),
    (lambda: preset("rentsch-async:0.1"), r"spread 0.1 s.*expected a spread in \[0, 0.07\]"),
    (lambda: timing_study("lqr-step", timing={"drop": 2}, runs=1, **LQR_DI),
     r"drop=2.*expected a probability in \[0, 1\]"),
    (lambda: timing_study("lqr-step", timing={}, runs=0, **LQR_DI),
     r"runs=0.*expected a positive whole number"),
    (lambda: timing_study("plate-step", timing={}, runs=1), r"is open loop"),
])
def test_bad_timing_input_is_refused_in_one_line(call, match):
    with pytest.raises(ConfigurationError, match=match):
        call()
