"""Third-party FMUs that crash, hang and lie: each misbehaviour ends in one line.

The FMU is tests/fault_fmus/probe.c (compiled once per session), told by its
resources/fault.txt what to do wrong; the model descriptions are written per case. Runs
go through the master (cosim.core.master.Master with a Recorder) and through the command
line (``python -m cosim simulate``): exit 1 with the rows kept for what happens during the
run, exit 2 for what can be known before the first step, never a traceback.
"""

from __future__ import annotations

import json
import logging
import multiprocessing
import os

import numpy as np
import pytest

from cosim import cli
from cosim.blocks.sources import Signal
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.core.master import Master
from cosim.core.observers import Recorder
from cosim.fmi import fmu
from cosim.fmi.cosim_slave import CoSimulationFMU
from cosim.fmi.isolated import IsolatedFMU
from cosim.fmi.model_exchange import ModelExchangeFMU
from fault_fmus.builder import VARIABLES, compile_probe, model_description, probe_fmu
from helpers import read_csv_columns

H = 1e-3
X, N, ON = 0.7, 2.0, 1.0


@pytest.fixture(autouse=True, scope="module")
def no_core_files():
    """The crashes here are expected: no core files from the children that inherit this."""
    import resource
    soft, hard = resource.getrlimit(resource.RLIMIT_CORE)
    resource.setrlimit(resource.RLIMIT_CORE, (0, hard))
    yield
    resource.setrlimit(resource.RLIMIT_CORE, (soft, hard))


@pytest.fixture(scope="session")
def lib(tmp_path_factory):
    return compile_probe(tmp_path_factory.mktemp("probe"))


@pytest.fixture
def make(lib, tmp_path):
    """make(fault=None, xml=None) -> path of a probe FMU for this case."""
    count = iter(range(1000))

    def factory(fault=None, xml=None):
        return probe_fmu(tmp_path / f"probe{next(count)}.fmu", lib, fault, xml)
    return factory


def run(comp, T=1.0):
    """The component fed x, n, on constants from a source, its outputs recorded."""
    m = Master(h=H)
    m.add(Signal("input", {"x": lambda t: X, "n": lambda t: N, "on": lambda t: ON}))
    m.add(comp)
    for s in ("x", "n", "on"):
        m.connect(f"input.{s}", f"probe.{s}")
    rec = Recorder([f"probe.{o}" for o in comp.outputs])
    m.observe(rec)
    err = None
    try:
        m.run(T)
    except SimulationError as exc:
        err = exc
    return rec, err


def run_failing(comp, T=1.0):
    rec, err = run(comp, T)
    assert err is not None, "the run should have failed"
    return rec, err


def input_csv(path, T=1.0):
    with open(path, "w") as fh:
        fh.write("time,x,n,on\n")
        for k in range(round(T / H) + 1):
            fh.write(f"{k * H:.3f},{X!r},{N!r},{ON!r}\n")
    return str(path)


def simulate(capfd, tmp_path, plant, *extra, T="1"):
    csv = input_csv(tmp_path / "in.csv")
    out = tmp_path / "out"
    rc = cli.main(["simulate", "--plant", plant, "--input", csv, "--stop-time", T,
                   "--out", str(out), *extra])
    err = capfd.readouterr().err.strip().splitlines()
    return rc, err, out


# --- a probe that behaves -------------------------------------------------------------

def test_the_probe_runs_alike_in_process_isolated_and_as_model_exchange(make):
    """The ports of all three types carried as floats; y = x t (closed form), count = the
    steps taken + n, flag = on (from the first step on); isolated gives the same bits as in-process."""
    path = make()
    a, b = fmu(path, name="probe", isolate=False), fmu(path, name="probe")
    assert isinstance(a, CoSimulationFMU) and isinstance(b, IsolatedFMU)
    assert a.inputs == ("x", "n", "on") and a.outputs == ("y", "count", "flag")
    rec_a, err_a = run(a)
    rec_b, err_b = run(b)
    assert err_a is None and err_b is None
    assert (rec_a.data[:rec_a.rows] == rec_b.data[:rec_b.rows]).all()
    t = rec_a.time
    assert abs(rec_a.column("probe.y") - X * t).max() < 1e-12
    # at t = 0 the outputs of initialisation (n at its start value 0), then steps + n
    assert list(rec_a.column("probe.count")[:3]) == [0.0, N + 1, N + 2]
    assert (rec_a.column("probe.flag")[1:] == 1.0).all()
    me = fmu(path, name="probe", kind="ModelExchange")
    rec_m, err_m = run(me)
    assert isinstance(me.local, ModelExchangeFMU) and err_m is None
    assert abs(rec_m.column("probe.y") - X * t).max() < 1e-12


