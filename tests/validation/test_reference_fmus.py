"""The FMI standard's own test FMUs (Modelica Reference-FMUs, ../shared/reference-fmus/),
FMI 2.0 and 3.0, each interface they have, run through ``cosim.fmu`` and compared with
``fmpy.simulate_fmu`` on the same 10 ms grid: Co-Simulation to 1e-9, Model Exchange
against CVode at relative tolerance 1e-10."""

import math
from pathlib import Path

import numpy as np
import pytest

import cosim

REF = Path(__file__).resolve().parents[2].parent / "shared" / "reference-fmus"
pytestmark = pytest.mark.skipif(not REF.is_dir(), reason=f"no Reference-FMUs at {REF} "
                                "(the shared test data is not beside this checkout)")
H = 0.01


def _path(version: str, model: str) -> str:
    return str(REF / version / f"{model}.fmu")


def _ours(path, kind, stop, **kw):
    m = cosim.Master(h=H)
    c = m.add(cosim.fmu(path, name="m", kind=kind, isolate=False, **kw))
    return m.run(stop), c


def _fmpy(path, kind, stop):
    import fmpy
    extra = {"solver": "CVode", "relative_tolerance": 1e-10} if kind == "ModelExchange" else {}
    ref = fmpy.simulate_fmu(path, stop_time=stop, output_interval=H, fmi_type=kind, **extra)
    # fmpy writes a row before and after each event at its time: the grid keeps the last
    t = ref["time"]
    return ref[np.r_[t[1:] != t[:-1], True]]


def _max_diff(r, ref) -> dict:
    """Per output, the largest difference on the grid times both have."""
    idx = np.minimum(np.searchsorted(ref["time"], r.time - 1e-9), len(ref) - 1)
    on = np.abs(ref["time"][idx] - r.time) < 1e-9
    assert on.sum() == len(r.time)
    out = {}
    for sig in r.signals:
        name = sig.split(".", 1)[1]
        if name in ref.dtype.names:
            out[name] = float(np.abs(r[sig] - ref[name][idx].astype(float)).max())
    assert out
    return out


CASES = [(v, m) for v in ("2", "3") for m in ("BouncingBall", "Dahlquist", "VanDerPol",
                                               "Feedthrough")] + [("2", "Resource")]


@pytest.mark.parametrize("version,model", CASES)
def test_co_simulation_agrees_with_fmpy(version, model):
    path = _path(version, model)
    r, _ = _ours(path, "CoSimulation", 2.0)
    assert r.status == "ok"
    for name, d in _max_diff(r, _fmpy(path, "CoSimulation", 2.0)).items():
        assert d <= 1e-9, (name, d)


@pytest.mark.parametrize("version,model,tol", [
    (v, m, t) for v in ("2", "3") for m, t in (("Dahlquist", 1e-8), ("VanDerPol", 1e-6),
                                               ("Feedthrough", 1e-12))] + [
    ("2", "Resource", 1e-12)])
def test_model_exchange_agrees_with_cvode(version, model, tol):
    path = _path(version, model)
    r, _ = _ours(path, "ModelExchange", 2.0)
    assert r.status == "ok"
    for name, d in _max_diff(r, _fmpy(path, "ModelExchange", 2.0)).items():
        assert d <= tol, (name, d)


def _bounce_times(h0=1.0, g=9.81, e=0.7, n=10):
    """The exact bounces of a ball dropped from h0 at rest, restitution e."""
    t = [math.sqrt(2 * h0 / g)]
    v = g * t[0]
    for _ in range(n - 1):
        v *= e
        t.append(t[-1] + 2 * v / g)
    return t


