"""The plants as FMUs (models/fmu, cosim.models.fmu.build) and FMUs as components (cosim.fmi).

Checks: the build and its cache; fmpy's validator; fmpy's own importer in Co-Simulation
and Model Exchange (CVode) against the Python models; the master with the FMU components
(CS and ME) against the Python models on smooth excitations over 10 s; libcosim (an
independent FMI 2.0 importer) on the same runs; the ball leaving the plate; FMU states;
the wrapper's state machine; refusals of bad FMUs and mappings with exit status 2.
The build is cached (build/fmu of the checkout), so only the first session compiles.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import warnings
import zipfile

import numpy as np
import pytest
from scipy.linalg import solve_continuous_are

from cosim import cli
from cosim.models.fmu import build as fmu_build
from cosim import models as M
from cosim.core.component import Component
from cosim.blocks.sources import Signal
from cosim.core.errors import ConfigurationError, CosimError
from cosim.models.plate import BallOffPlate
from cosim.fmi.cosim_slave import CoSimulationFMU
from cosim.plants.fmu_plants import make_fmu_plant
from cosim.core.master import Master
from cosim.core.observers import Recorder
from cosim.plants import registry
from helpers import read_csv_columns

KIN = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")
POS = ("u", "v", "u_dot", "v_dot")
KER_OUT = ("u", "v", "u_dot", "v_dot", "theta_x", "theta_y", "theta_x_dot", "theta_y_dot")
H = 1e-3


# --- excitations and reference runs ----------------------------------------------------

def smooth(t):
    """Two-axis plate motion A (cos wt - cos 2wt): starts at rest, zero mean, bounded ball."""
    out = []
    for A, w in ((0.04, 3.0), (0.05, 2.0)):
        c1, c2, s1, s2 = math.cos(w * t), math.cos(2 * w * t), math.sin(w * t), math.sin(2 * w * t)
        out += [A * (c1 - c2), A * (-w * s1 + 2 * w * s2), A * (-w * w * c1 + 4 * w * w * c2)]
    return out


def smooth_source():
    return Signal("input", {n: (lambda t, i=i: smooth(t)[i]) for i, n in enumerate(KIN)})


def _gains(J_plate, arm):
    """LQR gains of one linearised axis of Ker's plant (state x, x', theta, theta')."""
    b, g = M.ker.KER_BALL, 9.81
    Jx = J_plate + b.J
    A = np.array([[0, 1, 0, 0], [0, 0, -b.c * g, 0], [0, 0, 0, 1], [-b.m * g / Jx, 0, 0, 0]])
    B = np.array([[0.0], [0.0], [0.0], [arm / Jx]])
    P = solve_continuous_are(A, B, np.diag([400.0, 10.0, 10.0, 1.0]), np.array([[1.0]]))
    return (B.T @ P).ravel()


_P = M.KerParams()
KX, KY = _gains(_P.J_px, _P.a1), _gains(_P.J_py, _P.b2)


def ker_control(t, y):
    """Forces of a 1 ms state feedback tracking smooth references (Ker's plant is open-loop
    unstable, ~5 1/s, so a 10 s comparison needs the loop closed)."""
    u, v, ud, vd, tx, ty, txd, tyd = y
    ur, urd = 0.05 * math.sin(t), 0.05 * math.cos(t)
    vr, vrd = 0.04 * (1 - math.cos(0.7 * t)), 0.028 * math.sin(0.7 * t)
    F1 = -(KX[0] * (u - ur) + KX[1] * (ud - urd) + KX[2] * tx + KX[3] * txd)
    F2 = -(KY[0] * (v - vr) + KY[1] * (vd - vrd) + KY[2] * ty + KY[3] * tyd)
    return [F1, F2]


class KerController(Component):
    name = "controller"
    feedthrough = True
    inputs = KER_OUT
    outputs = ("F1", "F2")

    def setup(self, h):
        self.h = h
        self._y = [0.0, 0.0]

    def set_inputs(self, values):
        self._w = list(values)

    def do_step(self, tick, n):
        self._y = ker_control(tick * self.h, self._w)

    def get_outputs(self):
        return self._y


def run_open_loop(plant, T):
    m = Master(h=H)
    m.add(smooth_source())
    p = m.add(plant)
    for s in p.inputs:
        m.connect(f"input.{s}", f"plant.{s}")
    rec = Recorder([f"plant.{o}" for o in POS])
    m.observe(rec)
    m.run(T)
    return rec.data[:rec.rows].copy()


def run_ker_loop(plant, T):
    m = Master(h=H)
    m.add(KerController())
    p = m.add(plant)
    for s in KER_OUT:
        m.connect(f"plant.{s}", f"controller.{s}")
    m.connect("controller.F1", "plant.F1")
    m.connect("controller.F2", "plant.F2")
    rec = Recorder([f"plant.{o}" for o in KER_OUT])
    m.observe(rec)
    m.run(T)
    return rec.data[:rec.rows].copy()


def pos_err(a, b):
    """Largest difference of the ball position (u, v; m)."""
    n = min(len(a), len(b))
    return float(np.abs(a[:n, :2] - b[:n, :2]).max())