def test_a_second_run_of_the_same_master_gives_the_same_bits(make):
    m = Master(h=H)
    m.add(Signal("input", {"x": lambda t: X, "n": lambda t: N, "on": lambda t: ON}))
    c = m.add(fmu(make(), name="probe"))
    for s in c.inputs:
        m.connect(f"input.{s}", f"probe.{s}")
    rec = Recorder(["probe.y", "probe.count"])
    m.observe(rec)
    m.run(0.2)
    first = rec.data[:rec.rows].copy()
    m.run(0.2)
    assert (rec.data[:rec.rows] == first).all() and first[-1, 0] > 0


def test_an_isolated_fmu_runs_under_a_daemonic_process(make):
    """Dask workers are daemonic: they cannot start multiprocessing children, but the FMU
    child is a plain subprocess."""
    path = make()
    q = multiprocessing.get_context("fork").Queue()
    p = multiprocessing.get_context("fork").Process(target=_daemon_run, args=(path, q),
                                                    daemon=True)
    p.start()
    p.join(60)
    assert p.exitcode == 0
    y = q.get(timeout=5)
    assert abs(y - X * 0.1) < 1e-12


def _daemon_run(path, q):
    assert multiprocessing.current_process().daemon
    rec, err = run(fmu(path, name="probe", isolate=True), 0.1)
    q.put(None if err else float(rec.column("probe.y")[-1]))


# --- crashes and hangs, isolated ---------------------------------------------------------

@pytest.mark.parametrize("fault, how", [("segv_step", "signal SIGSEGV"),
                                        ("abort_step", "signal SIGABRT"),
                                        ("exit_step", "exit status 3")])
def test_a_crash_in_dostep_ends_the_run_with_the_rows_before_it(make, fault, how):
    path = make(f"{fault} 0.5")
    comp = fmu(path, name="probe")
    rec, err = run_failing(comp)
    assert str(err) == (f"component 'probe', t=0.500 s: the FMU process died with {how} "
                        f"during fmi2DoStep at t = 0.5 s ({path}) (expected an FMU that "
                        "does not crash)")
    assert err.time == 0.5 and round(err.result.t_end / H) == 500
    assert rec.rows == 501 and rec.time[-1] == 0.5  # through the last completed step
    assert abs(rec.column("probe.y")[-1] - X * 0.5) < 1e-12


def test_a_segfault_in_simulate_exits_1_with_one_line_and_the_rows(make, tmp_path, capfd):
    path = make("segv_step 0.25")
    rc, err, out = simulate(capfd, tmp_path, path)
    assert rc == 1 and len(err) == 1, err
    assert "component 'plant'" in err[0] and path in err[0] and "SIGSEGV" in err[0]
    assert "t = 0.25 s" in err[0]
    data = read_csv_columns(out / "trajectory.csv")
    assert data["time"][-1] == pytest.approx(0.25) and len(data["time"]) == 251
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "SIGSEGV" in summary["error"]


def test_a_hanging_dostep_is_killed_after_the_step_timeout(make, tmp_path, capfd):
    path = make("hang_step 0.05")
    comp = fmu(path, name="probe", step_timeout=0.5)
    m = Master(h=H)
    m.add(Signal("input", {"x": lambda t: X, "n": lambda t: N, "on": lambda t: ON}))
    m.add(comp)
    for s in comp.inputs:
        m.connect(f"input.{s}", f"probe.{s}")
    pids, start = [], comp._start_child

    def start_and_note():
        start()
        pids.append(comp._proc.pid)
    comp._start_child = start_and_note
    with pytest.raises(SimulationError, match=r"no answer from fmi2DoStep at t = 0\.05 s "
                       r"after 0\.5 s \(.*probe\d\.fmu\); the FMU process was killed"):
        m.run(1.0)
    assert len(pids) == 1
    with pytest.raises(ProcessLookupError):  # killed and reaped: no such process
        os.kill(pids[0], 0)
    rc, err, out = simulate(capfd, tmp_path, path, "--step-timeout", "0.5")
    assert rc == 1 and len(err) == 1 and "no answer from fmi2DoStep at t = 0.05 s" in err[0]
    assert len(read_csv_columns(out / "trajectory.csv")["time"]) == 51