@pytest.mark.parametrize("version", ["2", "3"])
def test_bouncing_ball_model_exchange_bounces_at_the_exact_times(version):
    """Each state event is found once, on the far side of its crossing (the FMU bounces
    only when h <= 0 and v < 0): the ball bounces, at the times of the closed form, and
    its path is CVode's."""
    path = _path(version, "BouncingBall")
    r, c = _ours(path, "ModelExchange", 3.0)
    d = _max_diff(r, _fmpy(path, "ModelExchange", 3.0))
    assert d["h"] < 2e-3 and d["v"] < 2e-3
    bounces = [t for comp, t, kind in r.events if kind == "state"]
    assert all(comp == "m" for comp, _, _ in r.events)
    exact = _bounce_times(n=len(bounces))
    assert len(bounces) >= 8
    # the FMU stops the ball once a bounce is too slow: compare the bounces it made
    assert np.max(np.abs(np.array(bounces) - exact)) < 1e-6
    assert np.all(np.diff(bounces) > 0)


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_stair_ends_the_run_itself_at_9_s_and_that_is_a_normal_end(version, kind):
    path = _path(version, "Stair")
    r, _ = _ours(path, kind, 10.0)
    assert r.status == "ended" and r.error is None
    assert r.metrics["status_at_s"] == pytest.approx(9.0) and r.time[-1] == pytest.approx(9.0)
    ref = _fmpy(path, kind, 10.0)
    assert ref["time"][-1] == pytest.approx(9.0)
    n = len(r.time) - 1
    assert np.array_equal(r["m.counter"][:n], ref["counter"][:n])   # the counter exactly
    # at 9 s the last event has counted (10), as fmpy's Co-Simulation run shows; fmpy's
    # Model Exchange run stops before that event's outputs
    assert r["m.counter"][-1] == _fmpy(path, "CoSimulation", 10.0)["counter"][-1] == 10
    if kind == "ModelExchange":
        times = [t for _, t, k in r.events if k == "time"]
        assert times == pytest.approx([float(i) for i in range(1, 10)], abs=1e-12)


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_feedthrough_passes_every_input_through_discrete_ones_in_event_mode(version, kind):
    """Discrete inputs (a discrete Float64, Int32, Boolean) change only in event mode
    under Model Exchange: each change is an input event, and every output is its input
    at the same tick."""
    path = _path(version, "Feedthrough")
    m = cosim.Master(h=H)
    c = m.add(cosim.fmu(path, name="m", kind=kind, isolate=False))

    def step(t):
        return float(int(t * 10))
    src = {"Float64_continuous_input": lambda t: math.sin(t),
           "Float64_discrete_input": step, "Int32_input": step,
           "Boolean_input": lambda t: float(int(t * 10) % 2)}
    if version == "3":  # a Float32 is no integer: 0.25 steps pass as they are
        src["Float32_continuous_input"] = lambda t: 0.25 * int(t * 10)
    m.add(cosim.Signal("src", src))
    for port in src:
        m.connect(f"src.{port}", f"m.{port}")
    r = m.run(1.0)
    for port in src:
        out = port.replace("input", "output")
        assert np.array_equal(r[f"m.{out}"], r[f"src.{port}"]), (port, out)
    if kind == "ModelExchange":
        changes = [t for _, t, k in r.events if k == "input"]
        assert changes == pytest.approx([0.1 * i for i in range(1, 11)], abs=1e-9)


def test_clocks_is_refused_in_one_line():
    with pytest.raises(cosim.ConfigurationError, match=r"Clocks\.fmu supports neither "
                       r"Co-Simulation nor Model Exchange"):
        cosim.fmu(_path("3", "Clocks"), name="m", isolate=False)


@pytest.mark.parametrize("kind,tol", [("CoSimulation", 1e-9), ("ModelExchange", 1e-8)])
def test_roberts_starts_at_its_experiments_start_time(kind, tol):
    """Roberts' experiment starts at t = 1e-5 s: the run starts there too (ticks count
    from it), and agrees with fmpy over its first second."""
    import fmpy
    path = _path("3", "Roberts")
    t0 = float(fmpy.read_model_description(path).defaultExperiment.startTime)
    assert t0 == 1e-5
    m = cosim.Master(h=H)
    m.add(cosim.fmu(path, name="m", kind=kind, isolate=False))
    r = m.run(t0 + 1.0, start_time=t0)
    assert r.time[0] == t0 and r.time[-1] == pytest.approx(t0 + 1.0, abs=1e-15)
    extra = {"solver": "CVode", "relative_tolerance": 1e-10} if kind == "ModelExchange" else {}
    ref = fmpy.simulate_fmu(path, start_time=t0, stop_time=t0 + 1.0, output_interval=H,
                            fmi_type=kind, **extra)
    t = ref["time"]
    for name, d in _max_diff(r, ref[np.r_[t[1:] != t[:-1], True]]).items():
        assert d <= tol, (name, d)


@pytest.mark.parametrize("kind,tol", [("CoSimulation", 1e-12), ("ModelExchange", 1e-7)])
def test_statespace_arrays_are_ports_named_by_element(kind, tol):
    """FMI 3.0 arrays: u and y (sized by the structural parameters m, r) are a port per
    element, 1-based, as SSP and Modelica name them; y agrees with fmpy's array."""
    path = _path("3", "StateSpace")
    r, c = _ours(path, kind, 1.0)
    assert c.inputs == ("u[1]", "u[2]", "u[3]") and c.outputs == ("y[1]", "y[2]", "y[3]")
    ref = _fmpy(path, kind, 1.0)
    y = np.column_stack([r[f"m.y[{i}]"] for i in (1, 2, 3)])
    assert np.abs(y - ref["y"]).max() <= tol
    # the start value "1 2 3" of u reaches each element: y = C x + D u, D = I at first
    assert list(y[0]) == [1.0, 2.0, 3.0]


