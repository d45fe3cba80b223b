"""The native tick loop (cosim/core/native.py, native_loop.c) against the Python loop.

Every case runs twice, ``FixedStep(native=True)`` and ``native=False``, and the records
must be the same bits: values, ticks, status, the error's text. ``native_ticks`` says
how many ticks C stepped, so that a case which silently fell back to Python fails.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from cosim.blocks.sources import Signal
from cosim.core.component import Component
from cosim.core.connection import GaussianNoise, Linear
from cosim.core.coupling import Feedthrough, Jacobi
from cosim.core.errors import CosimError, SimulationError
from cosim.core.master import Master
from cosim.core.native import library
from cosim.fmi import fmu
from cosim.models.fmu.build import build
from fault_fmus.builder import VARIABLES, compile_probe, model_description, probe_fmu
from helpers import REFERENCE_FMUS

H = 1e-3
pytestmark = pytest.mark.skipif(library() is None, reason="no C compiler for the loop")


def signals(m):
    """Every output and input of every component."""
    return [f"{n}.{p}" for n, c in m.components.items() for p in c.outputs + c.inputs]


def both(make, T, **run):
    """The results of ``make(native)`` run natively and in Python (an error's result)."""
    out = []
    for native in (True, False):
        m = make(native)
        try:
            r = m.run(T, record=signals(m), **run)
        except CosimError as exc:
            r = exc.result
            r.error_text = str(exc)
        out.append(r)
    return out


def assert_same_bits(a, b):
    assert a.signals == b.signals
    assert np.array_equal(a.ticks, b.ticks)
    for s in a.signals:
        assert np.array_equal(a[s], b[s], equal_nan=True), s
    assert (a.status, a.t_end) == (b.status, b.t_end)
    assert getattr(a, "error_text", None) == getattr(b, "error_text", None)
    assert "native_ticks" not in b.metrics


def reference_pair(version, coupling):
    """Dahlquist -> gain and offset -> Feedthrough (its Integer and Boolean ports too)."""
    def make(native):
        m = Master(h=H, coupling=coupling(native=native))
        m.add(fmu(REFERENCE_FMUS / version / "Dahlquist.fmu", name="d", isolate=False))
        m.add(fmu(REFERENCE_FMUS / version / "Feedthrough.fmu", name="f", isolate=False))
        m.connect("d.x", "f.Float64_continuous_input", modifiers=[Linear(2.0, 0.5)])
        if version == "2":
            m.connect("d.x", "f.Int32_input", modifiers=[Linear(10.0, 0.0)])
            m.connect("d.x", "f.Boolean_input", modifiers=[Linear(1.0, -0.5)])
        return m
    return make


@pytest.mark.parametrize("coupling", [Feedthrough, Jacobi])
@pytest.mark.parametrize("t0, every", [(0.0, 1), (0.25, 7)])
def test_reference_fmus_fmi2(coupling, t0, every):
    """Every tick but the last in C (the last ends the run in Python), the same bits,
    from a start time off zero and with a decimated record too."""
    a, b = both(reference_pair("2", coupling), t0 + 2.0, start_time=t0, every=every)
    assert_same_bits(a, b)
    assert a.metrics["native_ticks"] == 2000
    # the Integer input went through as round(10 x + 0), the Boolean as x - 0.5 != 0
    # (the Feedthrough FMU's outputs are its inputs: at once, or a step later by jacobi)
    lag = 0 if coupling is Feedthrough else 1
    if every > 1:
        return
    n = len(a.ticks) - lag
    assert np.array_equal(a["f.Int32_output"][lag:], np.round(a["f.Int32_input"])[:n])
    assert np.array_equal(a["f.Boolean_output"][lag:], (a["f.Boolean_input"] != 0)[:n])


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_own_plants_coupled_through_gains(version):
    """The project's reduced and linear FMUs tilting each other (bench_ssp's system),
    FMI 2.0 and 3.0, under jacobi: libcosim's nanosecond time arithmetic in C."""
    def make(native):
        m = Master(h=H, coupling=Jacobi(native=native))
        for name in ("reduced", "linear"):
            m.add(fmu(build(name, version).path, name=name, isolate=False))
        for a, b in (("reduced", "linear"), ("linear", "reduced")):
            m.connect(f"{a}.u", f"{b}.beta", modifiers=[Linear(0.05, 0.001)])
            m.connect(f"{a}.u_dot", f"{b}.beta_dot", modifiers=[Linear(0.05, 0.001)])
        return m
    a, b = both(make, 2.0)
    assert_same_bits(a, b)
    assert a.metrics["native_ticks"] == 2000
    assert np.ptp(a["reduced.u"]) > 1e-4  # something moved


def test_python_component_and_rates():
    """A Python source every 10 ticks, an FMU plant every tick, an FMU every 5: every
    tick in C, which hands the source to Python at its place in its ticks."""
    def make(native):
        m = Master(h=H, coupling=Feedthrough(native=native))
        m.add(Signal("src", {"beta": lambda t: 0.01 * np.sin(3 * t),
                             "beta_dot": lambda t: 0.03 * np.cos(3 * t)}), period=0.01)
        m.add(fmu(build("reduced", "2.0").path, name="plant", isolate=False))
        m.add(fmu(build("linear", "3.0").path, name="slow", isolate=False), period=0.005)
        for p in ("beta", "beta_dot"):
            m.connect(f"src.{p}", f"plant.{p}")
        m.connect("plant.u", "slow.beta", modifiers=[Linear(0.5, 0.0)])
        return m
    a, b = both(make, 1.0)
    assert_same_bits(a, b)
    assert a.metrics["native_ticks"] == 1000  # all but the last, which ends the run
    assert np.ptp(a["slow.u"]) > 0


class Offset(Component):
    """A Python block every 100 ticks: its input plus an offset one can manipulate."""

    inputs, outputs, feedthrough = ("x",), ("y",), True

    def __init__(self):
        self.name, self.b, self.x = "offset", 0.0, 0.0

    def set_inputs(self, values):
        self.x = values[0]

    def do_step(self, tick, n):
        self.y = self.x + self.b

    def get_outputs(self):
        return [getattr(self, "y", 0.0)]

    def set_parameter(self, name, value):
        self.b = value


def test_manipulations_enter_python_at_their_ticks():
    def make(native):
        m = reference_pair("2", Feedthrough)(native)
        m.add(Offset(), period=0.1)
        m.connect("d.x", "offset.x")
        m.connect("offset.y", "f.Float64_discrete_input")
        return m
    manips = [(333, "offset.b", -2.0), (1234, "offset.b", -0.5)]
    a, b = both(make, 2.0, manipulations=manips)
    assert_same_bits(a, b)
    # Python at the 2 manipulations' ticks and the last; the block entered from C
    assert a.metrics["native_ticks"] == 2001 - 2 - 1
    assert a.manipulations == b.manipulations == manips
    assert a["f.Float64_discrete_output"][400] == a["d.x"][400] - 2.0


def test_other_observers_and_the_switch_keep_python(monkeypatch):
    make = reference_pair("2", Feedthrough)
    m = make(True)
    m.observe(type("Every", (), {"start": lambda s, r, n: None,
                                 "observe": lambda s, k: None,
                                 "finish": lambda s, k: None})())
    assert "native_ticks" not in m.run(0.1, record=["d.x"]).metrics
    monkeypatch.setenv("COSIM_NATIVE", "0")
    assert "native_ticks" not in make(True).run(0.1, record=["d.x"]).metrics


def test_noise_makes_its_target_python():
    """A connection with noise is Python's; the rest stays in C where it can."""
    def make(native):
        m = reference_pair("2", Feedthrough)(native)
        m.connections[0].modifiers.append(GaussianNoise(0.1))
        return m
    a, b = both(make, 0.5)
    assert_same_bits(a, b)
    assert "native_ticks" not in a.metrics  # the Feedthrough steps every tick in Python


@pytest.fixture(scope="module")
def probe_lib(tmp_path_factory):
    return compile_probe(tmp_path_factory.mktemp("probe"))


REAL_ONLY = [v for v in VARIABLES if v[1] == "Real"]


@pytest.mark.parametrize("fault", ["discard_step 0.5", "terminate_step 0.5",
                                   "error_step 0.25", "overflow 0.3", "warn_step 0.1",
                                   "error_set 0.4"])
def test_faults_end_the_run_as_in_python(fault, probe_lib, tmp_path):
    """A refused step, an FMU ending the simulation, an output that is not finite, a
    warning: raised or carried on at the same tick with the same text and rows."""
    path = probe_fmu(tmp_path / "probe.fmu", probe_lib, fault,
                     model_description(REAL_ONLY))

    def make(native):
        m = Master(h=H, coupling=Feedthrough(native=native))
        m.add(fmu(path, name="probe", settings={"x": 0.7}, isolate=False))
        m.add(fmu(REFERENCE_FMUS / "2" / "Dahlquist.fmu", name="d", isolate=False))
        return m
    a, b = both(make, 1.0)
    assert_same_bits(a, b)
    assert a.metrics["native_ticks"] > 0
    if fault.startswith(("discard", "error_step")):
        assert a.status == "failed"
        assert "returned" in a.error_text and "probe" in a.error_text
    if fault.startswith("error_set"):  # named with its time and the FMU's own message
        assert re.search(r"'probe', t=0.400 s: setting the inputs failed: fmi2SetReal "
                         r"failed .*: input refused", a.error_text)
    if fault.startswith("overflow"):
        with pytest.raises(SimulationError, match=r"'probe', variable 'y', t=0.301 s: output is not finite"):
            make(True).run(1.0)
    if fault.startswith("terminate"):
        assert a.status != "failed" and a.t_end == pytest.approx(0.5, abs=2 * H)


def test_an_integer_input_out_of_its_range():
    """Python's own conversion says so, natively too."""
    def make(native):
        m = reference_pair("2", Feedthrough)(native)
        m.connections[1].modifiers[0] = Linear(1e10, 0.0)
        return m
    a, b = both(make, 0.5)
    assert_same_bits(a, b)
    assert "does not fit Integer" in a.error_text


class Drift(Component):
    """A Python plant every 10 ticks (no feedthrough): y integrates u."""

    inputs, outputs = ("u",), ("y",)

    def __init__(self, fail_at=None):
        self.name, self.fail_at, self.y, self.u = "drift", fail_at, 0.0, 0.0

    def set_inputs(self, values):
        self.u = values[0]

    def do_step(self, tick, n):
        if self.fail_at is not None and tick >= self.fail_at:
            raise RuntimeError("the integrator diverged")
        self.y += self.u * n * 1e-3

    def get_outputs(self):
        return [self.y]


@pytest.mark.parametrize("fail_at", [None, 730])
def test_a_python_plant_and_its_failure(fail_at):
    """A Python plant: Python at its ticks, C between; its failure ends the run as in
    the Python loop, with the rows before it."""
    def make(native):
        m = reference_pair("2", Feedthrough)(native)
        m.add(Drift(fail_at), period=0.01)
        m.connect("f.Float64_continuous_output", "drift.u")
        m.connect("drift.y", "f.Float64_discrete_input")
        return m
    a, b = both(make, 1.0)
    assert_same_bits(a, b)
    assert a.metrics["native_ticks"] == (900 if fail_at is None else 730 - 73)
    if fail_at:
        assert "'drift'" in a.error_text and "the integrator diverged" in a.error_text


@pytest.mark.parametrize("scenario, plant", [("lqr-step", "fmu:reduced"),
                                             ("lqr-step", "fmu3:full"),
                                             ("rentsch-circle", "fmu:full")])
def test_scenarios_on_fmu_plants(scenario, plant):
    """The closed loops on FMU plants (the servo's C twin beside them, the Python
    controller and reference entered from C): the same bits as every tick in Python."""
    from cosim.studies.scenarios import SCENARIOS
    from cosim.studies.systems import build as build_system
    out = []
    for native in (True, False):
        m, rec = build_system(SCENARIOS[scenario], plant)
        m.coupling = type(m.coupling)(native=native)
        run = m.run(1.0, record=False)
        out.append((rec.result(run.status), run))
    (a, run_a), (b, run_b) = out
    assert_same_bits(a, b)
    assert run_a.metrics["native_ticks"] == 1000 and "native_ticks" not in run_b.metrics
    assert type(m.components["servo"]).__name__ == "CoSimulationFMU"


def test_a_closed_loop_on_an_isolated_fmu_plant_runs_in_its_child():
    """A user's FMU plant (isolated): the servo's C twin is isolated beside it, the two
    are gathered into one child process, and the loop runs there between the Python
    controller's samples: the same bits as the plant in this process, natively or not."""
    from cosim.studies.scenarios import SCENARIOS
    from cosim.studies.systems import build as build_system
    out = []
    for settings, native in (({"fmu:isolate": "true"}, True), ({}, True), ({}, False)):
        m, rec = build_system(SCENARIOS["lqr-step"], "fmu:reduced", settings)
        m.coupling = type(m.coupling)(native=native)
        run = m.run(1.0, record=False)
        out.append((rec.result(run.status), run, m))
    (a, run_a, m_a), (b, _, _), (c, _, _) = out
    servo, plant = m_a.components["servo"], m_a.components["plant"]
    assert type(servo).__name__ == type(plant).__name__ == "IsolatedFMU"
    assert servo.group is plant.group and servo.group.gathered
    assert run_a.metrics["native_ticks"] == 1000
    for s in a.signals:
        assert np.array_equal(a[s], b[s]) and np.array_equal(a[s], c[s]), s


def test_a_record_without_signals_keeps_its_ticks():
    def make(native):
        return reference_pair("2", Feedthrough)(native)
    a, b = (make(n).run(0.5, record=[], every=10) for n in (True, False))
    assert np.array_equal(a.ticks, b.ticks) and len(a.ticks) == 51
    assert a.metrics["native_ticks"] == 500


# --- FMUs in a child process: the loop runs there, a stretch a round trip ----------------

def test_isolated_fmus_run_the_loop_in_their_child(tmp_path):
    """An SSP's FMUs in one child process: the same bits as the Python loop over the
    same child and as the loop in this process, every tick but the last in the child."""
    import ssp_files as S
    from cosim.ssp import load_ssp, output_signals
    ins = [S.connector("beta", "input"), S.connector("beta_dot", "input")]
    outs = [S.connector(n, "output") for n in ("u", "u_dot")]
    elements = [S.component(n, f"{n}.fmu", ins + outs) for n in ("reduced", "linear")]
    links = [S.connection(f"{a}.{p}", f"{b}.{q}", 0.05, 0.001)
             for a, b in (("reduced", "linear"), ("linear", "reduced"))
             for p, q in (("u", "beta"), ("u_dot", "beta_dot"))]
    folder = S.write(tmp_path / "pair", S.ssd(S.system("pair", elements, links), stop=2.0,
                                               base_step=H),
                     fmus=[build(n, "2.0").path for n in ("reduced", "linear")]).parent
    (folder / "ballplate_reduced.fmu").rename(folder / "reduced.fmu")
    (folder / "ballplate_linear.fmu").rename(folder / "linear.fmu")
    out = {}
    for key, isolate, native in (("child", True, True), ("python", True, False),
                                 ("here", False, True)):
        m = load_ssp(folder, isolate=isolate)
        m.coupling = type(m.coupling)(native=native)
        out[key] = m.run(2.0, record=output_signals(m))
    assert_same_bits(out["child"], out["python"])
    for s in out["child"].signals:
        assert np.array_equal(out["child"][s], out["here"][s]), s
    assert out["child"].metrics["native_ticks"] == out["here"].metrics["native_ticks"] == 2000


@pytest.mark.parametrize("fault", ["discard_step 0.5", "terminate_step 0.5",
                                   "error_step 0.25", "overflow 0.3", "segv_step 0.3",
                                   "abort_step 0.2", "error_set 0.4"])
def test_isolated_faults_end_the_run_as_in_python(fault, probe_lib, tmp_path):
    """A refused step, an end, a non-finite output, a crash of the child: the same
    error, time and rows as the Python loop stepping the same child (a crash named by
    the call the child's loop was in, from the page it writes before every call)."""
    path = probe_fmu(tmp_path / "probe.fmu", probe_lib, fault,
                     model_description(REAL_ONLY))

    def make(native):
        m = Master(h=H, coupling=Feedthrough(native=native))
        m.add(fmu(path, name="probe", settings={"x": 0.7}, isolate=True))
        return m
    a, b = both(make, 1.0)
    assert_same_bits(a, b)
    assert a.metrics["native_ticks"] > 0
    if fault.startswith(("segv", "abort")):
        assert "the FMU process died with signal" in a.error_text and len(a.ticks) > 100


def test_an_isolated_fmu_that_hangs_is_killed_and_named(probe_lib, tmp_path):
    """No call done for ``step_timeout``: the child is killed, the FMU and the time
    named as the Python loop names them, the rows before kept."""
    path = probe_fmu(tmp_path / "probe.fmu", probe_lib, "hang_step 0.05",
                     model_description(REAL_ONLY))

    def make(native):
        m = Master(h=H, coupling=Feedthrough(native=native))
        m.add(fmu(path, name="probe", settings={"x": 0.7}, isolate=True, step_timeout=0.5))
        return m
    a, b = both(make, 1.0)
    assert_same_bits(a, b)
    assert re.search(r"'probe', t=0.050 s: no answer from fmi2DoStep at t = 0.05 s after "
                     r"0.5 s", a.error_text) and len(a.ticks) == 51


def isolated_pair(extra=None):
    """Dahlquist -> gain -> Feedthrough, each FMU added alone and isolated (no group),
    as a user adds FMUs of other tools; ``extra(m)`` adds more."""
    def make(native):
        m = Master(h=H, coupling=Feedthrough(native=native))
        m.add(fmu(REFERENCE_FMUS / "2" / "Dahlquist.fmu", name="d", isolate=True))
        m.add(fmu(REFERENCE_FMUS / "2" / "Feedthrough.fmu", name="f", isolate=True))
        m.connect("d.x", "f.Float64_continuous_input", modifiers=[Linear(2.0, 0.5)])
        if extra is not None:
            extra(m)
        return m
    return make


def runs(make, T):
    """``both`` keeping the masters: ((native result, master), (Python result, master))."""
    out = []
    for native in (True, False):
        m = make(native)
        out.append((m.run(T, record=signals(m)), m))
    return out


def test_isolated_fmus_added_one_by_one_share_a_child():
    """Isolated FMUs without a group are gathered into one child process per run
    (IsolatedFMU.gather), where the loop runs over all of them: the same bits as the
    Python loop over that child and as both FMUs in this process."""
    (a, m), (b, _) = runs(isolated_pair(), 2.0)
    assert_same_bits(a, b)
    assert a.metrics["native_ticks"] == 2000
    d, f = m.components["d"], m.components["f"]
    assert d.group is f.group and d.group.gathered and (d.slot, f.slot) == (0, 1)
    here = Master(h=H)
    here.add(fmu(REFERENCE_FMUS / "2" / "Dahlquist.fmu", name="d", isolate=False))
    here.add(fmu(REFERENCE_FMUS / "2" / "Feedthrough.fmu", name="f", isolate=False))
    here.connect("d.x", "f.Float64_continuous_input", modifiers=[Linear(2.0, 0.5)])
    c = here.run(2.0, record=signals(here))
    for s in c.signals:
        assert np.array_equal(a[s], c[s]), s


@pytest.mark.parametrize("fault, text", [
    ("segv_step 0.3", r"component 'probe', t=0.300 s: the FMU process died with signal "
                      r"SIGSEGV during fmi2DoStep"),
    ("hang_step 0.05", r"component 'probe', t=0.050 s: no answer from fmi2DoStep at "
                       r"t = 0.05 s after 0.5 s")])
def test_a_failure_among_gathered_fmus_is_named_by_its_fmu(fault, text, probe_lib,
                                                             tmp_path):
    """The gathered FMUs step one round trip each where Python steps them, so a crash or
    a hang is named by the FMU that had it, natively (the child's page) and in Python
    alike, and the others end with the child."""
    path = probe_fmu(tmp_path / "probe.fmu", probe_lib, fault, model_description(REAL_ONLY))
    a, b = both(isolated_pair(lambda m: m.add(fmu(path, name="probe", isolate=True,
                                                  settings={"x": 0.7}, step_timeout=0.5))),
                1.0)
    assert_same_bits(a, b)
    assert a.metrics["native_ticks"] > 0
    assert re.search(text, a.error_text), a.error_text


def test_an_fmu_instantiated_once_per_process_keeps_its_own(monkeypatch):
    """An FMU that declares canBeInstantiatedOnlyOncePerProcess is not gathered: with
    it the run's FMUs are in two processes, which the loop does not cross (Python steps
    the run), and the results are the same bits."""
    from cosim.fmi.archive import FMUFile
    once = FMUFile(REFERENCE_FMUS / "2" / "Dahlquist.fmu", "d")
    monkeypatch.setattr(once.md.coSimulation, "canBeInstantiatedOnlyOncePerProcess", True)

    def make(native):
        m = Master(h=H, coupling=Feedthrough(native=native))
        m.add(fmu(once, name="d", isolate=True))
        m.add(fmu(REFERENCE_FMUS / "2" / "Feedthrough.fmu", name="f", isolate=True))
        m.connect("d.x", "f.Float64_continuous_input", modifiers=[Linear(2.0, 0.5)])
        return m
    (a, m), (b, _) = runs(make, 0.2)
    assert_same_bits(a, b)
    assert "native_ticks" not in a.metrics
    assert m.components["d"].group is None and m.components["f"].group is None
    gathered = isolated_pair()(True)
    c = gathered.run(0.2, record=signals(gathered))
    assert c.metrics["native_ticks"] == 200
    assert np.array_equal(a["f.Float64_continuous_output"], c["f.Float64_continuous_output"])


def test_a_gathered_group_runs_again_to_the_same_bits():
    """A second run of the same master starts the gathered child again (the group is
    kept) and gives the same bits; an FMU added between the runs joins the group."""
    m = isolated_pair()(True)
    first = m.run(0.5, record=signals(m))
    second = m.run(0.5, record=signals(m))
    for s in first.signals:
        assert np.array_equal(first[s], second[s]), s
    m.add(fmu(REFERENCE_FMUS / "2" / "Dahlquist.fmu", name="d2", isolate=True))
    third = m.run(0.5, record=signals(m))
    assert m.components["d2"].group is m.components["d"].group
    assert third.metrics["native_ticks"] == 500
    assert np.array_equal(third["d2.x"], third["d.x"])


def test_model_exchange_among_gathered_fmus_is_stepped_by_python():
    """A Model Exchange FMU shares the gathered child but has no step in C: Python steps
    the run, and the record is the same bits as with every FMU in this process."""
    def make(isolate):
        m = Master(h=H)
        m.add(fmu(REFERENCE_FMUS / "2" / "Dahlquist.fmu", name="d", isolate=isolate))
        m.add(fmu(REFERENCE_FMUS / "2" / "VanDerPol.fmu", name="vdp", isolate=isolate,
                  kind="ModelExchange"))
        m.add(fmu(REFERENCE_FMUS / "2" / "Feedthrough.fmu", name="f", isolate=isolate))
        m.connect("vdp.x0", "f.Float64_continuous_input")
        return m
    m = make(True)
    a = m.run(0.5, record=signals(m))
    assert m.components["vdp"].group is m.components["d"].group is m.components["f"].group
    assert "native_ticks" not in a.metrics
    here = make(False)
    b = here.run(0.5, record=signals(here))
    for s in a.signals:
        assert np.array_equal(a[s], b[s]), s