def test_a_crash_while_instantiating_is_the_fmus_failure(make):
    comp = fmu(make("segv_instantiate 0"), name="probe")
    with pytest.raises(SimulationError, match=r"the FMU process died with signal SIGSEGV "
                       r"during set-up \(fmi2Instantiate, initialisation\) at t = 0 s") as info:
        comp.setup(H)
    assert info.value.exit_code == 1


def test_instantiate_returning_null_names_instantiate(make):
    for isolate in (False, True):
        comp = fmu(make("null_instantiate 0"), name="probe", isolate=isolate)
        with pytest.raises(SimulationError, match=r"fmi2Instantiate returned NULL: no "
                           r"licence for this host"):
            comp.setup(H)


def test_a_set_up_failure_in_simulate_is_one_line(make, tmp_path, capfd):
    rc, err, _ = simulate(capfd, tmp_path, make("null_instantiate 0"))
    assert rc == 1 and len(err) == 1 and "fmi2Instantiate returned NULL" in err[0]


# --- what the FMU says ----------------------------------------------------------------

@pytest.mark.parametrize("isolate", [False, True])
def test_a_refused_step_names_the_status_and_the_fmus_message(make, isolate):
    for fault, status, text in (("discard_step", "Discard",
                                 "step size too large for the inner solver"),
                                ("error_step", "Error", "matrix is singular")):
        path = make(f"{fault} 0.3")
        rec, err = run_failing(fmu(path, name="probe", isolate=isolate))
        assert f"fmi2DoStep returned {status} at t = 0.3 s ({path}): {text}" in str(err)
        assert err.time == 0.3 and rec.rows == 301


@pytest.mark.parametrize("isolate", [False, True])
def test_an_fmu_that_ends_the_simulation_ends_the_run_normally_and_says_why(make, isolate):
    """The FMU's own end is a normal end: the run stops at that tick (its step from
    0.300 s ended at 0.301 s, so the row of 0.301 s is the last), status "ended", no
    error, the FMU's message kept once."""
    path = make("terminate_step 0.3")
    comp = fmu(path, name="probe", isolate=isolate)
    m = Master(h=H)
    m.add(Signal("input", {"x": lambda t: X, "n": lambda t: N, "on": lambda t: ON}))
    m.add(comp)
    for s in ("x", "n", "on"):
        m.connect(f"input.{s}", f"probe.{s}")
    r = m.run(1.0)
    assert r.status == "ended" and r.error is None
    assert r.metrics["status_at_s"] == pytest.approx(0.301) and len(r) == 302
    assert r.time[-1] == pytest.approx(0.301) and r.metrics["ended_by"] == "probe"
    assert (f"the FMU ended the simulation at t = 0.301 s ({path}): the tank ran empty"
            == r.metrics["end_message"])


@pytest.mark.parametrize("isolate", [False, True])
def test_an_output_that_overflows_ends_the_run(make, isolate):
    rec, err = run_failing(fmu(make("overflow 0.2"), name="probe", isolate=isolate))
    assert err.variable == "y" and "output is not finite" in str(err)
    assert rec.rows == 201


def test_a_warning_of_the_fmu_is_shown_once_with_its_own_text(make, caplog, tmp_path, capfd):
    text = "input x is outside the validated range"
    comp = fmu(make("warn_step 0"), name="probe", isolate=False)
    with caplog.at_level(logging.WARNING, logger="cosim.fmi"):
        rec, err = run(comp, 0.1)
    assert err is None
    shown = [r for r in caplog.records if text in r.getMessage()]
    assert len(shown) == 1 and comp.warned[text] == 100
    # isolated, through the command line: the child's one line reaches stderr
    rc, lines, _ = simulate(capfd, tmp_path, make("warn_step 0"), T="0.1")
    assert rc == 0
    assert sum(text in ln for ln in lines) == 1


# --- what the model description says ---------------------------------------------------

def _refused(make, capfd, tmp_path, xml, needle):
    path = make(xml=xml)
    with pytest.raises(ConfigurationError, match=needle):
        fmu(path, name="probe")
    rc, err, out = simulate(capfd, tmp_path, path)
    assert rc == 2 and len(err) == 1 and not out.exists(), err
    return err[0]


