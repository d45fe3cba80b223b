"""Sweeps: the SPEC is checked, points are reproducible, every run is a row (failures
too), --resume skips what is done, and a real Dask scheduler with two workers gives the
local numbers."""

import csv
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from cosim.blocks.servo import PlateServo, ServoParams
from cosim.cli import main
from cosim.core.errors import ConfigurationError
from cosim.studies import sweep as S
from cosim.studies.sweep import point as P, spec as SP, table as T
from cosim.studies.compare import compare_models
from cosim.studies.sweep import METRICS, load_spec, sweep

# Rentsch's §4.1 open-loop step on the plate, cut to 0.5 s, on the two cheapest plate
# models: no controller to design, a run costs milliseconds
SMALL = {"scenario": "plate-step", "models": ["full", "linear"], "seed": 3, "samples": 2,
         "stop_time": 0.5, "grid": {"ball.hollow": [True, False], "u0": [0.0, 0.05]},
         "random": {"ball.r": {"uniform": [0.015, 0.03]}}}
LQR = {"scenario": "lqr-step", "models": ["linear"], "stop_time": 1.0}


def _physics(rows):
    """The rows without the runs' own wall times, which no two runs share."""
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


# --- the SPEC ----------------------------------------------------------------------------

@pytest.mark.parametrize("change, match", [
    ({"colour": "red"}, "unknown SPEC key 'colour'"),
    ({"grid": {"ball.colour": [1.0]}}, "variable 'ball.colour': unknown key 'ball.colour'"),
    ({"grid": {"u0": []}}, "variable 'u0': grid key 'u0' has no values"),
    ({"grid": {"u0": 0.1}}, "grid key 'u0' is 0.1, not a list"),
    ({"grid": {}, "random": {}}, "variable 'grid': the grid is empty"),
    ({"random": {"ball.r": {"normal": [0.02, 0.0]}}}, r"variable 'ball.r'.*normal = \[0.02, 0.0\]"),
    ({"random": {"ball.r": {"gamma": [1.0, 2.0]}}}, "variable 'ball.r': random key 'ball.r'"),
    ({"random": {"ball.r": {"loguniform": [0.0, 0.03]}}}, "0 < lo < hi"),
    ({"random": {"ball.r": {"uniform": [0.03, 0.01]}}}, "lo < hi"),
    ({"grid": {"delay": [0.05]}}, "variable 'delay': scenario 'lqr-step' has no actuation delay"),
    ({"grid": {"sensor.sigma": [0.0]}}, "variable 'sensor.sigma': scenario 'lqr-step' has no "
                                        "noisy camera"),
    ({"grid": {"seed": [1.5]}}, "variable 'seed'"),
    ({"random": {"seed": {"uniform": [0, 9]}}}, "key 'seed' is drawn at random"),
    ({"scenario": "nope"}, "unknown scenario 'nope'"),
    ({"models": ["full", "teapot"]}, "variable 'models': unknown model 'teapot'"),
    ({"samples": 0}, "variable 'samples'"),
])
def test_a_bad_spec_is_refused_naming_the_key(change, match):
    spec = {**SMALL, "scenario": "lqr-step", **change}
    with pytest.raises(ConfigurationError, match=match):
        load_spec(spec)


def test_servo_keys_are_refused_where_there_is_no_servo():
    with pytest.raises(ConfigurationError, match="variable 'servo.omega': scenario "
                                                 "'plate-step' has no plate servo"):
        load_spec({"scenario": "plate-step", "models": ["linear"],
                   "grid": {"servo.omega": [20.0]}})


