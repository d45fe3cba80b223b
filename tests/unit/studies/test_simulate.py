"""`simulate`: accuracy of the master's plant integration, the CSV contract, refusals.

The input file itself (exactness against the continuous motion, strictness) is
tested in test_inputs.py."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim.models.plate import BallOffPlate
from cosim.studies.inputs import InputTable
from cosim.models import Ball, RentschFull, RentschReduced
from cosim.studies.simulate import simulate
from helpers import read_csv_columns, two_axis_excitation, write_input_csv

H = 1e-3


def _reference_same_input(model, table, stop, h=H):
    """Tight-tolerance scipy solution of the same equations with the input the plant
    sees: the input table's triple at each tick, the angles extrapolated over the tick by
    their Taylor polynomial."""
    x = model.initial_state({}, [table.values_at_zero[n] for n in model.inputs])
    pos = [(x[0], x[1])]
    table.setup(h)
    for k in range(round(stop / h)):
        table.do_step(k, 1)
        wk = list(table.get_outputs())

        def f(tau, x, wk=wk):
            ww = list(wk)
            for i in (0, 3):
                a, ad, add = wk[i:i + 3]
                ww[i], ww[i + 1] = a + ad * tau + 0.5 * add * tau * tau, ad + add * tau
            return model.rhs(x, ww)
        x = solve_ivp(f, (0.0, h), x, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        pos.append((x[0], x[1]))
    return np.array(pos)


@pytest.mark.parametrize("plant,cls", [("full", RentschFull), ("reduced", RentschReduced)])
def test_default_solver_matches_tight_scipy_solution_over_10s(tmp_path, plant, cls):
    w = two_axis_excitation()
    write_input_csv(tmp_path / "in.csv", w, 10.0)
    simulate(plant, str(tmp_path / "in.csv"), 10.0, str(tmp_path / "a"))
    simulate(plant, str(tmp_path / "in.csv"), 10.0, str(tmp_path / "b"))
    a = read_csv_columns(tmp_path / "a" / "trajectory.csv")
    b = read_csv_columns(tmp_path / "b" / "trajectory.csv")
    assert all(np.array_equal(a[k], b[k]) for k in a)          # same input, same bits
    table = InputTable(str(tmp_path / "in.csv"), cls.inputs, 10.0)
    ref = _reference_same_input(cls(Ball()), table, 10.0)
    dev = np.hypot(a["u"] - ref[:, 0], a["v"] - ref[:, 1])
    assert np.abs(a["u"]).max() > 1.0                            # the ball really moved
    assert dev.max() <= 1e-7


def test_trajectory_columns_every_millisecond_and_settings(tmp_path):
    w = two_axis_excitation(A=0.02)
    write_input_csv(tmp_path / "in.csv", w, 1.0)
    simulate("full", str(tmp_path / "in.csv"), 1.0, str(tmp_path / "o"),
             {"ball.m": "0.1", "ball.r": "0.027", "ball.hollow": "false", "u0": "0.3",
              "v_dot0": "0.01"})
    tr = read_csv_columns(tmp_path / "o" / "trajectory.csv")
    assert list(tr)[:5] == ["time", "u", "v", "u_dot", "v_dot"] and "omega_w" in tr
    assert np.array_equal(tr["time"], np.round(np.arange(1001) * H, 6))
    assert tr["u"][0] == 0.3 and tr["v_dot"][0] == 0.01
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["t_end_s"] == 1.0


def test_force_driven_plant_takes_F1_F2(tmp_path):
    path = tmp_path / "f.csv"
    path.write_text("time,F1,F2\n" + "".join(f"{k * 0.01:.2f},0.0,0.0\n" for k in range(101)))
    simulate("ker", str(path), 0.5, str(tmp_path / "o"), {"u0": "0.05"})
    tr = read_csv_columns(tmp_path / "o" / "trajectory.csv")
    assert {"theta_x", "theta_y"} <= set(tr)
    # the ball's weight tips the free plate towards the ball: theta_x grows negative...
    # in Ker's convention the torque on theta_x is -m g x cos(theta_x)
    assert tr["theta_x"][-1] < 0 and tr["u"][-1] > 0.05


def test_ball_off_the_plate_ends_cleanly_and_keeps_the_record(tmp_path):
    path = tmp_path / "tilt.csv"
    path.write_text("time,alpha,beta\n" + "".join(f"{k * 0.1:.1f},0.0,0.2\n" for k in range(31)))
    with pytest.raises(BallOffPlate, match=r"component 'plant', variable 'u', t=0\.\d+ s: "
                                           r"ball left the plate at u=0\.20\d+ m "
                                           r"\(expected \|u\| <= 0.2 m\)"):
        simulate("reduced", str(path), 3.0, str(tmp_path / "o"),
                 {"plate.half_u": "0.2", "plate.half_v": "0.2"})
    tr = read_csv_columns(tmp_path / "o" / "trajectory.csv")
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["status"] == "failed" and "ball left the plate" in summary["error"]
    # u = c g sin(0.2) t^2 / 2 reaches 0.2 m at t = sqrt(0.4 / (0.6 * 9.81 * sin 0.2))
    t_off = math.sqrt(0.4 / (0.6 * 9.81 * math.sin(0.2)))
    assert abs(tr["time"][-1] - t_off) <= 1e-3 and tr["u"][-1] <= 0.2


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "cosim", *args], cwd=cwd,
                          capture_output=True, text=True)


def test_cli_refuses_bad_input_with_one_line_and_status_2(tmp_path):
    r = _cli("simulate", "--plant", "full", "--input", "nope.csv", "--stop-time", "1",
             "--out", "o", cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert "component 'input', variable 'file': cannot read nope.csv" in r.stderr
    assert not (tmp_path / "o").exists()
    (tmp_path / "in.csv").write_text("time,alpha,beta\n0,0,0\n1,0,0\n2,0,0\n3,0,0\n")
    r = _cli("simulate", "--plant", "fulll", "--input", "in.csv", "--stop-time", "1",
             "--out", "o", cwd=tmp_path)
    assert r.returncode == 2 and "unknown plant 'fulll'" in r.stderr and "full, reduced" in r.stderr
    r = _cli("simulate", "--plant", "full", "--input", "in.csv", "--stop-time", "1",
             "--out", "o", "--set", "ball.mass=1", cwd=tmp_path)
    assert r.returncode == 2 and "unknown setting 'ball.mass'" in r.stderr
    r = _cli("simulate", "--plant", "full", "--input", "in.csv", "--stop-time", "1.0005",
             "--out", "o", cwd=tmp_path)
    assert r.returncode == 2 and "stop time 1.0005 s is not a multiple" in r.stderr


def test_cli_ball_off_plate_exits_1_with_record(tmp_path):
    (tmp_path / "in.csv").write_text("time,alpha\n" + "".join(f"{k},0.3\n" for k in range(5)))
    r = _cli("simulate", "--plant", "beam", "--input", "in.csv", "--stop-time", "3",
             "--out", "o", "--set", "plate.half_u=0.5", cwd=tmp_path)
    assert r.returncode == 1 and "ball left the plate" in r.stderr
    assert (tmp_path / "o" / "trajectory.csv").exists()


def test_ctrl_c_ends_the_run_like_a_failure_with_the_rows_kept(tmp_path):
    """SIGINT in the middle of a replay: exit status 130, one line, trajectory.csv holds
    the rows up to the interruption."""
    import signal
    import time
    (tmp_path / "in.csv").write_text("time,alpha,beta\n" + "".join(
        f"{k * 0.1:.1f},0.0,0.001\n" for k in range(10001)))
    p = subprocess.Popen([sys.executable, "-m", "cosim", "simulate", "--plant", "full",
                          "--input", "in.csv", "--stop-time", "1000", "--out", "o"],
                         cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True,
                         # Ctrl-C as in a shell: a test worker may have SIGINT ignored,
                         # and a child inherits that (the run then went on to its end)
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(5.0)                    # start-up, then part of the run (about 20 s)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert err.strip().count("\n") == 0 and "interrupted by the user" in err
    rows = (tmp_path / "o" / "trajectory.csv").read_text().splitlines()
    assert 10 < len(rows) - 1 < 1_000_001
    last_t = float(rows[-1].split(",")[0])
    # the line names the tick it stopped at; the record ends there or one tick before
    # (when the interruption came before the observers of that tick)
    stopped = round(float(err.split("t=")[1].split(" s")[0]) / 1e-3)
    assert stopped - round(last_t / 1e-3) in (0, 1)


def test_a_start_time_reads_the_input_file_from_there(tmp_path):
    """From start_time t0, tick k is the file's time t0 + k h: the run equals the run
    from 0 on the same file moved t0 earlier (to its rounding), and a file that starts
    after t0 is refused in one line naming the time."""
    from cosim.core.errors import ConfigurationError
    from cosim.studies.simulate import simulate
    t = np.arange(0.0, 3.0001, 0.05)
    beta = 0.02 * np.sin(2.0 * t)
    t0 = 0.75
    for name, shift in (("late", 0.0), ("early", t0)):
        (tmp_path / f"{name}.csv").write_text("time,alpha,beta\n" + "".join(
            f"{float(ti - shift)!r},0.0,{float(b)!r}\n" for ti, b in zip(t, beta)))
    a = simulate("full", str(tmp_path / "late.csv"), 2.0, str(tmp_path / "a"),
                 start_time=t0)
    b = simulate("full", str(tmp_path / "early.csv"), 2.0 - t0, str(tmp_path / "b"))
    assert a["start_time_s"] == t0 and b["start_time_s"] == 0.0
    ra = np.loadtxt(tmp_path / "a" / "trajectory.csv", delimiter=",", skiprows=1)
    rb = np.loadtxt(tmp_path / "b" / "trajectory.csv", delimiter=",", skiprows=1)
    assert ra.shape == rb.shape == (1251, rb.shape[1])
    assert ra[0, 0] == t0 and np.allclose(ra[:, 0] - t0, rb[:, 0], atol=1e-9)
    assert np.abs(rb[:, 1]).max() > 1e-3                       # the ball moved
    assert np.abs(ra[:, 1:] - rb[:, 1:]).max() <= 1e-12 * max(1.0, np.abs(rb[:, 1:]).max())
    # the table as a component of a master run from t0 reads the file from there too
    from cosim.core.master import Master
    m = Master(h=1e-3)
    m.add(InputTable(str(tmp_path / "late.csv"), ("alpha", "beta"), 2.0))
    r = m.run(2.0, start_time=t0)
    assert r.time[0] == t0 and r["input.beta"][0] == pytest.approx(0.02 * math.sin(1.5),
                                                                      abs=1e-12)
    (tmp_path / "later.csv").write_text("time,alpha,beta\n0.5,0,0\n3,0,0\n")
    with pytest.raises(ConfigurationError, match=r"later\.csv line 2 \(time 0\.5 s\): the "
                       r"first row is at 0\.5 s \(expected a first row at the start time "
                       r"0\.25 s \(or before\)\)"):
        simulate("full", str(tmp_path / "later.csv"), 2.0, str(tmp_path / "c"),
                 start_time=0.25)