def test_fmi_1_is_refused_as_unsupported(make, capfd, tmp_path):
    _refused(make, capfd, tmp_path, model_description(version="1.0"),
             r"FMI version 1\.0 is not supported \(expected FMI 2\.0 or 3\.0\)")


def test_duplicate_variable_names_are_refused(make, capfd, tmp_path):
    dup = VARIABLES + [("y", "Real", 3, "output", "continuous", {})]
    _refused(make, capfd, tmp_path, model_description(dup),
             r"the model description declares the variable 'y' twice")


def test_two_inputs_on_one_value_reference_are_refused_naming_both(make, capfd, tmp_path):
    shared = VARIABLES + [("x2", "Real", 0, "input", "continuous", {"start": "0"})]
    line = _refused(make, capfd, tmp_path, model_description(shared),
                    r"inputs 'x' and 'x2' share value reference 0")
    assert "variable 'x2'" in line


def test_an_aliased_output_is_legal_and_read_once(make):
    alias = VARIABLES + [("y_too", "Real", 1, "output", "continuous", {})]
    comp = fmu(make(xml=model_description(alias)), name="probe", isolate=False)
    rec, err = run(comp, 0.1)
    assert err is None and comp.outputs[-1] == "y_too"
    assert (rec.column("probe.y") == rec.column("probe.y_too")).all()
    assert rec.column("probe.y")[-1] > 0
    assert list(comp._vr_out) == [1]  # one value reference read for both


def test_a_model_exchange_only_fmu_is_integrated(make):
    path = make(xml=model_description(cs=False))
    comp = fmu(path, name="probe")
    assert comp.kind == "ModelExchange"
    rec, err = run(comp, 0.5)
    assert err is None and abs(rec.column("probe.y") - X * rec.time).max() < 1e-12
    with pytest.raises(ConfigurationError, match="has no CoSimulation interface"):
        fmu(path, name="probe", kind="CoSimulation")


def test_feedthrough_follows_the_declared_dependencies(make):
    z = VARIABLES + [("z", "Real", 3, "output", "continuous", {})]

    def ft(deps, kind):
        xml = model_description(z, dependencies=deps)
        return fmu(make(xml=xml), name="probe", kind=kind).feedthrough
    assert ft({"z": ["x"]}, "CoSimulation") and ft({"z": ["x"]}, "ModelExchange")
    assert not ft({}, "CoSimulation") and not ft({}, "ModelExchange")  # declared: none
    # no dependency list: by the standard "all inputs"; counted for ME only
    assert not ft({"z": None}, "CoSimulation") and ft({"z": None}, "ModelExchange")


@pytest.mark.parametrize("isolate", [False, True])
def test_feedthrough_can_be_overridden_per_fmu_and_per_output(make, isolate):
    """What the FMU declares is not always what it does: ``feedthrough=`` says it, for the
    whole FMU or per output (by our port names), in the child process too."""
    z = VARIABLES + [("z", "Real", 3, "output", "continuous", {})]
    path = make(xml=model_description(z, dependencies={"z": None}))  # CS: not counted

    def ft(**kw):
        return fmu(path, name="probe", isolate=isolate, **kw).feedthrough
    assert not ft() and ft(feedthrough=True) and ft(feedthrough={"z": ["x"]})
    assert not ft(feedthrough=False) and not ft(feedthrough={"z": []})
    # with it, z = 2 x of the input delivered at t = 0 is the output at t = 0; without,
    # the output at t = 0 is the initialisation's (x at its start value 0)
    rec, err = run(fmu(path, name="probe", isolate=isolate, feedthrough={"z": ["x"]}), 0.05)
    assert err is None and rec.column("probe.z")[0] == 2 * X != 0.0
    rec, err = run(fmu(path, name="probe", isolate=isolate), 0.05)
    assert err is None and rec.column("probe.z")[0] == 0.0
    with pytest.raises(ConfigurationError, match=r"variable 'w': .*feedthrough names no "
                       r"output 'w' \(expected one of: y, count, flag, z\)"):
        ft(feedthrough={"w": ["x"]})
    with pytest.raises(ConfigurationError, match=r"variable 'q': .*feedthrough of 'z' names "
                       r"no input 'q'"):
        ft(feedthrough={"z": ["q"]})


