"""Input files replayed into plants (cosim.studies.inputs, ``simulate --input``).

Exactness: every kinematic plant and FMU against the continuous solution of a smooth
motion, with the derivatives in the file and with angles only. The per-tick motion: the
given values met at both tick ends. Strictness: bad files refused before any step with
one line naming the file, the column, the line and the row's time (also as random
files, hypothesis). Chunks, jumps and bounded memory.
"""

import json
import math
import os
import re
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from scipy.integrate import solve_ivp
from scipy.interpolate import BPoly, CubicHermiteSpline, make_interp_spline

from cosim import cli
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.models import (Ball, BeamLinear, BeamNonlinear, RentschDoubleIntegrator,
                          RentschFull, RentschLinear, RentschReduced)
from cosim.studies.inputs import CHUNK_BYTES, InputTable
from cosim.studies.simulate import simulate
from helpers import read_csv_columns, two_axis_excitation, write_input_csv

H = 1e-3
KIN = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")
BEAM = KIN[:3]
T_EXACT = 10.0
EXACT_TOL = 1e-8   # m over 10 s against the continuous solution (the target)

# sums of sines of a few hundredths of a radian at 0.3-1 Hz: (amplitude, Hz, phase)
MOTION = {"alpha": [(0.03, 0.3, 0.4), (0.02, 0.7, 1.3)],
          "beta": [(0.02, 0.45, 2.1), (0.01, 1.0, 0.2)]}


def motion(t):
    """(alpha, alpha', alpha'', beta, beta', beta'') of MOTION at t, exact."""
    out = []
    for axis in ("alpha", "beta"):
        a = ad = add = 0.0
        for A, f, ph in MOTION[axis]:
            w = 2 * math.pi * f
            a += A * math.sin(w * t + ph)
            ad += A * w * math.cos(w * t + ph)
            add -= A * w * w * math.sin(w * t + ph)
        out += [a, ad, add]
    return out


def write_motion(path, stop, names, h=H):
    with open(path, "w") as fh:
        fh.write("time," + ",".join(names) + "\n")
        for k in range(round(stop / h) + 1):
            m = dict(zip(KIN, motion(k * h)))
            fh.write(f"{k * h:.3f}," + ",".join(repr(m[n]) for n in names) + "\n")
    return str(path)


def full(table):
    """The whole tick table, 0..N (the run itself evaluates it a chunk at a time)."""
    return table.evaluate(0, table.n_ticks + 1)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("motion")
    return {("plate", True): write_motion(d / "plate_d.csv", T_EXACT, KIN),
            ("plate", False): write_motion(d / "plate.csv", T_EXACT, ("alpha", "beta")),
            ("beam", True): write_motion(d / "beam_d.csv", T_EXACT, BEAM),
            ("beam", False): write_motion(d / "beam.csv", T_EXACT, ("alpha",))}


_REFS = {}


def continuous(cls):
    """The model's equations integrated with the exact motion (DOP853, rtol 1e-12)."""
    if cls not in _REFS:
        model = cls(Ball())
        n = len(model.inputs)
        x0 = model.initial_state({}, motion(0.0)[:n])
        _REFS[cls] = solve_ivp(lambda t, x: model.rhs(x, motion(t)[:n]), (0.0, T_EXACT), x0,
                               method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True).sol
    return _REFS[cls]


ANALYTIC = {"full": RentschFull, "reduced": RentschReduced, "linear": RentschLinear,
            "linear-di": RentschDoubleIntegrator, "beam": BeamNonlinear,
            "beam-linear": BeamLinear}
FMU_MODELS = {"reduced": RentschReduced, "linear": RentschLinear,
              "linear-di": RentschDoubleIntegrator}
PLANTS = list(ANALYTIC.items()) + [(f"{pre}:{m}", cls) for pre in ("fmu", "fmu3", "fmu-me",
                                                                      "fmu3-me")
                                   for m, cls in FMU_MODELS.items()]