def test_array_parameters_take_lists_and_mapping_works_per_element():
    """A, B, C, D as nested lists (row-major), x0 as a list: with A = -I, B = I, C = I,
    D = 0 and u = (1, 2, 3) held, y(t) = u (1 - exp(-t)); an element mapped to our name."""
    path = _path("3", "StateSpace")
    eye = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    settings = {"A": [[-1, 0, 0], [0, -1, 0], [0, 0, -1]], "B": eye, "C": eye,
                "D": [[0] * 3] * 3, "x0": [0, 0, 0]}
    for kind in ("CoSimulation", "ModelExchange"):
        m = cosim.Master(h=H)
        c = m.add(cosim.fmu(path, name="m", kind=kind, isolate=False, settings=settings,
                            mapping={"y_mid": "y[2]"}))
        assert c.outputs == ("y[1]", "y_mid", "y[3]")
        r = m.run(1.0)
        t = r.time
        for i, name in enumerate(("y[1]", "y_mid", "y[3]")):
            want = (i + 1) * (1 - np.exp(-t))
            assert np.abs(r[f"m.{name}"] - want).max() < (1e-3 if kind == "CoSimulation"
                                                         else 1e-8), (kind, name)
    with pytest.raises(cosim.ConfigurationError, match=r"variable 'A': .*A takes 9 values "
                       r"\(dimensions 3x3\), got 4 \(expected a list of 9 values, row-major\)"):
        cosim.fmu(path, name="m", isolate=False, settings={"A": [1, 2, 3, 4]})


def test_fmi3_types_strings_binaries_and_ranges():
    """Every FMI 3.0 number type is a port; String and Binary are settable but no port;
    a value that does not fit its type, or an integer port beyond 2^53 (a port carries a
    float), is refused in one line naming the variable."""
    path = _path("3", "Feedthrough")

    def make(**settings):
        return cosim.fmu(path, name="m", isolate=False, settings=settings)
    c = make(String_input="hello", Binary_input="0a0b", Int64_input=2 ** 50,
             UInt8_input=255, Float32_discrete_input=0.5)
    m = cosim.Master(h=H)
    m.add(c)
    r = m.run(0.02)
    assert r["m.Int64_output"][0] == 2 ** 50 and r["m.UInt8_output"][0] == 255
    assert r["m.Float32_discrete_output"][0] == 0.5
    assert "m.String_output" not in r.signals
    for settings, match in (
            ({"Int8_input": 300}, r"variable 'Int8_input': .*Int8_input=300 does not fit "
                                  r"Int8 \(expected an integer in \[-128, 127\]\)"),
            ({"UInt8_input": -1}, r"UInt8_input=-1 does not fit UInt8"),
            ({"Int64_input": 2 ** 60}, r"variable 'Int64_input': .*does not fit Int64 "
                                       r"carried as a float \(expected an integer in "
                                       r"\[-9007199254740992, 9007199254740992\]\)"),
            ({"Int32_input": "1.5"}, r"Int32_input='1\.5' is not a Int32")):
        with pytest.raises(cosim.ConfigurationError, match=match):
            make(**settings)
    m = cosim.Master(h=H)
    m.add(make())
    with pytest.raises(cosim.ConfigurationError, match=r"variable 'String_output': .*output "
                       r"'String_output' is a String, which is no port"):
        m.connect("m.String_output", "m.Float64_continuous_input")
    # an integer input that the connection carries out of range: one line, at the step
    m = cosim.Master(h=H)
    m.add(make())
    m.add(cosim.Signal("s", {"x": lambda t: 300.0}))
    m.connect("s.x", "m.Int8_input")
    with pytest.raises(cosim.SimulationError, match=r"variable 'Int8_input': .*input 300 "
                       r"does not fit Int8 \(expected an integer in \[-128, 127\]\)"):
        m.run(0.02)


@pytest.mark.parametrize("version", ["2", "3"])
def test_a_start_value_the_fmu_takes_as_given_is_a_setting(version):
    """BouncingBall's h has initial="exact": dropped from 2 m it bounces first at
    sqrt(2 h / g)."""
    path = _path(version, "BouncingBall")
    m = cosim.Master(h=H)
    m.add(cosim.fmu(path, name="m", kind="ModelExchange", isolate=False,
                    settings={"h": 2.0}))
    r = m.run(1.0)
    assert r["m.h"][0] == 2.0
    first = next(t for _, t, k in r.events if k == "state")
    assert first == pytest.approx(math.sqrt(2 * 2.0 / 9.81), abs=1e-9)


def test_simulate_of_a_bare_fmu_starts_at_its_default_experiment(tmp_path):
    """``simulate`` takes a user's FMU's DefaultExperiment startTime (Roberts: 1e-5 s):
    the record starts there, and is the master's run from that start time to the bit."""
    from cosim.studies.simulate import simulate
    path = _path("3", "Roberts")
    (tmp_path / "in.csv").write_text("time\n0\n2\n")   # Roberts has no inputs
    t0, stop = 1e-5, 1e-5 + 1.0
    summary = simulate(path, str(tmp_path / "in.csv"), stop, str(tmp_path / "o"),
                       {"fmu:isolate": "false"}, h=H)
    assert summary["start_time_s"] == t0 and summary["status"] == "ok"
    rows = np.loadtxt(tmp_path / "o" / "trajectory.csv", delimiter=",", skiprows=1)
    m = cosim.Master(h=H)
    m.add(cosim.plant(path, {"fmu:isolate": "false"}, name="m"))  # the plant simulate makes
    r = m.run(stop, start_time=t0)
    assert rows[0, 0] == pytest.approx(t0, abs=1e-12) and len(rows) == len(r) == 101
    for j, name in enumerate(("y1", "y2", "y3"), start=1):  # CSV: repr, round trip exact
        assert np.array_equal(rows[:, j], r[f"m.{name}"]), name