def test_a_feedthrough_fmu_publishes_outputs_at_the_sample_instant(make):
    """z = 2 x, declared as depending on x: at each tick its output is that of the input
    delivered at the same tick (read after the inputs are set, before doStep)."""
    z = VARIABLES + [("z", "Real", 3, "output", "continuous", {})]
    comp = fmu(make(xml=model_description(z, dependencies={"z": ["x"]})), name="probe")
    m = Master(h=H)
    m.add(Signal("input", {"x": lambda t: t, "n": lambda t: 0.0, "on": lambda t: 0.0}))
    m.add(comp)
    for s in comp.inputs:
        m.connect(f"input.{s}", f"probe.{s}")
    rec = Recorder(["probe.z", "probe.x"])
    m.observe(rec)
    m.run(0.05)
    assert rec.column("probe.x")[-1] == pytest.approx(0.05)
    assert (rec.column("probe.z") == 2 * rec.column("probe.x")).all()


def test_isolate_and_step_timeout_are_checked(make):
    path = make()
    with pytest.raises(ConfigurationError, match="step_timeout"):
        fmu(path, name="probe", step_timeout=0)
    with pytest.raises(ConfigurationError, match="isolate"):
        fmu(path, name="probe", isolate="yes")


def _xml_only(path, xml):
    import zipfile
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", xml)
    return str(path)


FMI3_PORTS = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="typed" instantiationToken="{{typed}}">
  <CoSimulation modelIdentifier="typed"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float32 name="f" valueReference="1" causality="input" start="0"/>
    <Int32 name="i" valueReference="2" causality="input" variability="discrete" start="0"/>
    <UInt8 name="u8" valueReference="3" causality="output" variability="discrete"/>
    <Boolean name="b" valueReference="4" causality="output" variability="discrete"/>
    <String name="s" valueReference="5" causality="output" variability="discrete"/>
    <Float64 name="y" valueReference="6" causality="output"/>
    {extra}
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/><Output valueReference="4"/><Output valueReference="5"/>
    <Output valueReference="6"/>
  </ModelStructure>
</fmiModelDescription>
"""


def test_fmi3_ports_of_every_numeric_type_and_one_value_reference_space(tmp_path):
    """Float32, Int32, UInt8, Boolean and Float64 are ports with fmpy's set/get of their
    type; a String is not. FMI 3.0 numbers value references across all types, FMI 2.0 per
    type, so only FMI 3.0 refuses two inputs of different types on one number."""
    from cosim.fmi.archive import FMUFile
    from cosim.fmi.naming import Ports
    f = FMUFile(_xml_only(tmp_path / "typed.fmu", FMI3_PORTS.format(extra="")), "typed")
    p = Ports(f, {"force": "f"}, "typed")
    assert p.inputs == ("force", "i") and p.outputs == ("u8", "b", "y")
    assert f.standard.version == "3.0"
    assert [f.standard.port_type(v) for v in p.in_vars + p.out_vars] == [
        "Float32", "Int32", "UInt8", "Boolean", "Float64"]
    clash = FMI3_PORTS.format(extra='<Boolean name="b_in" valueReference="2" '
                              'causality="input" variability="discrete" start="false"/>')
    f = FMUFile(_xml_only(tmp_path / "clash.fmu", clash), "typed")
    with pytest.raises(ConfigurationError, match="inputs 'i' and 'b_in' share value "
                       "reference 2"):
        Ports(f, None, "typed")
    fmi2 = VARIABLES + [("b2", "Boolean", 2, "input", "discrete", {"start": "false"}),
                        ("i2", "Integer", 2, "input", "discrete", {"start": "0"})]
    f = FMUFile(_xml_only(tmp_path / "fmi2.fmu", model_description(fmi2)), "typed")
    assert Ports(f, None, "typed").inputs == ("x", "n", "on", "b2", "i2")


def _alive(pid: int) -> bool:
    """Running (not gone, not a zombie waiting for a reaper)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_a_hung_fmu_does_not_outlive_a_killed_master(make, tmp_path):
    """The master's process killed while the FMU hangs in doStep: the child goes too."""
    import signal
    import subprocess
    import sys
    import time
    path = make("hang_step 0")
    script = ("import sys\nfrom cosim.fmi import fmu\n"
              f"c = fmu({path!r}, name='probe', step_timeout=60)\nc.setup(1e-3)\n"
              "print(c._proc.pid, flush=True)\nc.set_inputs([0.0, 0.0, 0.0])\nc.do_step(0, 1)\n")
    master = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    child = None
    try:
        child = int(master.stdout.readline())
        assert _alive(child)
        time.sleep(0.2)  # the step is sent: the child is stuck in doStep
        master.send_signal(signal.SIGKILL)
        master.wait(10)
        deadline = time.monotonic() + 5
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(child)
    finally:
        if master.poll() is None:
            master.kill()
        if child is not None and _alive(child):  # this test's own orphan, if it failed
            os.kill(child, signal.SIGKILL)