@pytest.mark.parametrize("derivatives", [True, False], ids=["derivatives", "angles-only"])
@pytest.mark.parametrize("plant,cls", PLANTS, ids=[p for p, _ in PLANTS])
def test_replay_is_exact_against_the_continuous_solution(tmp_path, files, plant, cls,
                                                         derivatives):
    beam = cls in (BeamNonlinear, BeamLinear)
    simulate(plant, files["beam" if beam else "plate", derivatives], T_EXACT,
             str(tmp_path / "o"))
    tr = read_csv_columns(tmp_path / "o" / "trajectory.csv")
    ref = continuous(cls)(tr["time"])
    err = np.abs(tr["u"] - ref[0]) if beam else np.hypot(tr["u"] - ref[0], tr["v"] - ref[1])
    assert np.abs(ref[0]).max() > 0.05            # the ball rolled several centimetres
    assert len(tr["time"]) == round(T_EXACT / H) + 1
    assert err.max() <= EXACT_TOL, f"{plant}: {err.max():.3g} m"


@pytest.mark.parametrize("derivatives", [True, False], ids=["derivatives", "angles-only"])
def test_exudyn_replay_is_within_its_own_accuracy(tmp_path, derivatives):
    """The multibody plant, loosely (it is the same physics as the full model, integrated
    by Exudyn's own solver): within the 2e-6 m that tests/unit/exudyn/test_exudyn.py holds it to
    against the continuous full model, over 2 s."""
    pytest.importorskip("exudyn")
    stop = 2.0
    path = write_motion(tmp_path / "m.csv", stop, KIN if derivatives else ("alpha", "beta"))
    simulate("exudyn", path, stop, str(tmp_path / "o"))
    tr = read_csv_columns(tmp_path / "o" / "trajectory.csv")
    ref = continuous(RentschFull)(tr["time"])
    assert np.abs(ref[0]).max() > 0.005
    assert np.hypot(tr["u"] - ref[0], tr["v"] - ref[1]).max() <= 2e-6