# --- fixtures --------------------------------------------------------------------------

@pytest.fixture(scope="session")
def fmus():
    """Every FMU of models/fmu, FMI 2.0 and 3.0 (built on the first session, then from
    the cache)."""
    return {(f.name, f.fmi_version): f.path for f in fmu_build.build_all()}


@pytest.fixture(scope="module")
def py_ref():
    """The Python models (ModelPlant, 4 RK4 sub-steps per 1 ms tick = the FMUs' default
    0.25 ms) over 10 s."""
    out = {name: run_open_loop(registry.plant(name, {"substeps": 4}), 10.0)
           for name in ("reduced", "linear", "linear-di")}
    out["ker"] = run_ker_loop(registry.plant("ker", {"substeps": 4}), 10.0)
    return out


@pytest.fixture(scope="module")
def cs_runs(fmus):
    """The FMUs in the master (Co-Simulation, FMI 2.0 and 3.0) over 10 s."""
    out = {}
    for pre in ("fmu", "fmu3"):
        for name in ("reduced", "linear", "linear-di"):
            out[pre, name] = run_open_loop(make_fmu_plant(f"{pre}:{name}"), 10.0)
        out[pre, "ker"] = run_ker_loop(make_fmu_plant(f"{pre}:ker"), 10.0)
    return out


def _libcosim():
    try:
        from libcosimpy.CosimExecution import CosimExecution  # noqa: F401
        return True, ""
    except Exception as exc:  # not installed, or its native library does not load
        return False, f"libcosimpy is not usable here ({type(exc).__name__}: {exc})"


# --- the build -------------------------------------------------------------------------