def test_two_connected_model_exchange_fmus(make):
    """y1 = X t feeds the second integrator, held over each step: y2(t_N) = X h^2 N(N-1)/2."""
    path = make(xml=model_description(cs=False))
    m = Master(h=H)
    m.add(Signal("input", {"x": lambda t: X, "n": lambda t: 0.0, "on": lambda t: 0.0}))
    a = m.add(fmu(path, name="a"))
    b = m.add(fmu(path, name="b", isolate=False))
    for s in a.inputs:
        m.connect(f"input.{s}", f"a.{s}")
    m.connect("a.y", "b.x")
    rec = Recorder(["a.y", "b.y"])
    m.observe(rec)
    m.run(0.5)
    n = rec.ticks[:rec.rows]
    assert abs(rec.column("a.y") - X * rec.time).max() < 1e-12
    assert abs(rec.column("b.y") - X * H * H * n * (n - 1) / 2).max() < 1e-12
    assert rec.column("b.y")[-1] > 0.05


def test_no_isolate_runs_the_fmu_in_the_masters_process(make, tmp_path):
    """What isolation prevents: in-process, the FMU's segfault is the whole process's."""
    import signal
    import subprocess
    import sys
    csv = input_csv(tmp_path / "in.csv")
    cmd = [sys.executable, "-m", "cosim", "simulate", "--plant", make("segv_step 0.1"),
           "--input", csv, "--stop-time", "1", "--out", str(tmp_path / "out")]
    r = subprocess.run(cmd + ["--no-isolate"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == -signal.SIGSEGV
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 1 and "SIGSEGV" in r.stderr


# --- several isolated FMUs in one child process (an SSP system's) -------------------------

def _group_run(paths, T=1.0, coupling="jacobi"):
    from cosim.fmi.isolated import ChildGroup
    g = ChildGroup()
    m = Master(h=H, coupling=coupling)
    m.add(Signal("input", {"x": lambda t: X, "n": lambda t: N, "on": lambda t: ON}))
    for i, p in enumerate(paths):
        c = m.add(fmu(p, name=f"probe{i}", isolate=True, group=g))
        g.set_period(c.name, 1)
        for s in ("x", "n", "on"):
            m.connect(f"input.{s}", f"probe{i}.{s}")
    return m, g


def test_fmus_in_one_process_run_as_each_in_its_own(make):
    paths = [make(), make()]
    m, g = _group_run(paths)
    r = m.run(0.5)
    alone = Master(h=H, coupling="jacobi")
    alone.add(Signal("input", {"x": lambda t: X, "n": lambda t: N, "on": lambda t: ON}))
    for i, p in enumerate(paths):
        alone.add(fmu(p, name=f"probe{i}", isolate=True))
        for s in ("x", "n", "on"):
            alone.connect(f"input.{s}", f"probe{i}.{s}")
    q = alone.run(0.5)
    for s in q.signals:
        assert np.array_equal(r[s], q[s]), s
    assert g.owner is not None and g.owner._proc is None  # the one process ended
    again = m.run(0.5)  # a second run: a fresh process, the same bits
    for s in q.signals:
        assert np.array_equal(again[s], q[s]), s


def test_a_crash_of_one_fmu_in_a_shared_process_is_one_line(make):
    m, g = _group_run([make(), make("segv_step 0.5")])
    with pytest.raises(SimulationError, match=r"component 'probe0', t=0\.500 s: the FMU "
                       r"process died with signal SIGSEGV during fmi2DoStep at t = 0\.5 s "
                       r"\(.*\); the process stepped probe0, probe1 \(expected an FMU that "
                       r"does not crash\)") as info:
        m.run(1.0)
    assert round(info.value.result.t_end / H) == 500