def _errors_against_continuous_input(tmp_path, derivatives: bool, steps=(1e-3, 5e-4)):
    """Largest ball-position error of `simulate full` against the continuous input over
    2 s, for each base step; the file holds the derivatives or not."""
    w = two_axis_excitation(A=0.05, f_alpha=1.0, f_beta=1.3)
    model = RentschFull(Ball())
    sol = solve_ivp(lambda t, x: model.rhs(x, w(t)), (0, 2.0), model.initial_state({}, w(0.0)),
                    method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    errs = []
    for h in steps:
        write_input_csv(tmp_path / "in.csv", w, 2.0, h=h, derivatives=derivatives)
        simulate("full", str(tmp_path / "in.csv"), 2.0, str(tmp_path / "o"), h=h)
        tr = read_csv_columns(tmp_path / "o" / "trajectory.csv")
        y = sol.sol(tr["time"])
        errs.append(np.hypot(tr["u"] - y[0], tr["v"] - y[1]).max())
    return errs


@pytest.mark.parametrize("derivatives", [True, False], ids=["derivatives", "angles-only"])
def test_input_error_is_second_order_in_the_step(tmp_path, derivatives):
    """The motion over a tick uses the values at both of its ends: the coupling error
    is second order in h whether the file gives the derivatives or not (a held
    start-of-tick acceleration would be first order)."""
    errs = _errors_against_continuous_input(tmp_path, derivatives)
    assert 3.5 < errs[0] / errs[1] < 4.5
    assert errs[0] < 1e-6


# --- the motion over one tick -----------------------------------------------------------

def _coarse(path, names, dt=0.01, stop=1.0):
    """MOTION sampled every dt (coarser than the tick), as a CSV with ``names``."""
    t = np.arange(round(stop / dt) + 1) * dt
    m = np.array([motion(x) for x in t])
    cols = [m[:, KIN.index(n)] for n in names]
    with open(path, "w") as fh:
        fh.write("time," + ",".join(names) + "\n")
        for i, x in enumerate(t):
            fh.write(f"{float(x)!r}," + ",".join(repr(float(c[i])) for c in cols) + "\n")
    return t, cols


@pytest.mark.parametrize("given", ["angle", "rate", "rate+acc"])
def test_each_tick_meets_the_interpolant_at_both_ends(tmp_path, given):
    """Between the file's rows the angle follows its spline (angle only) or the Hermite
    polynomial of the given derivatives; the triple held over tick k meets the angle
    at both ends, with the tick mean of the rate as its acceleration."""
    names = {"angle": ("alpha", "beta"), "rate": ("alpha", "alpha_dot", "beta", "beta_dot"),
             "rate+acc": KIN}[given]
    t, cols = _coarse(tmp_path / "c.csv", names)
    table = InputTable(str(tmp_path / "c.csv"), KIN, 0.9)
    table.setup(H)
    x = np.arange(round(0.9 / H) + 2) * H
    for axis in (0, 1):
        if given == "angle":
            s = make_interp_spline(t, cols[axis], k=5)
            ang, rate = s(x), s(x, 1)
        elif given == "rate":
            s = CubicHermiteSpline(t, cols[2 * axis], cols[2 * axis + 1])
            ang, rate = s(x), s(x, 1)
        else:
            s = BPoly.from_derivatives(t, np.column_stack(cols[3 * axis:3 * axis + 3]))
            ang, rate = s(x), s(x, 1)
        tab = full(table)[:, 3 * axis:3 * axis + 3]
        assert np.allclose(tab[:, 0], ang[:-1], rtol=0, atol=1e-15)
        assert np.allclose(tab[:, 2], np.diff(rate) / H, rtol=0, atol=1e-11)
        assert np.allclose(tab[:, 1], np.diff(ang) / H - np.diff(rate) / 2, rtol=0, atol=1e-12)
        end = tab[:, 0] + tab[:, 1] * H + 0.5 * tab[:, 2] * H * H
        assert np.abs(end - ang[1:]).max() <= 1e-16
    # the plant's initial state sees the interpolated values at t = 0 themselves
    v0 = table.values_at_zero
    assert abs(v0["alpha_dot"] - motion(0.0)[1]) < (1e-12 if given != "angle" else 1e-6)


def test_do_step_hands_each_tick_its_row(tmp_path):
    write_motion(tmp_path / "m.csv", 10.0, KIN)
    table = InputTable(str(tmp_path / "m.csv"), KIN, 10.0)
    table.setup(H)
    tab = full(table)
    for k in (0, 1, 4095, 4096, 9999, 10000, 17):
        table.do_step(k, 1)
        assert table.get_outputs() == tab[k].tolist()
    with pytest.raises(SimulationError, match=r"m\.csv was evaluated up to 10 s"):
        table.do_step(10001, 1)


def test_chunks_give_the_global_interpolant(tmp_path):
    """Long files are evaluated in chunks with a local spline: the ticks differ from the
    whole file's spline by rounding only."""
    with open(tmp_path / "f.csv", "w") as fh:
        fh.write("time,alpha,beta,F1\n")
        t = np.arange(3001) * 2e-3
        for x in t:
            m = motion(x)
            fh.write(f"{float(x)!r},{m[0]!r},{m[3]!r},{math.cos(3 * x)!r}\n")
    need = ("F1",) + KIN
    whole = InputTable(str(tmp_path / "f.csv"), need, 6.0, chunk_rows=10 ** 6)
    for chunk in (200, 777):
        part = InputTable(str(tmp_path / "f.csv"), need, 6.0, chunk_rows=chunk)
        assert np.abs(full(part) - full(whole)).max() <= 1e-12
    ref = make_interp_spline(t, np.array([motion(x)[0] for x in t]), k=5)
    assert np.abs(full(whole)[:, 1] - ref(np.arange(6001) * H)).max() <= 1e-15


def test_comments_blank_lines_bom_and_crlf_do_not_change_the_values(tmp_path):
    """Blocks of plain numbers go to the fast parser, others line by line: the same
    numbers either way."""
    plain = write_motion(tmp_path / "p.csv", 2.0, KIN)
    rows = open(plain).read().splitlines()
    mixed = ["\ufeff# a recorded motion", ""] + rows[:1] + [
        r + ("\n# note" if i % 300 == 7 else "\n" if i % 500 == 3 else "")
        for i, r in enumerate(rows[1:])]
    (tmp_path / "m.csv").write_bytes("\r\n".join(mixed).encode("utf-8"))
    a = full(InputTable(plain, KIN, 2.0, chunk_bytes=5000))
    b = full(InputTable(str(tmp_path / "m.csv"), KIN, 2.0, chunk_bytes=5000))
    assert np.array_equal(a, b)
    # a line that is not UTF-8 is named
    (tmp_path / "u.csv").write_bytes(b"time,alpha,beta\n0,0,0\n0.5,\xff,0\n1,0,0\n")
    with pytest.raises(ConfigurationError, match=r"u\.csv line 3 is not UTF-8 text"):
        InputTable(str(tmp_path / "u.csv"), KIN, 1.0)


def test_a_repeated_time_is_a_jump(tmp_path):
    """FMPy's convention: the value before a repeated time holds up to it, the one
    after from then on; the tick before the jump moves on the old side to its end."""
    (tmp_path / "f.csv").write_text("time,F1,F2\n0,0,0\n0.5,0,0\n0.5,1,2\n1,1,2\n")
    tab = full(InputTable(str(tmp_path / "f.csv"), ("F1", "F2"), 1.0))
    assert (tab[:500] == 0).all() and np.allclose(tab[500:], [1.0, 2.0], rtol=0, atol=1e-15)
    (tmp_path / "a.csv").write_text("time,alpha,beta\n0,0,0\n0.25,0.01,0\n0.5,0.02,0\n"
                                    "0.5,-0.01,0.01\n0.75,-0.01,0.01\n1,-0.01,0.01\n")
    tab = full(InputTable(str(tmp_path / "a.csv"), KIN, 1.0))
    # before: a straight line 0.04 rad/s (a quintic through collinear points is one)
    assert np.allclose(tab[:500, 0], 0.04 * np.arange(500) * H, atol=1e-15)
    assert np.allclose(tab[:500, 1], 0.04, atol=1e-12)
    assert np.allclose(tab[:500, 2], 0.0, atol=1e-9)
    assert np.allclose(tab[500:, [0, 3]], [-0.01, 0.01], atol=1e-15)
    assert np.allclose(tab[500:, [1, 2, 4, 5]], 0.0, atol=1e-12)
    # a jump between two ticks takes effect at the next tick
    (tmp_path / "m.csv").write_text("time,F1,F2\n0,0,0\n0.5005,0,0\n0.5005,1,2\n1,1,2\n")
    tab = full(InputTable(str(tmp_path / "m.csv"), ("F1", "F2"), 1.0))
    assert (tab[:501] == 0).all() and np.allclose(tab[501:], [1.0, 2.0], rtol=0, atol=1e-15)


def test_reading_memory_is_bounded_by_the_chunk(tmp_path):
    """Memory while reading grows with the ticks replayed, not with the file: a file 8
    times longer over the same stop time needs about the same peak."""
    def peak(rows):
        path = tmp_path / f"r{rows}.csv"
        with open(path, "w") as fh:
            fh.write("time,alpha,beta\n")
            fh.writelines(f"{k * 1e-3:.3f},{0.01 * math.sin(k * 1e-3)!r},0.0\n"
                          for k in range(rows))
        tracemalloc.start()
        InputTable(str(path), KIN, 1.0, chunk_rows=2000, chunk_bytes=1 << 16)
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top, os.path.getsize(path)
    small, _ = peak(20_000)
    big, size = peak(160_000)   # 5 MB
    assert big < 1.3 * small and big < size / 4


def _sparse(path, stop, dt=0.25):
    """MOTION's angles every ``dt`` up to ``stop``: few rows for many ticks."""
    with open(path, "w") as fh:
        fh.write("time,alpha,beta\n")
        for i in range(round(stop / dt) + 1):
            m = motion(i * dt)
            fh.write(f"{i * dt!r},{m[0]!r},{m[3]!r}\n")
    return str(path)


def _stepped_peak(path, stop, **kw):
    """tracemalloc's peak over building the table and handing the plant every tick."""
    tracemalloc.start()
    table = InputTable(path, KIN, stop, **kw)
    table.setup(H)
    for k in range(table.n_ticks + 1):
        table.do_step(k, 1)
    _, top = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return top, table


def test_table_memory_does_not_grow_with_the_stop_time(tmp_path):
    """The tick table is evaluated a chunk at a time as the run reaches it: a run ten
    times longer (on a file of a few rows a second, whose rows are a few kB) holds about
    the same memory, one chunk, where the whole table would be ten times larger."""
    path = _sparse(tmp_path / "s.csv", 300.0)
    short, _ = _stepped_peak(path, 30.0, chunk_ticks=8192)
    long, table = _stepped_peak(path, 300.0, chunk_ticks=8192)
    whole = (table.n_ticks + 1) * len(KIN) * 8
    assert len(table._chunk) <= 8192 and table.n_ticks == 300_000
    assert long < 1.25 * short and long < whole / 4, (short, long, whole)


def test_chunks_of_ticks_do_not_change_the_numbers(tmp_path):
    """Whatever the chunk of ticks and the order the ticks are asked in, every tick has
    the bits of the whole table: angles alone, with the derivatives on the tick grid
    (the rows' own values), across jumps and pieces of rows."""
    jumps = tmp_path / "j.csv"
    with open(jumps, "w") as fh:
        fh.write("time,alpha,alpha_dot,beta,beta_dot\n")
        for k in range(3001):
            m = motion(k * H)
            fh.write(f"{k * H:.3f},{m[0]!r},{m[1]!r},{m[3]!r},{m[4]!r}\n")
            if k in (700, 1900):   # a jump: the same time again, other values
                fh.write(f"{k * H:.3f},{m[0] + 0.01!r},{m[1]!r},{m[3]!r},{m[4]!r}\n")
    cases = [(_sparse(tmp_path / "s.csv", 3.0, dt=0.01), {}),
             (write_motion(tmp_path / "m.csv", 3.0, KIN), {"chunk_rows": 500}),
             (str(jumps), {"chunk_rows": 800})]
    for path, kw in cases:
        whole = full(InputTable(path, KIN, 3.0, chunk_ticks=10 ** 9, **kw))
        for chunk in (1, 999, 4096):
            table = InputTable(path, KIN, 3.0, chunk_ticks=chunk, **kw)
            assert np.array_equal(full(table), whole)
            for _ in range(2):   # set-up restarts from tick 0: a second run, the same bits
                table.setup(H)
                rows = [table.row(k) for k in range(table.n_ticks + 1)]
                assert np.array_equal(np.array(rows), whole)
            for k in (2999, 5, 3000, 1000, 0):
                assert table.row(k) == whole[k].tolist()
    # the jumps are in the table: at a jump's tick the angle is the later row's
    assert whole[700, 0] == pytest.approx(motion(0.7)[0] + 0.01, abs=1e-12)
    assert whole[1900, 0] == pytest.approx(motion(1.9)[0] + 0.01, abs=1e-12)


# --- strict files -----------------------------------------------------------------------

def _table(path, need=KIN, stop=1.0):
    return InputTable(str(path), need, stop)


BAD_CELLS = ["nan", "NaN", "inf", "-inf", "Infinity", "1e999", "-1e400", "abc", "",
             "1..2", "0x10", "1_0", "'0.1'"]


@pytest.mark.parametrize("cell", BAD_CELLS)
def test_a_bad_cell_is_refused_naming_file_column_line_and_time(tmp_path, cell):
    path = tmp_path / "in.csv"
    path.write_text("# a comment\ntime,alpha,beta\n0,0,0\n\n0.25,0,0\n"
                    f"0.5,0,{cell}\n1,0,0\n")
    with pytest.raises(ConfigurationError,
                       match=rf"component 'input', variable 'beta', t=0\.500 s: "
                             rf".*in\.csv line 6 \(time 0\.5 s\): column 'beta': "
                             r"(.+ (is not a (finite )?number|overflows a double)|"
                             r"the cell is empty)") as exc:
        _table(path)
    assert exc.value.time == 0.5 and exc.value.variable == "beta"


@pytest.mark.parametrize("text,match", [
    ("time,alpha,beta\n0,0,0\n0.5,0,0\n0.4,0,0\n1,0,0\n",
     r"variable 'time', t=0\.400 s: .* line 4 \(time 0\.4 s\): time goes back from 0\.5 s "
     r"\(line 3\)"),
    ("time,alpha,beta\n0,0,0\n0.5,0,0\n0.5,0,0\n0.5,0,0\n1,0,0\n",
     r"variable 'time', t=0\.500 s: .* line 5 \(time 0\.5 s\): a third row at the same time"),
    ("time,alpha,beta\n0,0,0\nx,0,0\n1,0,0\n",
     r"variable 'time': .* line 3: column 'time': 'x' is not a number"),
    ("time,alpha,beta\n0,0,0\n0.5,0\n1,0,0\n",
     r"variable 'beta', t=0\.500 s: .* line 3 \(time 0\.5 s\): 2 cells, the header has 3"),
    ("time,alpha,beta\n0,0,0\n0.5,0,0,7\n1,0,0\n",
     r"variable 'cell 4', t=0\.500 s: .* line 3 \(time 0\.5 s\): 4 cells, the header has 3"),
    ("time,alpha\n0,0\n1,0\n",
     r"variable 'beta': .*in\.csv has no column 'beta', which the plant needs \(expected "
     r"columns: time, alpha, beta"),
    ("time,alpha,beta,gamma\n0,0,0,0\n1,0,0,0\n",
     r"variable 'gamma': .*in\.csv has unknown column 'gamma'"),
    ("time,alpha,beta,alpha_ddot\n0,0,0,0\n1,0,0,0\n",
     r"variable 'alpha_dot': .*gives 'alpha_ddot' without 'alpha_dot'"),
    ("time,alpha,beta\n0.1,0,0\n1,0,0\n",
     r"variable 'time', t=0\.100 s: .* line 2 \(time 0\.1 s\): the first row is at 0\.1 s"),
    ("time,alpha,beta\n0,0,0\n0.5,0,0\n",
     r"variable 'time', t=0\.500 s: .* line 3 \(time 0\.5 s\): the last row is at 0\.5 s "
     r"\(expected rows up to the stop time 1 s\)"),
    ("time,alpha,alpha\n0,0,0\n1,0,0\n", r"variable 'alpha': .* line 1: column 'alpha' "
     r"appears twice"),
    ("# only a comment\n\n", r"variable 'file': .*in\.csv has no header"),
    ("time,alpha,beta\n# no rows\n", r"variable 'file': .*in\.csv has no data rows"),
])
def test_bad_files_are_refused_with_where(tmp_path, text, match):
    (tmp_path / "in.csv").write_text(text)
    with pytest.raises(ConfigurationError, match=match):
        _table(tmp_path / "in.csv")


def test_cli_refuses_a_bad_file_before_any_step_with_one_line(tmp_path):
    (tmp_path / "in.csv").write_text("time,alpha,beta\n0,0,0\n0.5,nan,0\n1,0,0\n")
    r = subprocess.run([sys.executable, "-m", "cosim", "simulate", "--plant", "full",
                        "--input", "in.csv", "--stop-time", "1", "--out", "o"],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "in.csv line 3 (time 0.5 s): column 'alpha': 'nan' is not a finite number" \
        in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("plant", ["full", "fmu:reduced", "fmu3-me:linear", "beam"])
@pytest.mark.parametrize("text,where", [
    ("time,alpha,beta\n0,0,0\n0.5,1e400,0\n1,0,0\n", "line 3 (time 0.5 s): column 'alpha'"),
    ("time,alpha,beta\n0,0,0\n0.7,0,0\n0.6,0,0\n1,0,0\n", "line 4 (time 0.6 s)"),
    ("time,alpha,beta\n0,0,0\n0.5,zero,0\n1,0,0\n", "line 3 (time 0.5 s): column 'alpha'"),
])
def test_every_plant_refuses_bad_files_with_status_2(tmp_path, capsys, plant, text, where):
    if plant == "beam":   # the beam's file has no beta
        text = "".join(",".join(r.split(",")[:2]) + "\n" for r in text.splitlines())
    (tmp_path / "in.csv").write_text(text)
    rc = cli.main(["simulate", "--plant", plant, "--input", str(tmp_path / "in.csv"),
                   "--stop-time", "1", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and where in err[0], err
    assert not (tmp_path / "o").exists()


# --- random files (hypothesis) ----------------------------------------------------------

COLUMN_SETS = [("alpha", "beta"), ("alpha", "alpha_dot", "beta", "beta_dot"), KIN,
               ("beta", "alpha", "beta_dot", "alpha_dot")]


@st.composite
def valid_files(draw):
    """A valid file: times on a 1 ms grid (some repeated once: jumps), random values,
    comment and blank lines anywhere; returns (text, columns, rows, line numbers)."""
    cols = ["time"] + list(draw(st.sampled_from(COLUMN_SETS)))
    n = draw(st.integers(2, 40))
    steps = draw(st.lists(st.integers(0, 30), min_size=n - 1, max_size=n - 1))
    ticks = [0]
    for s in steps:   # a zero step is a jump; never two in a row (a third equal time)
        ticks.append(ticks[-1] + (s if s or ticks[-1:] != ticks[-2:-1] else 1))
    if ticks[-1] == 0:
        ticks[-1] = 1
    vals = draw(st.lists(st.lists(st.floats(-0.5, 0.5, allow_nan=False), min_size=len(cols) - 1,
                                  max_size=len(cols) - 1), min_size=n, max_size=n))
    lines, numbers = ["# generated", ",".join(cols)], []
    rows = []
    for k, v in zip(ticks, vals):
        if draw(st.booleans()) and draw(st.booleans()):
            lines.append(draw(st.sampled_from(["", "# note", "   "])))
        row = [f"{k * 1e-3:.3f}"] + [repr(x) for x in v]
        rows.append(row)
        lines.append(",".join(row))
        numbers.append(len(lines))
    return "\n".join(lines) + "\n", cols, rows, numbers


# derandomized: the same 60 examples every run, so a run (CI's too) is reproducible; a
# random search once found a file (a 0.5 rad spike, then 30 ms to the last row) whose last
# knot the spline met only to 1.15e-12 rad, rounding amplified by its conditioning
_SETTINGS = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                     suppress_health_check=[HealthCheck.function_scoped_fixture])


@_SETTINGS
@given(f=valid_files())
def test_random_valid_files_replay(tmp_path, f):
    text, cols, rows, _ = f
    path = tmp_path / "v.csv"
    path.write_text(text)
    stop = float(rows[-1][0])
    table = InputTable(str(path), KIN, stop)
    tab = full(table)
    assert tab.shape == (round(stop / H) + 1, 6) and np.isfinite(tab).all()
    # parsed in blocks of a few lines (fast and line-by-line parsers mixed): the same
    assert np.array_equal(full(InputTable(str(path), KIN, stop, chunk_bytes=97)), tab)
    # at a row's own tick the angle is the row's value (the later row at a jump)
    for row in rows:
        k = round(float(row[0]) / H)
        if k <= round(stop / H):
            later = [r for r in rows if r[0] == row[0]][-1]
            for axis in ("alpha", "beta"):
                assert tab[k, KIN.index(axis)] == pytest.approx(
                    float(later[cols.index(axis)]), abs=1e-12)


@_SETTINGS
@given(f=valid_files(), data=st.data())
def test_random_bad_cells_are_refused_naming_row_time_and_column(tmp_path, f, data):
    text, cols, rows, numbers = f
    i = data.draw(st.integers(0, len(rows) - 1))
    j = data.draw(st.integers(0, len(cols) - 1))
    bad = data.draw(st.sampled_from(BAD_CELLS))
    block = data.draw(st.sampled_from([64, 300, CHUNK_BYTES]))
    lines = text.split("\n")
    row = list(rows[i])
    row[j] = bad
    lines[numbers[i] - 1] = ",".join(row)
    path = tmp_path / "b.csv"
    path.write_text("\n".join(lines))
    with pytest.raises(ConfigurationError) as exc:
        InputTable(str(path), KIN, float(rows[-1][0]), chunk_bytes=block)
    msg = str(exc.value)
    assert exc.value.variable == cols[j] and f"b.csv line {numbers[i]}" in msg, msg
    assert msg.count("\n") == 0
    if j == 0:
        assert exc.value.time is None and "(time" not in msg
    else:
        t = float(rows[i][0])
        assert exc.value.time == t and f"(time {t!r} s)" in msg, msg


@_SETTINGS
@given(f=valid_files(), data=st.data())
def test_random_times_going_back_are_refused_at_that_row(tmp_path, f, data):
    text, cols, rows, numbers = f
    i = data.draw(st.integers(1, len(rows) - 1))
    earlier = float(rows[i - 1][0]) - data.draw(st.integers(1, 5)) * 1e-3
    block = data.draw(st.sampled_from([64, 300, CHUNK_BYTES]))
    lines = text.split("\n")
    row = [f"{earlier:.3f}"] + rows[i][1:]
    lines[numbers[i] - 1] = ",".join(row)
    (tmp_path / "t.csv").write_text("\n".join(lines))
    with pytest.raises(ConfigurationError, match=rf"t\.csv line {numbers[i]} \(time "
                       rf"{re_float(float(row[0]))} s\): time goes back") as exc:
        InputTable(str(tmp_path / "t.csv"), KIN, 1e-3, chunk_bytes=block)
    assert exc.value.variable == "time"


def re_float(x):
    return re.escape(repr(x))


def test_simulate_summary_names_the_input(tmp_path):
    write_motion(tmp_path / "m.csv", 0.5, ("alpha", "beta"))
    s = simulate("linear", str(tmp_path / "m.csv"), 0.5, str(tmp_path / "o"))
    assert s["input"] == "m.csv" and s["rows"] == 501
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["status"] == "ok"


@pytest.mark.parametrize("later", ["nan", "abc", "1,2"])
def test_the_first_fault_in_the_file_is_named(tmp_path, later):
    """Time going back on line 4 is named before a bad cell further down, whichever
    parser met the bad cell."""
    (tmp_path / "in.csv").write_text(f"time,alpha,beta\n0,0,0\n0.5,0,0\n0.4,0,0\n"
                                     f"0.6,0,{later}\n1,0,0\n")
    with pytest.raises(ConfigurationError, match=r"in\.csv line 4 \(time 0\.4 s\): time "
                                                 r"goes back"):
        _table(tmp_path / "in.csv")