def test_the_cli_refuses_with_exit_2_and_one_line(tmp_path, capsys):
    spec = tmp_path / "bad.toml"
    spec.write_text('scenario = "lqr-step"\nmodels = ["linear"]\n[grid]\n"ball.colour" = [1]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "unknown key 'ball.colour'" in err
    spec.write_text("scenario = [")
    assert main(["sweep", str(spec), "--no-progress"]) == 2
    assert "is not valid TOML" in capsys.readouterr().err


def test_points_are_reproducible_and_drawn_from_their_distributions():
    spec = {**SMALL, "samples": 50, "random": {
        "ball.r": {"uniform": [0.015, 0.03]}, "ball.m": {"loguniform": [0.005, 0.2]},
        "g": {"normal": [9.81, 0.01]}}}
    a, b = load_spec(spec).points(), load_spec(spec).points()
    assert a == b and len(a) == 4 * 50
    assert [p.index for p in a] == list(range(len(a)))
    r = np.array([p.values["ball.r"] for p in a])
    m = np.array([p.values["ball.m"] for p in a])
    g = np.array([p.values["g"] for p in a])
    assert r.min() >= 0.015 and r.max() < 0.03 and r.std() > 0.003
    assert m.min() >= 0.005 and m.max() < 0.2
    # log-uniform: the log is uniform, so its median sits at the geometric mean
    assert np.median(np.log(m)) == pytest.approx(np.log(math.sqrt(0.005 * 0.2)), abs=0.5)
    assert abs(g.mean() - 9.81) < 0.005 and 0.005 < g.std() < 0.02
    other = load_spec({**spec, "seed": 4}).points()
    assert [p.values["ball.r"] for p in other] != [p.values["ball.r"] for p in a]
    # the grid is the Cartesian product, first key slowest; noise seed = seed + sample
    first = [(p.values["ball.hollow"], p.values["u0"], p.sample, p.noise_seed) for p in a[:3]]
    assert first == [(True, 0.0, 0, 3), (True, 0.0, 1, 4), (True, 0.0, 2, 5)]


def test_samples_without_random_repeat_a_point_with_other_noise_seeds():
    s = load_spec({"scenario": "rentsch-sync", "models": ["linear"], "seed": 5, "samples": 3,
                   "grid": {"seed": [10, 20]}})
    assert [(p.values["seed"], p.sample, p.noise_seed) for p in s.points()] == \
        [(10, 0, 10), (10, 1, 11), (10, 2, 12), (20, 0, 20), (20, 1, 21), (20, 2, 22)]


# --- runs and rows -----------------------------------------------------------------------

def test_a_sweep_row_is_what_compare_models_gives_at_that_point(tmp_path):
    res = sweep({"scenario": "lqr-step", "models": ["linear"], "grid": {"u0": [0.05]},
                 "seed": 2}, progress=False)
    cm = compare_models("lqr-step", ["full", "linear"], settings={"u0": "0.05"}, seed=2,
                        physical=False)
    assert [r["model"] for r in res.rows] == ["full", "linear"]
    for row in res.rows:
        want = cm["models"][row["model"]]
        # a sweep makes no refined reference run: no error bar (compare-models has one)
        for k in set(METRICS) - {"reference_uncertainty_m"}:
            if k.startswith("window_"):
                assert row[k] == want["window_s"][k == "window_end_s"], (row["model"], k)
            else:
                assert row[k] == want.get(k), (row["model"], k)
        assert row["reference_uncertainty_m"] is None
        assert row["status"] == want["status"] == "ok"
    assert res.rows[0]["max_dev_m"] == 0.0 and res.rows[1]["max_dev_m"] > 1e-4


def test_a_sweep_with_the_physical_ball_measures_each_model_against_it():
    """physical = true: the contact reference runs at every point, and each row has the
    physical figures compare-models gives at that point, on the camera loop's shared
    plate motion too."""
    spec = {"scenario": "rentsch-async", "models": ["full", "reduced"], "grid": {"seed": [0]},
            "physical": True}
    res = sweep(spec, progress=False)
    cm = compare_models("rentsch-async", ["full", "reduced"])
    for row in res.rows:
        want = cm.scenarios["rentsch-async"]["models"][row["model"]]
        assert row["physical_max_dev_m"] == want["physical_max_dev_m"] > 0.01
        assert row["physical_window_end_s"] == want["physical_window_s"][1]
        assert row["max_dev_m"] == want["max_dev_m"]
    with pytest.raises(ConfigurationError, match=r"physical = 'yes'.*expected true or false"):
        sweep({**spec, "physical": "yes"}, progress=False)


def test_results_files_and_provenance(tmp_path):
    import pyarrow.parquet as pq
    out = tmp_path / "sweep"
    res = sweep({**SMALL, "random": {}, "grid": {"ball.hollow": [True, False],
                                                 "u0": [0.0, 0.05]}, "samples": 1},
                str(out), progress=False)
    assert len(res.rows) == 4 * 2
    with open(out / "results.csv", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        lines = list(reader)
    assert header[:5] == ["ball.hollow", "u0", "sample", "noise_seed", "model"]
    for c in ("max_dev_m", "rms_dev_m", "final_dev_m", "final_error_m", "settling_time_s",
              "reference_uncertainty_m", "min_normal_force_n", "max_friction_demand",
              "contact_lost_at_s", "slip_at_s", "status", "status_at_s", "error"):
        assert c in header
    # floats are written so that they read back to the same bits
    col = header.index("rms_dev_m")
    assert [float(x[col]) for x in lines] == res.column("rms_dev_m")
    table = pq.read_table(out / "results.parquet")
    assert table.column_names == list(res.columns)
    assert table.to_pylist() == res.rows
    assert str(table.schema.field("ball.hollow").type) == "bool"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["spec"]["grid"]["u0"] == [0.0, 0.05]
    assert summary["engine"] == {"kind": "local", "workers": 1, "in_process": True,
                                 "threads_per_worker": 1}
    assert summary["versions"]["numpy"] == np.__version__
    head = subprocess.run(["git", "-C", os.path.dirname(S.__file__), "rev-parse", "HEAD"],
                          capture_output=True, text=True)
    assert summary["commit"] == (head.stdout.strip() if head.returncode == 0 else None)
    assert summary["fmus"] == {}           # no FMU among the models
    assert summary["keys"]["ball.hollow"]["redesigns_controller"] is False  # open loop
    lqr = load_spec({**LQR, "grid": {"ball.hollow": [True]}})
    assert SP.key_kinds(lqr)["ball.hollow"]["redesigns_controller"] is True  # lqr for the ball
    # a plot per swept key, and for two keys a map per model against the reference
    for name in ("ball.hollow.png", "u0.png", "map_linear.png"):
        assert (out / name).stat().st_size > 10_000, name
    assert not (out / "map_full.png").exists()


def test_failed_runs_are_rows_and_the_sweep_goes_on():
    # a plate 5 cm across is left on the 10 cm step; a negative radius is refused at set-up
    res = sweep({**LQR, "stop_time": 2.0,
                 "grid": {"plate.half_u": [0.05, 1.0], "ball.r": [0.02, -0.01]}},
                progress=False)
    by = {(r["plate.half_u"], r["ball.r"], r["model"]): r for r in res.rows}
    assert len(by) == 8
    off = by[(0.05, 0.02, "linear")]
    assert off["status"] == "off-plate" and "ball left the plate" in off["error"]
    assert 0.5 < off["status_at_s"] < 2.0 and off["t_end_s"] <= off["status_at_s"] + 1e-9
    bad = by[(1.0, -0.01, "full")]
    assert bad["status"] == "failed" and "positive mass and radius" in bad["error"]
    assert bad["max_dev_m"] is None
    assert "positive mass and radius" in by[(1.0, -0.01, "linear")]["error"]
    for model in ("full", "linear"):
        assert by[(1.0, 0.02, model)]["status"] == "ok"
        assert by[(1.0, 0.02, model)]["error"] is None


def test_a_plant_that_crashes_its_process_is_a_failed_row(monkeypatch):
    spec = {**SMALL, "samples": 1, "random": {}, "grid": {"u0": [0.0, 0.05]}}
    clean = sweep(spec, progress=False)
    real = P.run_model

    def crashing(scn, model, settings, seed):
        if model == "full" and settings["u0"] == "0.05":
            os.kill(os.getpid(), signal.SIGSEGV)
        return real(scn, model, settings, seed)

    # as an FMU or Exudyn would run: in an isolated child process
    monkeypatch.setattr(P, "_needs_isolation", lambda model: True)
    monkeypatch.setattr(P, "run_model", crashing)
    res = sweep(spec, progress=False)
    crashed, other = res.rows[2], res.rows[3]
    assert (crashed["u0"], crashed["model"], crashed["status"]) == (0.05, "full", "failed")
    assert "model 'full'" in crashed["error"] and "died on 2 tries" in crashed["error"]
    assert "SIGSEGV" in crashed["error"] and crashed["max_dev_m"] is None
    # the reference is gone: the linear model's run has nothing to be measured against
    assert other["status"] == "failed" and other["max_dev_m"] is None
    assert other["error"].startswith("reference 'full' failed: model 'full':")
    # the other runs, isolated too, are the numbers of the clean sweep
    assert _physics(res.rows[:2]) == _physics(clean.rows[:2])


def test_resume_skips_the_points_already_written(tmp_path):
    out = tmp_path / "sweep"
    full = sweep(SMALL, str(out), progress=False, plot=False)
    path = out / "results.csv"
    lines = path.read_text().splitlines(keepends=True)
    # keep the header, point 0 (two rows) and half of point 1: point 1 runs again
    path.write_text("".join(lines[:4]))
    kept_wall = [float(c) for c in (ln.split(",")[-4] for ln in lines[1:3])]
    res = sweep(SMALL, str(out), resume=True, progress=False, plot=False)
    assert res.summary["resumed_points"] == 1
    assert _physics(res.rows) == _physics(full.rows)
    assert [r["wall_s"] for r in res.rows[:2]] == kept_wall     # read back, not run again
    with open(path, newline="") as fh:
        assert len(list(csv.reader(fh))) == 1 + len(full.rows)
    with pytest.raises(ConfigurationError, match="has the columns of another SPEC"):
        sweep({**SMALL, "grid": {"u0": [0.0]}}, str(out), resume=True, progress=False)
    with pytest.raises(ConfigurationError, match="resume needs the folder"):
        sweep(SMALL, resume=True, progress=False)


def test_scenario_parameters_reach_the_run():
    # Rentsch §4.5: a swept delay redesigns the controller for it; the camera noise varies
    spec = {"scenario": "rentsch-async", "models": ["linear"], "reference": "linear",
            "stop_time": 2.0, "samples": 2,
            "grid": {"delay": [0.07, 0.03], "sensor.sigma": [0.0, 0.002]}}
    res = sweep(spec, progress=False)
    assert res.summary["keys"]["delay"]["redesigns_controller"] is True
    rows = {(r["delay"], r["sensor.sigma"], r["sample"], r["model"]): r for r in res.rows}
    err = {k: v["rms_error_m"] for k, v in rows.items()}
    # every run to its end (the camera loop needs the plate to pull the ball: its own
    # contact figures say so, the run goes on)
    assert all(r["error"] is None and r["status"] in ("ok", "contact-lost", "slip")
               for r in res.rows)
    assert err[(0.07, 0.0, 0, "linear")] == err[(0.07, 0.0, 1, "linear")]   # no noise
    assert err[(0.07, 0.002, 0, "linear")] != err[(0.07, 0.002, 1, "linear")]
    assert err[(0.07, 0.0, 0, "linear")] != err[(0.03, 0.0, 0, "linear")]
    # delay 0.07 s and 2 mm are the scenario's own: its numbers at its own seed
    base = sweep({**spec, "samples": 1, "grid": {"u0": [0.4]}}, progress=False)
    assert _physics(base.rows)[0] == {**{k: v for k, v in _physics(
        [rows[(0.07, 0.002, 0, "linear")]])[0].items() if k not in ("delay", "sensor.sigma")},
        "u0": 0.4}


def test_servo_parameters_and_the_acceleration_limit():
    spec = {**LQR, "reference": "linear", "stop_time": 1.5,
            "grid": {"servo.accel_limit": [1e9, 20.0], "servo.omega": [30.0, 15.0]}}
    res = sweep(spec, progress=False)
    base = sweep({**spec, "grid": {"u0": [0.0]}}, progress=False)
    by = {(r["servo.accel_limit"], r["servo.omega"]): r for r in res.rows}
    assert len(by) == 4 and all(r["error"] is None for r in res.rows)
    # a limit that never binds and the default omega are the scenario as it is
    assert by[(1e9, 30.0)]["rms_error_m"] == base.rows[0]["rms_error_m"]
    assert by[(1e9, 30.0)]["max_abs_angle_rad"] == base.rows[0]["max_abs_angle_rad"]
    assert by[(20.0, 30.0)]["rms_error_m"] != base.rows[0]["rms_error_m"]
    assert by[(1e9, 15.0)]["rms_error_m"] != base.rows[0]["rms_error_m"]
    # the limit holds in the servo itself
    servo = PlateServo(params=ServoParams(accel_max=20.0))
    servo.setup(1e-3)
    servo.set_inputs([0.3, -0.2])
    acc = []
    for k in range(300):
        servo.do_step(k, 1)
        acc += [servo.get_outputs()[2], servo.get_outputs()[5]]
    assert max(abs(a) for a in acc) == pytest.approx(20.0)
    with pytest.raises(ConfigurationError, match="positive wn, zeta, angle_max, rate_max, "
                                                 "accel_max"):
        PlateServo(params=ServoParams(accel_max=0.0))


# --- a real cluster: `dask scheduler` and two `dask worker` processes ----------------------

def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A Dask scheduler and two single-thread workers on localhost, as separate processes
    (each in its own session, so that stopping it stops its nanny's worker too)."""
    from distributed import Client
    folder = tmp_path_factory.mktemp("dask")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    # one retry of a task whose worker died, as the README tells a cluster's scheduler
    env = {**os.environ, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1",
           "DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION": "1.0"}
    procs = []
    log = open(folder / "dask.log", "w")

    def start(*args):
        procs.append(subprocess.Popen([sys.executable, "-m", "dask", *args], env=env,
                                      stdout=log, stderr=subprocess.STDOUT,
                                      start_new_session=True, cwd=folder))
    try:
        start("scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard",
              "--scheduler-file", str(folder / "scheduler.json"))
        for i in range(2):
            start("worker", address, "--nthreads", "1", "--no-dashboard", "--name", f"w{i}")
        deadline = time.monotonic() + 60
        while True:
            try:
                with Client(address, timeout="5s") as c:
                    c.wait_for_workers(2, timeout=max(1.0, deadline - time.monotonic()))
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        yield {"address": address, "file": str(folder / "scheduler.json")}
    finally:
        for p in reversed(procs):
            try:
                os.killpg(p.pid, signal.SIGTERM)
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
            except ProcessLookupError:
                pass
        log.close()


def test_a_sweep_on_the_cluster_gives_the_local_numbers(cluster, tmp_path):
    local = sweep(SMALL, progress=False)
    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "plate-step"\nmodels = ["full", "linear"]\nseed = 3\n'
                    'samples = 2\nstop_time = 0.5\n[grid]\n"ball.hollow" = [true, false]\n'
                    '"u0" = [0.0, 0.05]\n[random]\n"ball.r" = { uniform = [0.015, 0.03] }\n')
    out = tmp_path / "cluster"
    # the command line, on the scheduler's address
    assert main(["sweep", str(spec), "--out", str(out), "--scheduler", cluster["address"],
                 "--no-progress", "--no-plots"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["engine"]["kind"] == "cluster" and summary["engine"]["workers"] == 2
    assert summary["engine"]["address"] == cluster["address"]
    with open(out / "results.csv", newline="") as fh:
        on_cluster = list(csv.DictReader(fh))
    assert len(on_cluster) == len(local.rows) == 16
    for got, want in zip(on_cluster, local.rows):
        for k in local.columns:
            if k != "wall_s":
                assert got[k] == T.cell(want[k]), k     # the same bits, as written
    # and the library on the scheduler file, and on two local workers
    for kw in ({"scheduler": cluster["file"]}, {"jobs": 2}):
        assert _physics(sweep(SMALL, progress=False, **kw).rows) == _physics(local.rows), kw


def test_compare_models_on_the_cluster_gives_the_local_numbers(cluster, tmp_path):
    kw = dict(scenarios="lqr-step", models=["full", "linear"], settings={"u0": "0.05"})
    here = compare_models(**kw)
    there = compare_models(scheduler=cluster["address"], **kw)
    assert there["models"] == here["models"]


def test_a_point_that_kills_its_worker_is_failed_after_one_retry(cluster, monkeypatch,
                                                                  tmp_path):
    spec = {**SMALL, "random": {}, "samples": 1, "grid": {"u0": [0.0, 0.05, 0.1]}}
    local = sweep(spec, progress=False)
    real = S.point_job
    tries = tmp_path / "tries"

    def killing(task):
        if task[3]["u0"] == "0.05":
            with open(tries, "a") as fh:
                fh.write("x")
            os._exit(3)          # the worker process dies, as in a plant's crash
        return real(task)

    monkeypatch.setattr(S, "point_job", killing)
    res = sweep(spec, scheduler=cluster["address"], progress=False)
    lost = [r for r in res.rows if r["u0"] == 0.05]
    assert [r["status"] for r in lost] == ["failed", "failed"]
    assert all("point lost" in r["error"] for r in lost)
    assert tries.read_text() == "xx"                  # the first try and one retry
    kept = [r for r in res.rows if r["u0"] != 0.05]
    assert _physics(kept) == _physics([r for r in local.rows if r["u0"] != 0.05])


def test_a_run_that_slides_is_measured_not_failed():
    """A ball whose contact assumption breaks (it would slide) is a finding with its
    numbers over the window, not a failed run."""
    res = sweep({"scenario": "plate-step", "models": ["full", "linear"], "stop_time": 0.5,
                 "grid": {"u0": [0.05]}}, progress=False)
    assert {r["status"] for r in res.rows} == {"slip"}
    assert all(r["error"] is None for r in res.rows)
    assert res.summary["status"] == {"ok": 2, "failed": 0}
    assert res.summary["per_model"]["linear"]["failed"] == 0
    assert res.summary["per_model"]["linear"]["max_dev_m"]["max"] > 1e-4


def test_the_controllers_timing_is_a_swept_parameter():
    """timing.drop = 0 is the loop without timing to the bit; all samples lost, the ball
    never leaves its start while the reference steps 10 cm on both axes; a jitter
    between the ticks is rounded to a whole one; open loop has nothing to time."""
    plain = sweep({**LQR, "models": ["full", "linear"], "grid": {"seed": [0]}},
                  progress=False)
    timed = sweep({**LQR, "models": ["full", "linear"],
                   "grid": {"seed": [0], "timing.drop": [0.0, 1.0],
                            "timing.jitter": [0.0]}},
                  progress=False)
    by = {(r["timing.drop"], r["model"]): r for r in timed.rows}
    for a in plain.rows:
        b = by[(0.0, a["model"])]
        assert all(a[k] == b[k] for k in METRICS if k not in ("max_dev_m",
                                                              "reference_uncertainty_m")), a
    lost = by[(1.0, "linear")]
    assert lost["final_error_m"] == pytest.approx(0.1 * np.sqrt(2.0), rel=1e-9)
    assert timed.summary["keys"]["timing.drop"]["kind"] == "scenario"
    spec = load_spec({**LQR, "random": {"timing.jitter": {"uniform": [0.0, 0.004]}}})
    scn, settings = SP.point_setup(spec, {"timing.jitter": 0.0024, "timing.drop": 0.25})
    assert scn.timing == {"jitter": 0.002, "drop": 0.25} and settings == {}
    with pytest.raises(ConfigurationError, match=r"scenario 'plate-step' is open loop: no "
                       r"controller to time"):
        load_spec({**SMALL, "grid": {"timing.drop": [0.5]}, "random": {}})