def test_build_is_cached_and_rebuilt_when_a_source_changes(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(fmu_build.source_dir(), src)
    out = tmp_path / "out"
    a = fmu_build.build("linear", "2.0", out, src=src)
    stamp = a.path.stat().st_mtime_ns
    guid = zipfile.ZipFile(a.path).read("modelDescription.xml")
    b = fmu_build.build("linear", "2.0", out, src=src)
    assert b.path == a.path and b.path.stat().st_mtime_ns == stamp  # cached: not rebuilt
    with open(src / "linear" / "model.c", "a") as fh:
        fh.write("\n/* a change */\n")
    c = fmu_build.build("linear", "2.0", out, src=src)
    assert c.path.stat().st_mtime_ns != stamp
    assert zipfile.ZipFile(c.path).read("modelDescription.xml") != guid  # new GUID
    names = zipfile.ZipFile(c.path).namelist()
    assert "binaries/linux64/ballplate_linear.so" in names
    assert {"sources/fmu_core.c", "sources/fmi2Functions.c", "sources/model.c",
            "sources/variables.c", "sources/variables.h", "sources/fmi2Functions.h"} <= set(names)


def test_fmu_archives_have_the_layout_of_their_version(fmus):
    for (name, ver), path in fmus.items():
        names = set(zipfile.ZipFile(path).namelist())
        plat = "linux64" if ver == "2.0" else "x86_64-linux"
        assert f"binaries/{plat}/ballplate_{name}.so" in names
        assert ("sources/buildDescription.xml" in names) == (ver == "3.0")


def test_sources_in_the_fmu_rebuild_the_same_binary(fmus, tmp_path):
    """sources/ alone is enough: compile it and the library gives the same results."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    path = fmus["reduced", "2.0"]
    with zipfile.ZipFile(path) as zf:
        zf.extractall(tmp_path / "x")
    srcs = sorted(str(p) for p in (tmp_path / "x" / "sources").glob("*.c"))
    lib = tmp_path / "rebuilt.so"
    subprocess.run([fmu_build.compiler(), "-shared", "-fPIC", "-O2", "-ffp-contract=off",
                    "-I", str(tmp_path / "x" / "sources"), *srcs, "-o", str(lib), "-lm"],
                   check=True)
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    results = []
    for lib_path in (None, str(lib)):
        s = FMU2Slave(guid=md.guid, unzipDirectory=str(tmp_path / "x"),
                      modelIdentifier="ballplate_reduced", instanceName="r", libraryPath=lib_path)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        for k in range(300):
            s.setReal([vr[n] for n in KIN], smooth(k * H))
            s.doStep(k * H, H)
        results.append(s.getReal([vr[n] for n in POS]))
        s.terminate()
        s.freeInstance()
    assert results[0] == results[1] and abs(results[0][0]) > 1e-4


def test_fmu_list_json_and_build_print_the_fmus(capsys):
    assert cli.main(["fmu", "list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    blocks = ("servo", "state_feedback", "ref_step", "ref_sine", "ref_circle")
    assert sorted((r["name"], r["fmi_version"]) for r in rows) == sorted(
        (m, v) for m in ("reduced", "linear", "ker", "full", "beam", "ker_full") + blocks
        for v in ("2.0", "3.0"))
    for r in rows:
        kinds = ["CoSimulation"] if r["name"] in blocks else ["CoSimulation", "ModelExchange"]
        assert r["kinds"] == kinds and r["path"].endswith(".fmu")
    assert cli.main(["fmu", "build"]) == 0
    paths = capsys.readouterr().out.split()
    assert sorted(paths) == sorted(r["path"] for r in rows)


# --- validation and fmpy's importer ----------------------------------------------------

def test_validate_fmu_reports_no_problem(fmus):
    from fmpy.validation import validate_fmu
    for key, path in fmus.items():
        assert validate_fmu(str(path)) == [], key


def test_model_description_is_complete(fmus):
    from fmpy import read_model_description
    md = read_model_description(str(fmus["reduced", "2.0"]))
    v = {x.name: x for x in md.modelVariables}
    assert [o.variable.name for o in md.outputs] == list(POS) + ["F_n", "F_t"]
    assert v["F_n"].unit == "N" and v["F_t"].unit == "N"
    assert [d.variable.name for d in md.derivatives] == [f"der({s})" for s in POS]
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert md.modelExchange.canGetAndSetFMUstate and md.numberOfEventIndicators == 2
    for name in ("ball.m", "ball.r", "ball.hollow", "d", "g", "plate.half_u", "plate.half_v"):
        assert v[name].causality == "parameter" and v[name].variability == "tunable", name
        assert v[name].description, name
    assert v["alpha"].unit == "rad" and v["alpha_ddot"].unit == "rad/s2"
    assert v["u_dot"].unit == "m/s" and v["ball.m"].start == "0.01"
    md3 = read_model_description(str(fmus["ker", "3.0"]))
    v3 = {x.name: x for x in md3.modelVariables}
    assert [o.variable.name for o in md3.outputs] == list(KER_OUT) + ["F_n", "F_t"]
    assert v3["F1"].unit == "N" and v3["F1"].causality == "input"
    assert md3.coSimulation.canGetAndSetFMUstate and md3.coSimulation.canSerializeFMUstate
    assert len(md3.eventIndicators) == 2


CONST = {  # constant inputs: exact under any input hold, so CS and ME compare to Python
    "reduced": {"alpha": 0.012, "beta": -0.02, "u0": 0.01, "v0": -0.02, "u_dot0": 0.03,
                "v_dot0": 0.01},
    "linear": {"alpha": 0.012, "beta": -0.02, "u0": 0.01, "v_dot0": 0.01},
    "ker": {"F1": 0.002, "F2": -0.003, "u0": 0.001, "v_dot0": 0.002, "theta_x_dot0": 0.01,
            "plate.half_u": float("inf"), "plate.half_v": float("inf")},
}


def _python_const(name, values, T, r_term=True):
    plant = "linear-di" if name == "linear" and not r_term else name
    inputs = {k: v for k, v in values.items() if k in KIN + ("F1", "F2")}
    settings = {k: str(v) for k, v in values.items() if k not in inputs}
    p = registry.plant(plant, {**settings, "substeps": 4}, initial_inputs=inputs)
    p.setup(H)
    w = list(p.w)
    rows = [list(p.get_outputs())]
    for k in range(round(T / H)):
        p.set_inputs(w)
        p.do_step(k, 1)
        rows.append(list(p.get_outputs()))
    return np.array(rows)


@pytest.mark.parametrize("ver", ["2.0", "3.0"])
@pytest.mark.parametrize("name", ["reduced", "linear", "ker"])
def test_fmpy_simulates_cs_and_me_like_the_python_model(fmus, name, ver):
    from fmpy import simulate_fmu
    T = 1.0
    ref = _python_const(name, CONST[name], T)
    # the contact force F_n, F_t after the states: its C twin against the Python form
    outs = (KER_OUT if name == "ker" else POS) + ("F_n", "F_t")
    m_g = (M.KER_BALL if name == "ker" else M.Ball()).m * 9.81     # default balls
    for kind, tol in (("CoSimulation", 1e-8), ("ModelExchange", 1e-7)):
        r = simulate_fmu(str(fmus[name, ver]), fmi_type=kind, stop_time=T, output_interval=H,
                         start_values=CONST[name], solver="CVode", relative_tolerance=1e-10,
                         output=list(outs))
        got = np.stack([r[o] for o in outs], axis=1)
        assert got.shape == ref.shape, kind
        assert np.abs(got[:, :2]).max() > 1e-3  # the ball moved
        assert pos_err(got, ref) <= tol, (kind, pos_err(got, ref))
        f_err = float(np.abs(got[:, -2:] - ref[:, -2:]).max())
        assert np.abs(got[:, -2]).min() > 0.9 * m_g      # the ball presses on the plate
        # CS: the same states, so the same force to round-off; ME: CVode's tolerance
        assert f_err <= (1e-12 if kind == "CoSimulation" else 1e-6) * m_g, (kind, f_err)


@pytest.mark.parametrize("ver", ["2.0", "3.0"])
def test_fmpy_cs_with_a_smooth_input_table_matches_python_over_10s(fmus, py_ref, ver):
    from fmpy import simulate_fmu
    n = 10_000
    sig = np.array([tuple([k * H] + smooth(k * H)) for k in range(n + 1)],
                   dtype=[("time", float)] + [(s, float) for s in KIN])
    for name, starts in (("reduced", {}), ("linear", {}), ("linear-di", {"r_term": False})):
        model = "linear" if name == "linear-di" else name
        r = simulate_fmu(str(fmus[model, ver]), fmi_type="CoSimulation", stop_time=10.0,
                         output_interval=H, input=sig, start_values=starts, output=list(POS))
        got = np.stack([r[o] for o in POS], axis=1)
        assert got.shape == py_ref[name].shape
        assert pos_err(got, py_ref[name]) <= 1e-8, name


# --- the FMU components in the master --------------------------------------------------

@pytest.mark.parametrize("pre", ["fmu", "fmu3"])
@pytest.mark.parametrize("name", ["reduced", "linear", "linear-di", "ker"])
def test_cs_component_matches_python_over_10s(cs_runs, py_ref, pre, name):
    got, ref = cs_runs[pre, name], py_ref[name]
    assert got.shape == ref.shape == (10_001, 8 if name == "ker" else 4)
    assert np.abs(ref[:, :2]).max() > 0.03  # a real excitation, not a ball at rest
    assert pos_err(got, ref) <= 1e-8


def test_the_models_differ_so_the_comparisons_can_fail(py_ref):
    assert pos_err(py_ref["linear"], py_ref["linear-di"]) > 1e-5
    assert pos_err(py_ref["reduced"], py_ref["linear-di"]) > 1e-4


def test_me_component_matches_python(py_ref, fmus):
    """Model Exchange through FMU2Model / FMU3Model integrated by scipy (DOP853, rtol 1e-10),
    inputs extrapolated like the Python model: reduced over 10 s, the others shorter."""
    got = run_open_loop(make_fmu_plant("fmu3-me:reduced"), 10.0)
    assert pos_err(got, py_ref["reduced"]) <= 1e-7
    got = run_open_loop(make_fmu_plant("fmu-me:linear"), 2.0)
    assert pos_err(got, py_ref["linear"]) <= 1e-7
    got = run_ker_loop(make_fmu_plant("fmu-me:ker"), 2.0)
    assert pos_err(got, py_ref["ker"]) <= 1e-7


def test_only_a_plate_plant_moves_its_inputs_inside_a_step(fmus):
    """The plate's motion inside a step (angle, rate, acceleration triples) belongs to
    the plate plants: the same Model Exchange FMU as a generic component holds its
    inputs, as any user's FMU named X, X_dot, X_ddot must be held."""
    from cosim.fmi import fmu
    plant = make_fmu_plant("fmu-me:reduced")
    generic = fmu(plant.path, name="plant", kind="ModelExchange", isolate=False)
    w = [0.0, 0.0, 0.0, 0.0, 0.5, 20.0]   # beta starts level, turning and speeding up
    out = []
    for comp in (plant, generic):
        comp.setup(H)
        comp.set_inputs(w)
        for k in range(10):
            comp.do_step(10 * k, 10)
            comp.set_inputs(w)
        out.append(list(comp.get_outputs()))
        comp.terminate()
    ref = registry.plant("reduced")
    ref.setup(H)
    ref.set_inputs(w)
    for k in range(10):
        ref.do_step(10 * k, 10)
        ref.set_inputs(w)
    u = plant.outputs.index("u")
    assert abs(out[0][u] - ref.get_outputs()[u]) < 1e-9      # the plate plant moves it
    assert abs(out[1][u] - out[0][u]) > 1e-6                 # the generic FMU holds it


def test_substeps_set_the_fmus_rk4_step(fmus):
    ref1 = run_open_loop(registry.plant("reduced", {"substeps": 1}), 2.0)
    ref4 = run_open_loop(registry.plant("reduced", {"substeps": 4}), 2.0)
    assert pos_err(ref1, ref4) > 0  # 1 ms and 0.25 ms RK4 differ (slightly)
    got = run_open_loop(make_fmu_plant("fmu:reduced", {"substeps": "1"}), 2.0)
    assert pos_err(got, ref1) <= 1e-15 < pos_err(got, ref4)


def test_tunable_parameter_changes_between_steps(fmus):
    """g set to 0 during the run: on a level plate the ball then keeps its velocity."""
    c = make_fmu_plant("fmu:reduced", {"u_dot0": "0.1"})
    c.setup(H)
    c.set_inputs([0.0] * 6)
    for k in range(100):
        c.do_step(k, 1)
    c.set_value("g", 0.0)
    c.set_value("d", 0.1)
    c.set_inputs([0.0, 0.0, 0.0, 0.02, 0.0, 0.0])  # tilted, but no gravity
    for k in range(100, 200):
        c.do_step(k, 1)
    u, v, ud, vd, F_n, F_t = c.get_outputs()
    c.terminate()
    assert ud == pytest.approx(0.1, abs=1e-12) and u == pytest.approx(0.02, abs=1e-12)
    # without gravity, on a plate at rest, the ball that keeps its velocity needs no force
    assert F_n == 0.0 and F_t == 0.0


# --- libcosim, an independent importer --------------------------------------------------

def _libcosim_run(path, T, starts=None, inputs=None, controller=None):
    """Run an FMI 2.0 FMU in libcosim at 1 ms: inputs from ``inputs(t)`` or from
    ``controller(t, outputs)``, set through an override manipulator before each step."""
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    log_output_level(CosimLogLevel.ERROR)
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    in_vr = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    out_vr = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    ex = CosimExecution.from_step_size(int(round(H * 1e9)))
    slave = CosimLocalSlave(fmu_path=str(path), instance_name="plant")
    idx = ex.add_local_slave(slave)
    man = CosimManipulator.create_override()
    ex.add_manipulator(man)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    for name, val in (starts or {}).items():
        ok = (ex.boolean_initial_value(idx, vr[name], val) if isinstance(val, bool)
              else ex.real_initial_value(idx, vr[name], float(val)))
        assert ok, name
    y = [0.0] * len(out_vr)
    w = inputs(0.0) if inputs else controller(0.0, y)
    for r, val in zip(in_vr, w):
        assert ex.real_initial_value(idx, r, val)
    rows = [y]
    for k in range(1, round(T / H) + 1):
        assert ex.step(1), f"libcosim step {k} failed"
        y = obs.last_real_values(idx, out_vr)
        rows.append(y)
        w = inputs(k * H) if inputs else controller(k * H, y)
        man.slave_real_values(idx, in_vr, w)
    del slave
    return np.array(rows)


def test_fmus_run_unchanged_in_libcosim(fmus, py_ref, cs_runs):
    ok, why = _libcosim()
    if not ok:
        warnings.warn(why + ": the libcosim cross-check is skipped")
        pytest.skip(why)
    for name, starts in (("reduced", {}), ("linear", {}), ("linear-di", {"r_term": False})):
        model = "linear" if name == "linear-di" else name
        # the positions and velocities (the contact force is checked against fmpy's runs)
        got = _libcosim_run(fmus[model, "2.0"], 10.0, starts, inputs=smooth)[:, :len(POS)]
        assert got.shape == py_ref[name].shape
        assert pos_err(got, cs_runs["fmu", name]) <= 1e-12, name  # same results as fmpy
        assert pos_err(got, py_ref[name]) <= 1e-8, name
    got = _libcosim_run(fmus["ker", "2.0"], 10.0, controller=lambda t, y: ker_control(
        t, y[:len(KER_OUT)]))[:, :len(KER_OUT)]
    assert pos_err(got, cs_runs["fmu", "ker"]) <= 1e-12
    assert pos_err(got, py_ref["ker"]) <= 1e-8


# --- the ball leaving the plate --------------------------------------------------------

def _ker_open_loop(plant, T=3.0):
    m = Master(h=H)
    w = 2 * math.pi * 0.5
    m.add(Signal("input", {"F1": lambda t: 0.02 * math.sin(w * t),
                           "F2": lambda t: 0.02 * math.cos(w * t)}))
    p = m.add(plant)
    for s in p.inputs:
        m.connect(f"input.{s}", f"plant.{s}")
    rec = Recorder([f"plant.{o}" for o in KER_OUT])
    m.observe(rec)
    with pytest.raises(BallOffPlate) as info:
        m.run(T)
    return info.value, rec.data[:rec.rows].copy()


def test_ball_off_the_plate_ends_the_run_cleanly_cs_and_me(caplog):
    ref_err, ref = _ker_open_loop(registry.plant("ker", {"substeps": 4}))
    assert ref_err.variable == "u" and 1.0 < ref_err.time < 1.3
    for plant in ("fmu:ker", "fmu3:ker"):
        err, rec = _ker_open_loop(make_fmu_plant(plant))
        assert (err.component, err.variable, err.time) == ("plant", "u", ref_err.time)
        assert rec.shape == ref.shape and pos_err(rec, ref) <= 1e-12  # record kept
        assert re.search(r"ball left the plate at t = 1\.\d+ s: u = -?0\.19\d+ m", str(err))
        assert round(err.result.t_end / H) == round(ref_err.time / H) - 1
    for plant in ("fmu-me:ker", "fmu3-me:ker"):
        err, rec = _ker_open_loop(make_fmu_plant(plant))
        assert err.variable == "u" and abs(err.time - ref_err.time) < H  # located crossing
        assert len(rec) == len(ref)


@pytest.mark.parametrize("pre", ["fmu", "fmu3", "fmu3-me"])
def test_ball_off_the_plate_of_a_users_copy_in_a_child_process(fmus, tmp_path, pre):
    """A copy of the built FMU is a user's FMU: isolated by default, same error, same
    record (the half-sizes read from the child)."""
    from cosim.fmi.isolated import IsolatedFMU
    ver = "2.0" if pre == "fmu" else "3.0"
    copy = tmp_path / "ker.fmu"
    shutil.copy(fmus["ker", ver], copy)
    ref_err, ref = _ker_open_loop(make_fmu_plant(f"{pre}:ker"))
    plant = make_fmu_plant(f"{pre}:{copy}")
    assert isinstance(plant, IsolatedFMU)
    err, rec = _ker_open_loop(plant)
    assert (type(err), err.variable, err.time) == (BallOffPlate, "u", ref_err.time)
    assert str(err) == str(ref_err).replace(str(fmus["ker", ver]), str(copy))
    assert rec.shape == ref.shape and pos_err(rec, ref) == 0.0


def test_ball_off_the_plate_in_simulate_writes_the_record(tmp_path, capsys):
    csv = tmp_path / "in.csv"
    with open(csv, "w") as fh:
        fh.write("time,F1,F2\n")
        for k in range(3001):
            t = k * H
            fh.write(f"{t:.3f},{0.02 * math.sin(math.pi * t)!r},{0.02 * math.cos(math.pi * t)!r}\n")
    out = tmp_path / "out"
    rc = cli.main(["simulate", "--plant", "fmu3:ker", "--input", str(csv), "--stop-time", "3",
                   "--out", str(out)])
    assert rc == 1
    err = capsys.readouterr().err
    assert "ball left the plate" in err and "variable 'u'" in err
    data = read_csv_columns(out / "trajectory.csv")
    assert 1.0 < data["time"][-1] < 1.3 and json.loads((out / "summary.json").read_text())[
        "status"] == "failed"


# --- FMU states and the wrapper's state machine ----------------------------------------

@pytest.mark.parametrize("ver", ["2.0", "3.0"])
def test_fmu_state_get_set_and_serialize(fmus, ver, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave
    path = str(fmus["reduced", ver])
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    d = extract(path, tmp_path / "x")
    cls = FMU2Slave if ver == "2.0" else FMU3Slave
    s = cls(guid=md.guid, unzipDirectory=d, modelIdentifier="ballplate_reduced",
            instanceName="s")
    s.instantiate()
    set_, get = (s.setReal, s.getReal) if ver == "2.0" else (s.setFloat64, s.getFloat64)
    if ver == "2.0":
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
    else:
        s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()

    def steps(k0, n):
        for k in range(k0, k0 + n):
            set_([vr[x] for x in KIN], smooth(k * H))
            s.doStep(k * H, H)
        return get([vr[x] for x in POS])

    steps(0, 500)
    state = s.getFMUstate() if ver == "2.0" else s.getFMUState()
    blob = s.serializeFMUstate(state) if ver == "2.0" else s.serializeFMUState(state)
    a = steps(500, 500)
    s.setFMUstate(state) if ver == "2.0" else s.setFMUState(state)
    b = steps(500, 500)
    restored = s.deSerializeFMUstate(blob) if ver == "2.0" else s.deserializeFMUState(blob)
    s.setFMUstate(restored) if ver == "2.0" else s.setFMUState(restored)
    c = steps(500, 500)
    assert a == b == c and a != steps(1000, 1)[:4]
    with pytest.raises(FMICallException):  # bytes that are not a state of this FMU
        s.deSerializeFMUstate(b"x" * len(blob)) if ver == "2.0" else \
            s.deserializeFMUState(b"x" * len(blob))
    s.freeInstance()


def test_state_machine_refuses_calls_out_of_order(fmus, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    path = str(fmus["reduced", "2.0"])
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    d = extract(path, tmp_path / "x")
    c = CoSimulationFMU(path, "plant")
    c._unzip = d
    c._instantiate()
    s = c._fmu
    assert isinstance(s, FMU2Slave)
    with pytest.raises(FMICallException):
        s.doStep(0.0, H)
    assert "fmi2DoStep: not allowed in state Instantiated" in c.messages[-1]
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.setReal([vr["u"]], [1.0])
    assert "variable 'u' cannot be set (causality output)" in c.messages[-1]
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.setReal([vr["u0"]], [1.0])
    assert "'u0' (fixed parameter) cannot be set in state StepMode" in c.messages[-1]
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.doStep(0.5, H)  # not the FMU's time
    assert "currentCommunicationPoint = 0.5" in c.messages[-1]
    s.reset()
    s.setReal([vr["ball.m"]], [-1.0])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    assert "ball.m must be positive" in c.messages[-1]
    c._cleanup()


# --- refusals: bad FMUs, mappings, units ------------------------------------------------

def _variant(src, dst, xml=None, drop=()):
    with zipfile.ZipFile(src) as zi, zipfile.ZipFile(dst, "w") as zo:
        for n in zi.namelist():
            if any(n.startswith(p) for p in drop):
                continue
            data = zi.read(n)
            if n == "modelDescription.xml" and xml is not None:
                data = xml(data.decode()).encode()
            zo.writestr(n, data)
    return str(dst)


@pytest.fixture(scope="module")
def input_csv(tmp_path_factory):
    p = tmp_path_factory.mktemp("in") / "in.csv"
    with open(p, "w") as fh:
        fh.write("time," + ",".join(KIN) + "\n")
        for k in range(1001):
            fh.write(f"{k * H:.3f}," + ",".join(repr(x) for x in smooth(k * H)) + "\n")
    return str(p)


def _simulate(capsys, plant, csv, out, *extra):
    rc = cli.main(["simulate", "--plant", plant, "--input", csv, "--stop-time", "1", "--out",
                   str(out), *extra])
    cap = capsys.readouterr()
    return rc, cap.err.strip().splitlines()


def _rename(xml, pairs):
    for a, b in pairs:
        xml = xml.replace(f'name="{a}"', f'name="{b}"')
    return xml


def test_map_connects_an_fmu_with_other_names(fmus, tmp_path, input_csv, capsys):
    ren = [("alpha", "phi"), ("alpha_dot", "phi_dot"), ("alpha_ddot", "phi_ddot")]
    other = _variant(fmus["reduced", "2.0"], tmp_path / "other.fmu",
                     xml=lambda x: _rename(x, ren))
    rc, _ = _simulate(capsys, "fmu:reduced", input_csv, tmp_path / "a")
    assert rc == 0
    rc, err = _simulate(capsys, other, input_csv, tmp_path / "b", "--map", "alpha=phi",
                        "--map", "alpha_dot=phi_dot", "--map", "alpha_ddot=phi_ddot")
    assert rc == 0, err
    a = read_csv_columns(tmp_path / "a" / "trajectory.csv")
    b = read_csv_columns(tmp_path / "b" / "trajectory.csv")
    assert np.abs(a["u"]).max() > 1e-3 and np.array_equal(a["u"], b["u"])
    assert np.array_equal(a["v"], b["v"])
    # without the map the FMU's input 'phi' has no column in the input file
    rc, err = _simulate(capsys, other, input_csv, tmp_path / "c")
    assert rc == 2 and not (tmp_path / "c").exists()


def test_refusals_name_the_file_the_variable_and_what_exists(fmus, tmp_path, input_csv, capsys):
    src = fmus["reduced", "2.0"]
    text = tmp_path / "text.fmu"
    text.write_text("not a zip")
    nomd = tmp_path / "nomd.fmu"
    with zipfile.ZipFile(nomd, "w") as zf:
        zf.writestr("readme.txt", "x")
    cases = [
        (str(text), (), ["text.fmu", "not an FMU (not a zip archive)"]),
        (str(nomd), (), ["nomd.fmu", "no modelDescription.xml"]),
        (_variant(src, tmp_path / "nobin.fmu", drop=("binaries/",)), (),
         ["nobin.fmu", "no binary for this platform", "binaries/linux64/ballplate_reduced.so",
          "it has: no binaries"]),
        (_variant(src, tmp_path / "v1.fmu", xml=lambda x: x.replace('fmiVersion="2.0"',
                                                                      'fmiVersion="1.0"')), (),
         ["v1.fmu", "FMI version 1.0 is not supported", "FMI 2.0 or 3.0"]),
        ("fmu-me:" + _variant(src, tmp_path / "cs.fmu", xml=lambda x: re.sub(
            r"<ModelExchange.*?</ModelExchange>", "", x, flags=re.S)), (),
         ["cs.fmu has no ModelExchange interface", "the kinds it has: CoSimulation"]),
        (str(src), ("--map", "alpha=nope"),
         ["ballplate_reduced.fmu", "mapping 'alpha' -> 'nope'", "no variable 'nope'",
          "variable 'nope'", "one of: alpha, alpha_dot, alpha_ddot, beta, beta_dot, "
          "beta_ddot, u, v, u_dot, v_dot"]),
        (str(src), ("--map", "alpha=g"), ["'g' is a parameter Real, not an input or output"]),
        (str(src), ("--set", "ball.J=1e-6"),
         ["no parameter or input 'ball.J'", "one of: ball.m, ball.r, ball.hollow, d, g"]),
        ("reduced", ("--map", "alpha=phi"), ["--map applies to FMU plants only"]),
        (str(src), ("--map", "alpha"), ["mapping 'alpha'", "one OURS=THEIRS pair per mapping entry"]),
        ("fmu3:" + str(src), (), ["is an FMI 2.0 FMU, 'fmu3:' names FMI 3.0"]),
        ("fmu:nosuch", (), ["unknown FMU plant 'fmu:nosuch'", "fmu:reduced"]),
    ]
    for i, (plant, extra, needles) in enumerate(cases):
        out = tmp_path / f"out{i}"
        rc, err = _simulate(capsys, plant, input_csv, out, *extra)
        assert rc == 2, (plant, err)
        assert len(err) == 1, err
        for needle in needles:
            assert needle in err[0], (needle, err[0])
        assert not out.exists()


def test_units_are_checked_where_both_sides_declare_them(fmus, tmp_path):
    def deg(x):
        x = x.replace("<UnitDefinitions>", '<UnitDefinitions>\n    <Unit name="deg"><BaseUnit '
                      'rad="1" factor="0.017453292519943295"/></Unit>', 1)
        return re.sub(r'(name="alpha" .*?<Real unit=")rad"', r'\1deg"', x, count=1, flags=re.S)
    bad = _variant(fmus["reduced", "2.0"], tmp_path / "deg.fmu", xml=deg)
    with pytest.raises(ConfigurationError) as info:
        make_fmu_plant(bad)
    msg = str(info.value)
    assert "deg.fmu" in msg and "variable 'alpha'" in msg and "'deg'" in msg and "'rad'" in msg
    # mapped onto a signal without a declared unit of ours, it is accepted
    make_fmu_plant(bad, {"map:my_angle": "alpha"})
    # the same base units under another name are accepted
    same = _variant(fmus["reduced", "2.0"], tmp_path / "same.fmu", xml=lambda x: x.replace(
        'unit="m/s"', 'unit="meter per second"').replace(
        "<UnitDefinitions>", '<UnitDefinitions>\n    <Unit name="meter per second">'
        '<BaseUnit m="1" s="-1"/></Unit>', 1))
    assert make_fmu_plant(same).outputs == POS + ("F_n", "F_t")


def test_setup_failures_are_configuration_errors(fmus):
    c = make_fmu_plant("fmu:ker", {"u0": "0.5"})  # starts off the 0.192 m plate
    with pytest.raises(ConfigurationError) as info:
        c.setup(H)
    assert "the ball starts off the plate: u = 0.5 m" in str(info.value)
    c = make_fmu_plant("fmu3:reduced", {"ball.r": "-1"})
    with pytest.raises(ConfigurationError, match="ball.r must be positive"):
        c.setup(H)
    with pytest.raises(CosimError, match="substeps"):
        make_fmu_plant("fmu:reduced", {"substeps": "x"})


def test_setup_failures_of_an_isolated_fmu_are_configuration_errors(fmus, tmp_path):
    """The child's refusal at initialisation comes back as the same ConfigurationError."""
    copy = tmp_path / "ker.fmu"
    shutil.copy(fmus["ker", "3.0"], copy)
    c = make_fmu_plant(str(copy), {"u0": "0.5"})
    assert c._proc is None  # nothing runs before set-up
    with pytest.raises(ConfigurationError, match="the ball starts off the plate: u = 0.5 m"):
        c.setup(H)
    assert c._proc is None  # the child is gone with its refusal


# --- declared dependencies ---------------------------------------------------------------

@pytest.mark.parametrize("ver", ["2.0", "3.0"])
def test_the_plant_fmus_declare_what_their_outputs_depend_on(fmus, ver):
    """True dependencies (ModelStructure): a state depends on no input of the same
    instant; the contact force F_n, F_t on every input (the plate's acceleration, or
    Ker's forces); full's rolling rates omega_u = alpha' cos(beta) - v'/r on alpha',
    beta and omega_v = beta' + u'/r on beta'."""
    from fmpy import read_model_description
    for model in fmu_build.MODELS:
        md = read_model_description(str(fmus[model, ver]))
        inputs = sorted(v.name for v in md.modelVariables if v.causality == "input")
        deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
        for name, d in deps.items():
            want = {"F_n": inputs, "F_t": inputs, "omega_u": ["alpha_dot", "beta"],
                    "omega_v": ["beta_dot"]}.get(name, [])
            assert d == want, (model, ver, name)


class _PD(Component):
    """Plate angles from the ball's position, with feedthrough (a controller of the
    instant); ``force=True`` also takes the contact force, closing a loop through it."""

    feedthrough = True
    outputs = KIN

    def __init__(self, force=False):
        self.name = "ctrl"
        self.inputs = ("u", "v") + (("F_n",) if force else ())
        self.w = [0.0] * len(self.inputs)

    def setup(self, h):
        self.h = h

    def set_inputs(self, values):
        self.w = list(values)

    def do_step(self, tick, n):
        pass

    def get_outputs(self):
        u, v = self.w[:2]
        return [-0.5 * v, 0.0, 0.0, 0.5 * u, 0.0, 0.0]


def _pd_loop(plant, force=False):
    m = Master(h=H)
    m.add(plant)
    m.add(_PD(force))
    for s in KIN:
        m.connect(f"ctrl.{s}", f"plant.{s}")
    for s in ("u", "v") + (("F_n",) if force else ()):
        m.connect(f"plant.{s}", f"ctrl.{s}")
    return m


def test_a_loop_closes_through_a_plant_fmu_whose_force_depends_on_its_inputs(fmus):
    """The plant FMU is feedthrough by its declaration (its F_n depends on the plate's
    acceleration of the instant), its position is not: a loop through its position runs
    -- the master steps it as one without feedthrough for the run -- and gives the bits of
    the plate plant (which always steps it so); a loop through F_n is refused, naming
    the connections."""
    from cosim.fmi import fmu
    generic = fmu(fmus["reduced", "2.0"], name="plant", settings={"u0": 0.05})
    assert generic.feedthrough and generic.feedthrough_outputs == {"F_n", "F_t"}
    plate = make_fmu_plant("fmu:reduced", {"u0": "0.05"})
    assert not plate.feedthrough and plate.feedthrough_outputs == {"F_n", "F_t"}
    a = _pd_loop(generic).run(2.0)
    assert generic.feedthrough  # its declared flag is back after the run
    b = _pd_loop(plate).run(2.0)
    assert np.abs(a["plant.u"]).max() > 0.01
    for s in a.signals:
        assert np.array_equal(a[s], b[s]), s
    with pytest.raises(ConfigurationError, match=r"algebraic loop through feedthrough "
                       r"components ctrl, plant: .*plant\.F_n -> ctrl\.F_n"):
        _pd_loop(fmu(fmus["reduced", "2.0"], name="plant"), force=True).run(0.1)
