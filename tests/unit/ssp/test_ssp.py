"""SSP in: systems of FMUs read from SSP 1.0 files (cosim.ssp) and run under both
couplings. Under ``jacobi`` they are checked against libcosim's run of the same file
(1e-12 of each signal's largest magnitude); under ``feedthrough`` against closed forms
of the Reference-FMUs they hold (Dahlquist's explicit Euler, Feedthrough's copy). Every
refusal is one line naming the file and the element."""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile

import numpy as np
import pytest

import cosim
from cosim.ssp import SSPError, load_ssp, to_ssp
from tests import ssp_files as S

pytestmark = pytest.mark.skipif(not S.REF.is_dir(), reason=f"no Reference-FMUs at {S.REF}")

FT_IN, FT_OUT = "Float64_continuous_input", "Float64_continuous_output"


def ref(name):
    return str(S.REF / "2" / f"{name}.fmu")


def chain(hint=None, factor=3.0, offset=0.5, extra_ft2="", base_step=0.1, k=2.0):
    """Dahlquist (k by an inline binding) -> gain/offset -> Feedthrough ft1 (period
    ``hint``) -> ft2; VanDerPol into ft2's discrete input."""
    comps = [
        S.component("dq", "Dahlquist.fmu", [S.connector("x", "output"),
                                            S.connector("k", "parameter")], inline={"k": k}),
        S.component("ft1", "Feedthrough.fmu", [S.connector(FT_IN, "input"),
                                               S.connector(FT_OUT, "output")], hint=hint),
        S.component("ft2", "Feedthrough.fmu", [S.connector(FT_IN, "input"),
                                               S.connector(FT_OUT, "output"),
                                               S.connector("Float64_discrete_input", "input"),
                                               S.connector("Float64_discrete_output",
                                                           "output")]),
        S.component("vdp", "VanDerPol.fmu", [S.connector("x0", "output"),
                                             S.connector("x1", "output")]),
    ]
    conns = [S.connection("dq.x", f"ft1.{FT_IN}", factor, offset),
             S.connection(f"ft1.{FT_OUT}", f"ft2.{FT_IN}"),
             S.connection("vdp.x0", "ft2.Float64_discrete_input", 0.5, None)]
    return S.ssd(S.system("sys", comps, conns), stop=2.0, base_step=base_step)


FMUS = [ref("Dahlquist"), ref("Feedthrough"), ref("VanDerPol")]


def run(path, stop=None, isolate=False, **kw):
    m = load_ssp(path, isolate=isolate, **kw)
    return m, m.run(stop if stop is not None else m.default_experiment.stop,
                    start_time=m.default_experiment.start)


# --- the reader and the master -----------------------------------------------------------

def test_components_periods_and_experiment_as_the_ssd_says(tmp_path):
    p = S.write(tmp_path, chain(hint=0.2), FMUS)
    m = load_ssp(p, isolate=False)
    assert list(m.components) == ["dq", "ft1", "ft2", "vdp"]
    assert m.period == {"dq": 1, "ft1": 2, "ft2": 1, "vdp": 1}
    assert m.default_experiment == cosim.ssp.Experiment(0.0, 2.0, 0.1)
    assert m.coupling.name == "jacobi"  # written for libcosim: it carries the OSP algorithm
    assert load_ssp(p, isolate=False, coupling="feedthrough").coupling.name == "feedthrough"
    no_osp = S.write(tmp_path / "b", chain(base_step=None), FMUS)
    assert load_ssp(no_osp, isolate=False).coupling.name == "feedthrough"
    assert load_ssp(no_osp, isolate=False).h == 1e-3  # no base step: the master's default


def test_feedthrough_coupling_passes_values_within_the_step(tmp_path):
    """Closed form: Dahlquist's Euler x_k = (1 - k h)^k; ft1 = 3 x + 0.5 at its own
    samples (period 0.2 s), ft2 copies ft1 in the same tick."""
    p = S.write(tmp_path, chain(hint=0.2), FMUS)
    _, r = run(p, coupling="feedthrough")
    k = np.arange(len(r))
    x = r["dq.x"]
    assert np.allclose(x, 0.8 ** k, rtol=1e-14, atol=0)
    held = 3.0 * x[2 * (k // 2)] + 0.5
    assert np.array_equal(r[f"ft1.{FT_OUT}"], held)
    assert np.array_equal(r[f"ft2.{FT_OUT}"], held)
    assert np.array_equal(r["ft2.Float64_discrete_output"], 0.5 * r["vdp.x0"])


def test_jacobi_coupling_passes_a_value_one_step_later_per_fmu(tmp_path):
    p = S.write(tmp_path, chain(), FMUS)
    _, r = run(p)
    k = np.arange(len(r))
    ft1 = 3.0 * 0.8 ** np.maximum(k - 1, 0) + 0.5   # x of the step before; t0: propagated
    ft2 = 3.0 * 0.8 ** np.maximum(k - 2, 0) + 0.5
    assert np.allclose(r[f"ft1.{FT_OUT}"], ft1, rtol=1e-14, atol=0)
    assert np.allclose(r[f"ft2.{FT_OUT}"], ft2, rtol=1e-14, atol=0)


def _close_to(ours, theirs):
    """The same bits: under jacobi the master reckons time as libcosim does (integer
    nanoseconds, cosim.core.ticks.NanosecondClock), so every FMU gets the same doubles
    and every value libcosim records is ours exactly."""
    return np.array_equal(ours, theirs)


@pytest.mark.parametrize("hint", [None, 0.2, 0.3])
def test_jacobi_equals_libcosim_on_the_reference_fmus(tmp_path, hint):
    ok, why = S.libcosim_usable()
    if not ok:
        pytest.skip(why)
    p = S.write(tmp_path, chain(hint=hint), FMUS)
    _, r = run(p)
    signals = ["dq.x", f"ft1.{FT_OUT}", f"ft2.{FT_OUT}", "ft2.Float64_discrete_output",
               "vdp.x0", "vdp.x1"]
    theirs = S.libcosim_run(tmp_path, signals, len(r) - 1)
    for s in signals:  # libcosim's rows are after each step: ours from t1
        assert _close_to(r[s][1:], theirs[s]), s


def test_jacobi_equals_libcosim_with_the_fmus_isolated(tmp_path):
    """Each FMU in a child process (the default for a user's FMU): the time and step
    sizes travel to the child as libcosim reckons them, so the bits are the same."""
    ok, why = S.libcosim_usable()
    if not ok:
        pytest.skip(why)
    p = S.write(tmp_path, chain(hint=0.2), FMUS)
    m, r = run(p, isolate=True)
    assert all(type(c).__name__ == "IsolatedFMU" for c in m.components.values())
    signals = ["dq.x", f"ft1.{FT_OUT}", f"ft2.{FT_OUT}", "vdp.x0", "vdp.x1"]
    theirs = S.libcosim_run(tmp_path, signals, len(r) - 1)
    for s in signals:
        assert _close_to(r[s][1:], theirs[s]), s


def test_an_fmu_instantiated_once_per_process_gets_a_child_of_its_own(tmp_path, monkeypatch):
    """The system's isolated FMUs share one child, but one that declares
    canBeInstantiatedOnlyOncePerProcess (here VanDerPol, by a patched description) has
    its own, and the results are those of all in this process."""
    from cosim.fmi.archive import FMUFile
    p = S.write(tmp_path, chain(hint=0.2), FMUS)
    _, inproc = run(p)
    plain = FMUFile.once_per_process
    monkeypatch.setattr(FMUFile, "once_per_process",
                        lambda self, kind: "VanDerPol" in self.path or plain(self, kind))
    m, r = run(p, isolate=True)
    groups = {n: c.group for n, c in m.components.items()}
    assert groups["dq"] is groups["ft1"] is groups["ft2"]
    assert groups["vdp"] is not groups["dq"] and groups["vdp"] is not None
    for s in ["dq.x", f"ft2.{FT_OUT}", "ft2.Float64_discrete_output", "vdp.x0"]:
        assert np.array_equal(r[s], inproc[s]), s


def test_jacobi_equals_libcosim_on_our_plant_fmu_with_an_ssv(tmp_path):
    """The reduced plant (FMI 2.0, ours) tilted by VanDerPol and Dahlquist through
    gains, its start position from an .ssv file; 1 ms for 1 s."""
    ok, why = S.libcosim_usable()
    if not ok:
        pytest.skip(why)
    from cosim.models.fmu.build import build
    plant = str(build("reduced", "2.0").path)
    ins = ["alpha", "alpha_dot", "beta", "beta_dot"]
    outs = ["u", "v", "u_dot", "v_dot", "F_n"]
    comps = [
        S.component("plant", "reduced.fmu", [S.connector(n, "input") for n in ins]
                    + [S.connector(n, "output") for n in outs], ssv="start.ssv"),
        S.component("vdp", "VanDerPol.fmu", [S.connector("x0", "output"),
                                             S.connector("x1", "output")]),
        S.component("dq", "Dahlquist.fmu", [S.connector("x", "output")], hint=0.01),
    ]
    conns = [S.connection("vdp.x0", "plant.beta", 0.02, None),
             S.connection("vdp.x1", "plant.beta_dot", 0.02, None),
             S.connection("dq.x", "plant.alpha", 0.03, -0.01)]
    text = S.ssd(S.system("sys", comps, conns), stop=1.0, base_step=0.001)
    folder = tmp_path / "sys"
    folder.mkdir()
    (folder / "reduced.fmu").write_bytes(open(plant, "rb").read())
    S.write(folder, text, [ref("VanDerPol"), ref("Dahlquist")],
            {"start.ssv": S.ssv_file({"u0": 0.05, "v0": -0.02})})
    _, r = run(folder)
    assert r["plant.u"][0] == 0.05 and r["plant.v"][0] == -0.02  # the .ssv applied
    signals = [f"plant.{n}" for n in outs]
    theirs = S.libcosim_run(folder, signals, len(r) - 1)
    for s in signals:
        assert _close_to(r[s][1:], theirs[s]), s
    assert np.ptp(r["plant.u"]) > 1e-3  # the ball moved: the comparison saw dynamics


def test_an_archive_runs_as_its_folder(tmp_path):
    folder = tmp_path / "f"
    S.write(folder, chain(), FMUS)
    arc = S.archive(folder, tmp_path / "sys.ssp")
    _, a = run(folder)
    _, b = run(arc)
    for s in a.signals:
        assert np.array_equal(a[s], b[s])


def test_units_are_converted_by_the_ssds_definitions(tmp_path):
    units = ('<ssd:Units><ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>'
             '<ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit>'
             '<ssc:Unit name="K"><ssc:BaseUnit K="1"/></ssc:Unit></ssd:Units>')

    def text(unit):
        comps = [S.component("dq", "Dahlquist.fmu", [S.connector("x", "output", unit="m")]),
                 S.component("ft", "Feedthrough.fmu", [
                     S.connector(FT_IN, "input", unit="mm"), S.connector(FT_OUT, "output"),
                     S.connector("Float64_discrete_input", "input", unit=unit),
                     S.connector("Float64_discrete_output", "output")])]
        conns = [S.connection("dq.x", f"ft.{FT_IN}"),
                 S.connection("dq.x", "ft.Float64_discrete_input")]
        return S.ssd(S.system("sys", comps, conns), units=units)
    p = S.write(tmp_path, text("K"), FMUS)
    with pytest.raises(SSPError, match=r"connection 'dq\.x -> ft\.Float64_discrete_input'"
                       r": unit 'm' cannot be converted to 'K'"):
        load_ssp(p, isolate=False)
    p = S.write(tmp_path, text("m"), FMUS)
    _, r = run(p, stop=0.005, coupling="feedthrough")
    assert np.allclose(r[f"ft.{FT_OUT}"], 1000.0 * r["dq.x"], rtol=1e-15)
    assert np.array_equal(r["ft.Float64_discrete_output"], r["dq.x"])  # same unit: as is
    p = S.write(tmp_path, text("inch"), FMUS)
    with pytest.raises(SSPError, match=r"unit 'inch' has no definition \(expected a unit "
                       r"defined in the SSD's Units"):
        load_ssp(p, isolate=False)


def test_degC_to_K_uses_the_offsets(tmp_path):
    units = ('<ssd:Units><ssc:Unit name="degC"><ssc:BaseUnit K="1" offset="273.15"/>'
             '</ssc:Unit><ssc:Unit name="K"><ssc:BaseUnit K="1"/></ssc:Unit></ssd:Units>')
    comps = [S.component("dq", "Dahlquist.fmu", [S.connector("x", "output", unit="degC")]),
             S.component("ft", "Feedthrough.fmu", [S.connector(FT_IN, "input", unit="K"),
                                                   S.connector(FT_OUT, "output")])]
    p = S.write(tmp_path, S.ssd(S.system("sys", comps, [S.connection("dq.x", f"ft.{FT_IN}")]),
                                units=units), FMUS)
    _, r = run(p, stop=0.003, coupling="feedthrough")
    assert np.array_equal(r[f"ft.{FT_OUT}"], r["dq.x"] + 273.15)


def test_boolean_and_integer_mappings(tmp_path):
    bmap = ('<ssc:BooleanMappingTransformation><ssc:MapEntry source="false" target="true"/>'
            '</ssc:BooleanMappingTransformation>')
    imap = ('<ssc:IntegerMappingTransformation><ssc:MapEntry source="3" target="7"/>'
            '</ssc:IntegerMappingTransformation>')
    conn = [S.connector("Boolean_input", "input", "Boolean"),
            S.connector("Boolean_output", "output", "Boolean"),
            S.connector("Int32_input", "input", "Integer"),
            S.connector("Int32_output", "output", "Integer")]
    comps = [S.component("a", "Feedthrough.fmu", conn, inline={"Int32_input": 3}),
             S.component("b", "Feedthrough.fmu", conn)]
    conns = [S.connection("a.Boolean_output", "b.Boolean_input", extra=bmap),
             S.connection("a.Int32_output", "b.Int32_input", extra=imap)]
    p = S.write(tmp_path, S.ssd(S.system("sys", comps, conns)), FMUS)
    _, r = run(p, stop=0.003, coupling="feedthrough")
    assert list(r["a.Boolean_output"]) == [0.0] * 4 and list(r["b.Boolean_output"]) == [1.0] * 4
    assert list(r["a.Int32_output"]) == [3.0] * 4 and list(r["b.Int32_output"]) == [7.0] * 4


def test_a_nested_system_is_flattened_with_its_transformations(tmp_path):
    inner = S.system("sub", [S.component("ft1", "Feedthrough.fmu", [
        S.connector(FT_IN, "input"), S.connector(FT_OUT, "output")])],
        [S.connection("in", f"ft1.{FT_IN}", 3.0, None),
         S.connection(f"ft1.{FT_OUT}", "out", None, 0.5)],
        connectors=[S.connector("in", "input"), S.connector("out", "output")])
    comps = [S.component("dq", "Dahlquist.fmu", [S.connector("x", "output")]), inner,
             S.component("ft2", "Feedthrough.fmu", [S.connector(FT_IN, "input"),
                                                    S.connector(FT_OUT, "output")])]
    conns = [S.connection("dq.x", "sub.in"), S.connection("sub.out", f"ft2.{FT_IN}")]
    p = S.write(tmp_path, S.ssd(S.system("sys", comps, conns)), FMUS)
    m, r = run(p, stop=0.01, coupling="feedthrough")
    assert list(m.components) == ["dq", "sub/ft1", "ft2"]
    assert np.allclose(r[f"sub/ft1.{FT_OUT}"], 3.0 * r["dq.x"], rtol=1e-15)
    assert np.allclose(r[f"ft2.{FT_OUT}"], 3.0 * r["dq.x"] + 0.5, rtol=1e-15)


def test_ssv_prefix_ssm_mapping_and_top_level_parameters(tmp_path):
    """A prefix selects its parameters; an .ssm renames and scales; a top-level
    parameter connector feeds a component's, and --set reaches it by name."""
    h = 0.1  # Dahlquist's own solver step

    def k_of(r):  # Dahlquist's first Euler step: x1 = 1 - k h
        return (1.0 - float(r["dq.x"][1])) / h
    files = {"p.ssv": S.ssv_file({"P.k": 4.0, "Q.k": 9.0}),
             "g.ssv": S.ssv_file({"gain": 1.5}),
             "map.ssm": S.ssm_file([("gain", "k", 2.0)])}
    dq = [S.connector("x", "output"), S.connector("k", "parameter")]
    for comp, want in ((S.component("dq", "Dahlquist.fmu", dq, ssv="p.ssv", prefix="P."), 4),
                       (S.component("dq", "Dahlquist.fmu", dq, ssv="g.ssv", ssm="map.ssm"),
                        3)):
        p = S.write(tmp_path, S.ssd(S.system("sys", [comp])), FMUS, files)
        assert k_of(run(p, stop=0.2, h=h)[1]) == pytest.approx(want, rel=1e-12)
    top = S.system("sys", [S.component("dq", "Dahlquist.fmu", dq, inline={"k": 1.0})],
                   [S.connection("K", "dq.k")], connectors=[S.connector("K", "parameter")],
                   bindings='<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
                   + S.params({"K": 6.0}) + '</ssd:ParameterValues></ssd:ParameterBinding>'
                   '</ssd:ParameterBindings>')
    p = S.write(tmp_path, S.ssd(top), FMUS)
    assert k_of(run(p, stop=0.2, h=h)[1]) == pytest.approx(6.0, rel=1e-12)  # outer wins
    assert k_of(run(p, stop=0.2, h=h, settings={"K": 5.0})[1]) == pytest.approx(5.0, rel=1e-12)
    with pytest.raises(SSPError, match=r"parameter 'KK': no such system connector or "
                       r"component \(expected one of: K, or COMPONENT.PARAMETER\)"):
        load_ssp(p, isolate=False, settings={"KK": 1.0})


def test_a_start_time_from_the_default_experiment(tmp_path):
    p = S.write(tmp_path, S.ssd(S.system("sys", [S.component(
        "dq", "Dahlquist.fmu", [S.connector("x", "output")])]), start=0.5, stop=0.6), FMUS)
    m, r = run(p)
    assert r.time[0] == 0.5 and r.time[-1] == pytest.approx(0.6)


def test_ssp_run_writes_the_trajectory_and_the_summary(tmp_path):
    p = S.write(tmp_path / "s", chain(hint=0.2), FMUS)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "cosim", "ssp", "run", str(p), "--out",
                        str(out), "--no-progress", "--no-isolate", "--stop-time", "1"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    head = (out / "trajectory.csv").read_text().splitlines()
    assert head[0] == ("time,dq.x,ft1.Float64_continuous_output,ft2.Float64_continuous_output,"
                       "ft2.Float64_discrete_output,vdp.x0,vdp.x1")
    assert len(head) == 1 + 11
    s = json.loads((out / "summary.json").read_text())
    assert s["coupling"] == "jacobi" and s["status"] == "ok"
    import hashlib
    assert s["fmu_sha256"]["dq"] == hashlib.sha256(open(ref("Dahlquist"), "rb").read()
                                                   ).hexdigest()
    assert s["components"]["ft1"]["period_s"] == pytest.approx(0.2)


# --- refusals -----------------------------------------------------------------------------

def _bad(tmp_path, text, files=None):
    return S.write(tmp_path, text, FMUS, files)


def _one(name, conns=(), comps=None):
    comps = comps or [
        S.component("dq", "Dahlquist.fmu", [S.connector("x", "output")]),
        S.component("ft", "Feedthrough.fmu", [S.connector(FT_IN, "input"),
                                              S.connector(FT_OUT, "output"),
                                              S.connector("Boolean_input", "input",
                                                          "Boolean")])]
    return S.ssd(S.system(name, comps, conns))


BAD = [
    ("unknown component", lambda: _one("s", [S.connection("nope.x", f"ft.{FT_IN}")]),
     r"connection 'nope\.x -> ft\.Float64_continuous_input': start element 'nope' is "
     r"unknown"),
    ("unknown connector", lambda: _one("s", [S.connection("dq.y", f"ft.{FT_IN}")]),
     r"start connector 'y' is not a connector of 'dq'"),
    ("output to output", lambda: _one("s", [S.connection("dq.x", f"ft.{FT_OUT}")]),
     r"connects output 'x' to output 'Float64_continuous_output'"),
    ("type mismatch", lambda: _one("s", [S.connection("dq.x", "ft.Boolean_input")]),
     r"connects a Real to a Boolean"),
    ("twice into one input", lambda: _one("s", [S.connection("dq.x", f"ft.{FT_IN}"),
                                                S.connection("dq.x", f"ft.{FT_IN}")]),
     r"'Float64_continuous_input' is connected twice .*\(expected one connection into each"),
    ("connector the FMU lacks", lambda: _one("s", comps=[S.component(
        "dq", "Dahlquist.fmu", [S.connector("y", "output")])]),
     r"connector 'dq\.y': the FMU Dahlquist\.fmu has no variable 'y'"),
    ("connector of the wrong kind", lambda: _one("s", comps=[S.component(
        "dq", "Dahlquist.fmu", [S.connector("x", "input")])]),
     r"connector 'dq\.x': is a input connector of the FMU's output 'x'"),
    ("parameter the FMU lacks", lambda: _one("s", comps=[S.component(
        "dq", "Dahlquist.fmu", [S.connector("x", "output")], inline={"kk": 1.0})]),
     r"parameter 'dq\.kk': the FMU Dahlquist\.fmu has no such variable"),
    ("missing FMU", lambda: _one("s", comps=[S.component("dq", "Nope.fmu", [])]),
     r"component 'dq': FMU Nope\.fmu not found"),
    ("signal dictionary", lambda: _one("s").replace(
        "</ssd:Elements>", "</ssd:Elements><ssd:SignalDictionaries><ssd:SignalDictionary "
        'name="d"/></ssd:SignalDictionaries>'),
     r"SignalDictionaries of 's': signal dictionaries are not supported by this reader"),
    ("unsupported element", lambda: _one("s").replace(
        "<ssd:Elements>", '<ssd:Elements><ssd:SignalDictionaryReference name="r" '
        'dictionary="d"/>'),
     r"SignalDictionaryReference 'r': this element is not supported by this reader"),
    ("enumeration mapping", lambda: _one("s", [S.connection(
        "dq.x", f"ft.{FT_IN}", extra="<ssc:EnumerationMappingTransformation><ssc:MapEntry source=\"a\" "
        "target=\"b\"/></ssc:EnumerationMappingTransformation>")]),
     r"EnumerationMappingTransformation is not supported by this reader"),
    ("period not a multiple", lambda: S.ssd(S.system("s", [S.component(
        "dq", "Dahlquist.fmu", [S.connector("x", "output")], hint=0.0015)]), base_step=0.001),
     r"component 'dq', variable 'period': period 0\.0015 s is not a multiple of the base "
     r"step"),
    ("malformed XML", lambda: _one("s")[:-30], r"SystemStructure\.ssd: malformed XML in "
     r"SystemStructure\.ssd"),
    ("not an SSD", lambda: '<?xml version="1.0"?><fmiModelDescription/>',
     r"root element \{\}fmiModelDescription \(expected an SSP SystemStructureDescription"),
]


@pytest.mark.parametrize("what, text, match", BAD, ids=[b[0] for b in BAD])
def test_a_bad_ssd_is_refused_naming_the_element(tmp_path, what, text, match):
    p = _bad(tmp_path, text())
    with pytest.raises(SSPError, match=match):
        load_ssp(p, isolate=False)


def test_not_a_zip_and_no_ssd_are_refused(tmp_path):
    p = tmp_path / "x.ssp"
    p.write_text("hello")
    with pytest.raises(SSPError, match=r"x\.ssp', file: not a zip archive"):
        load_ssp(p)
    with zipfile.ZipFile(tmp_path / "y.ssp", "w") as zf:
        zf.writestr("other.txt", "")
    with pytest.raises(SSPError, match=r"SystemStructure\.ssd: the archive has no "
                       r"SystemStructure\.ssd"):
        load_ssp(tmp_path / "y.ssp")
    with pytest.raises(SSPError, match=r"file: no such file"):
        load_ssp(tmp_path / "none.ssd")


def test_a_missing_ssv_is_refused(tmp_path):
    comps = [S.component("dq", "Dahlquist.fmu", [S.connector("x", "output")],
                         ssv="none.ssv")]
    p = _bad(tmp_path, S.ssd(S.system("s", comps)))
    with pytest.raises(SSPError, match=r"parameter binding of 'dq' \(none\.ssv\): none\.ssv: "
                       r"no such file"):
        load_ssp(p)


def test_the_cli_refuses_in_one_line_with_status_2(tmp_path):
    p = _bad(tmp_path, BAD[2][1]())
    r = subprocess.run([sys.executable, "-m", "cosim", "ssp", "run", str(p), "--out",
                        str(tmp_path / "out"), "--no-progress"], capture_output=True,
                       text=True)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: SSP '")
    assert "connects output 'x' to output" in lines[0]


def test_an_algebraic_loop_under_feedthrough_names_its_connections(tmp_path):
    conn = [S.connector(FT_IN, "input"), S.connector(FT_OUT, "output")]
    comps = [S.component("a", "Feedthrough.fmu", conn), S.component("b", "Feedthrough.fmu", conn)]
    conns = [S.connection(f"a.{FT_OUT}", f"b.{FT_IN}"), S.connection(f"b.{FT_OUT}", f"a.{FT_IN}")]
    p = _bad(tmp_path, S.ssd(S.system("s", comps, conns)))
    m = load_ssp(p, isolate=False)
    with pytest.raises(cosim.ConfigurationError, match=r"algebraic loop through feedthrough "
                       r"components a, b: a\.Float64_continuous_output -> b\.Float64_continuous"
                       r"_input, b\.Float64_continuous_output -> a\.Float64_continuous_input "
                       r"\(expected a delay or a component without feedthrough in every loop, "
                       r"loops='fixed-point' or 'newton' \(--loops\), or the jacobi "
                       r"coupling\)"):
        m.run(0.01)
    r = load_ssp(p, isolate=False, coupling="jacobi").run(0.01)
    assert r.status == "ok"


# --- SSP out ------------------------------------------------------------------------------

def _python_system(coupling="feedthrough"):
    """The chain built in Python: Dahlquist -> gain -> ft1 (every 2 steps) -> ft2, our
    reduced plant tilted by VanDerPol through a gain and an offset."""
    from cosim.core.connection import Linear
    from cosim.models.fmu.build import build
    m = cosim.Master(h=0.01, coupling=coupling)
    m.add(cosim.fmu(ref("Dahlquist"), name="dq", settings={"k": 2.0}, isolate=False))
    m.add(cosim.fmu(ref("Feedthrough"), name="ft1", isolate=False), period=0.02)
    m.add(cosim.fmu(ref("Feedthrough"), name="ft2", isolate=False))
    m.add(cosim.fmu(ref("VanDerPol"), name="vdp", isolate=False))
    m.add(cosim.fmu(build("reduced", "2.0").path, name="plant", settings={"u0": 0.05},
                    isolate=False))
    m.connect("dq.x", f"ft1.{FT_IN}", modifiers=[Linear(3.0, 0.5)])
    m.connect(f"ft1.{FT_OUT}", f"ft2.{FT_IN}")
    m.connect("vdp.x0", "plant.beta", modifiers=[Linear(0.02), Linear(1.0, 0.001)])
    m.connect("vdp.x1", "plant.beta_dot", modifiers=[Linear(0.02)])
    return m


def _validate(archive_path):
    """The SSD against the SSP 1.0 schema (the XSDs fmpy ships), with lxml."""
    import os
    import fmpy
    from lxml import etree
    schema = etree.XMLSchema(file=os.path.join(os.path.dirname(fmpy.__file__), "ssp",
                                               "schema", "SystemStructureDescription.xsd"))
    with zipfile.ZipFile(archive_path) as zf:
        doc = etree.fromstring(zf.read("SystemStructure.ssd"))
        ssvs = [etree.fromstring(zf.read(n)) for n in zf.namelist() if n.endswith(".ssv")]
    assert schema.validate(doc), schema.error_log
    pschema = etree.XMLSchema(file=os.path.join(os.path.dirname(fmpy.__file__), "ssp",
                                                "schema", "SystemStructureParameterValues.xsd"))
    for s in ssvs:
        assert pschema.validate(s), pschema.error_log


@pytest.mark.parametrize("coupling", ["feedthrough", "jacobi"])
def test_round_trip_runs_to_the_same_bits(tmp_path, coupling):
    m = _python_system(coupling)
    a = m.run(1.0)
    path = to_ssp(m, tmp_path / "sys.ssp", stop_time=1.0)
    _validate(path)
    back = load_ssp(path, isolate=False)
    assert back.coupling.name == coupling and back.period == m.period and back.h == m.h
    b = back.run(back.default_experiment.stop)
    assert a.signals == b.signals
    for s in a.signals:
        assert np.array_equal(a[s], b[s]), s
    assert np.ptp(a["plant.u"]) > 1e-4
    # isolated (a user's FMUs, the default on load) gives the same bits too
    c = load_ssp(path).run(1.0)
    for s in a.signals:
        assert np.array_equal(a[s], c[s]), s


def test_an_export_runs_in_libcosim_as_here_under_jacobi(tmp_path):
    ok, why = S.libcosim_usable()
    if not ok:
        pytest.skip(why)
    m = _python_system("jacobi")
    path = to_ssp(m, tmp_path / "sys.ssp", stop_time=1.0)
    folder = tmp_path / "x"
    with zipfile.ZipFile(path) as zf:
        zf.extractall(folder)
    r = load_ssp(path, isolate=False).run(1.0)
    signals = ["dq.x", f"ft1.{FT_OUT}", f"ft2.{FT_OUT}", "plant.u", "plant.v", "plant.F_n"]
    theirs = S.libcosim_run(folder, signals, len(r) - 1)
    for s in signals:
        assert _close_to(r[s][1:], theirs[s]), s


def test_what_ssp_cannot_hold_is_refused_by_name(tmp_path):
    from cosim.core.connection import GaussianNoise
    m = _python_system()
    m.add(cosim.FunctionBlock("ctrl", lambda t, x: {"y": 0.0}, [], ["y"]))
    with pytest.raises(cosim.ConfigurationError, match=r"component 'ctrl'.*is a "
                       r"FunctionBlock, not an FMU: an SSP holds FMUs only"):
        to_ssp(m, tmp_path / "a.ssp")
    m = _python_system()
    m.connect("vdp.x0", "plant.alpha", delay=0.02)
    with pytest.raises(cosim.ConfigurationError, match=r"the connection vdp\.x0 -> "
                       r"plant\.alpha has a delay of 0\.02 s, which SSP cannot hold"):
        to_ssp(m, tmp_path / "b.ssp")
    m = _python_system()
    m.connect("vdp.x0", "plant.alpha", modifiers=[GaussianNoise(0.1)])
    with pytest.raises(cosim.ConfigurationError, match=r"has a GaussianNoise modifier, "
                       r"which SSP cannot hold"):
        to_ssp(m, tmp_path / "c.ssp")
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_ssp_export_of_a_scenario_names_what_has_no_fmu_twin(tmp_path):
    r = subprocess.run([sys.executable, "-m", "cosim", "ssp", "export", "rentsch-sync",
                        "--plant", "fmu:reduced", "--out", str(tmp_path / "l.ssp")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: component 'camera'")
    assert "which has no FMU twin" in lines[0] and not list(tmp_path.iterdir())


def test_ssp_2_namespaces_and_typed_connectors_are_read(tmp_path):
    text = chain().replace("/SSP1/", "/SSP2/").replace("<ssc:Real/>", "<ssc:Float64/>")
    p = S.write(tmp_path, text, FMUS)
    a = run(p)[1]
    b = run(S.write(tmp_path / "one", chain(), FMUS))[1]
    for s in b.signals:
        assert np.array_equal(a[s], b[s]), s


# --- the seeds' loop leaves as SSP --------------------------------------------------------

@pytest.fixture(scope="module")
def lqr_step_ssp(tmp_path_factory):
    from cosim.studies.export import export_scenario
    out = tmp_path_factory.mktemp("lqr") / "lqr-step.ssp"
    return export_scenario("lqr-step", out, plant="fmu:reduced")


def test_lqr_step_leaves_as_an_ssp_and_runs_here_to_the_same_trajectory(lqr_step_ssp):
    _validate(lqr_step_ssp)
    r = cosim.run_scenario("lqr-step", plant="fmu:reduced")
    m = load_ssp(lqr_step_ssp)  # its FMUs are a user's now: isolated
    assert m.coupling.name == "feedthrough" and m.period == {"reference": 10, "plant": 1,
                                                        "controller": 10, "servo": 1}
    q = m.run(m.default_experiment.stop)
    assert m.default_experiment.stop == 5.0
    for ours, theirs in (("plant.u", "u"), ("plant.v", "v")):
        assert np.abs(q[ours] - r[theirs]).max() <= 1e-9, ours
    assert np.abs(q["plant.u"][-1] - 0.1) < 1e-3  # it settled on the step's target


def test_lqr_step_as_an_ssp_runs_in_libcosim_as_jacobi_here(lqr_step_ssp, tmp_path):
    ok, why = S.libcosim_usable()
    if not ok:
        pytest.skip(why)
    folder = tmp_path / "x"
    with zipfile.ZipFile(lqr_step_ssp) as zf:
        zf.extractall(folder)
    r = load_ssp(lqr_step_ssp, isolate=False, coupling="jacobi").run(5.0)
    signals = ["plant.u", "plant.v", "servo.alpha", "servo.beta_ddot", "controller.beta_cmd",
               "reference.u_ref"]
    theirs = S.libcosim_run(folder, signals, len(r) - 1)
    for s in signals:
        assert _close_to(r[s][1:], theirs[s]), s
    feed = load_ssp(lqr_step_ssp, isolate=False).run(5.0)
    assert np.abs(feed["plant.u"] - r["plant.u"]).max() > 1e-4  # the couplings differ


# --- an SSP as a plant --------------------------------------------------------------------

KIN = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")
PLANT_OUT = ("u", "v", "u_dot", "v_dot", "F_n", "F_t")


@pytest.fixture(scope="module")
def plant_ssp(tmp_path_factory):
    """Our reduced plant FMU inside a system whose top-level connectors carry the plant's
    port names; its ball and start as top-level parameters (u0 through a gain of 1 in a
    nested system, to cross a level)."""
    from cosim.models.fmu.build import build
    folder = tmp_path_factory.mktemp("plant")
    (folder / "reduced.fmu").write_bytes(open(build("reduced", "2.0").path, "rb").read())
    params = ("ball.m", "ball.r", "ball.hollow", "u0", "v0", "plate.half_u", "plate.half_v")

    def par(n):
        return S.connector(n, "parameter", "Boolean" if n == "ball.hollow" else "Real")
    comp = S.component("fmu", "reduced.fmu", [S.connector(n, "input") for n in KIN]
                       + [S.connector(n, "output") for n in PLANT_OUT]
                       + [par(n) for n in params])
    conns = ([S.connection(n, f"fmu.{n}") for n in KIN]
             + [S.connection(f"fmu.{n}", n) for n in PLANT_OUT]
             + [S.connection(n, f"fmu.{n}", system_start=True) for n in params])
    top = S.system("plant", [comp], conns,
                   connectors=[S.connector(n, "input") for n in KIN]
                   + [S.connector(n, "output") for n in PLANT_OUT]
                   + [par(n) for n in params])
    S.write(folder, S.ssd(top, stop=5.0))
    return str(S.archive(folder, folder.parent / "my_plant.ssp"))


def test_an_ssp_plant_runs_a_scenario_as_the_fmu_plant_does(plant_ssp):
    a = cosim.run_scenario("lqr-step", plant="fmu:reduced")
    b = cosim.run_scenario("lqr-step", plant=plant_ssp)
    for s in ("u", "v", "u_dot", "beta", "F_n"):
        assert np.array_equal(a[s], b[s]), s
    p = cosim.plant(plant_ssp, {"u0": 0.05})
    assert p.inputs == KIN and p.outputs == PLANT_OUT and not p.feedthrough


def test_an_ssp_plant_takes_its_settings_by_top_level_connector(plant_ssp):
    r = cosim.run_scenario("lqr-step", plant=plant_ssp, settings={"u0": 0.07, "v0": -0.03})
    assert r["u"][0] == 0.07 and r["v"][0] == -0.03
    with pytest.raises(SSPError, match=r"parameter 'ball\.mass': no such system connector "
                       r"or component \(expected one of: alpha, .*ball\.hollow, ball\.m, "
                       r"ball\.r, .*plate\.half_u, plate\.half_v, u0, v0, or "
                       r"COMPONENT.PARAMETER\)"):
        cosim.plant(plant_ssp, {"ball.mass": 0.1})


def test_an_ssp_plant_enters_compare_models(plant_ssp, tmp_path):
    c = cosim.compare_models(["lqr-step"], ["full", plant_ssp], reference="full", jobs=1,
                             physical=False, plot=False)
    rows = c.scenarios["lqr-step"]["models"]
    fmu_row = cosim.compare_models(["lqr-step"], ["full", "fmu:reduced"], reference="full",
                                   jobs=1, physical=False, plot=False
                                   ).scenarios["lqr-step"]["models"]["fmu:reduced"]
    for key in ("status", "status_at_s", "max_dev_m", "window_s", "resolved"):
        assert rows[plant_ssp][key] == fmu_row[key], key
    assert fmu_row["max_dev_m"] > 0


def test_an_ssp_plant_by_the_command_line(plant_ssp, tmp_path):
    r = subprocess.run([sys.executable, "-m", "cosim", "run", "lqr-step", "--plant",
                        plant_ssp, "--out", str(tmp_path / "r"), "--stop-time", "1"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert f"lqr-step on {plant_ssp}" in r.stdout


def test_simulate_replays_an_input_file_into_an_ssp_plant(plant_ssp, tmp_path):
    (tmp_path / "in.csv").write_text("time,alpha,beta\n0,0,0\n1,0.01,0.02\n")
    outs = {}
    for name, plant in (("ssp", plant_ssp), ("fmu", "fmu:reduced")):
        r = subprocess.run([sys.executable, "-m", "cosim", "simulate", "--plant", plant,
                            "--input", str(tmp_path / "in.csv"), "--stop-time", "1", "--out",
                            str(tmp_path / name)], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        outs[name] = (tmp_path / name / "trajectory.csv").read_text()
    assert outs["ssp"] == outs["fmu"]


def test_compare_models_and_run_take_the_coupling():
    kw = dict(jobs=1, physical=False, plot=False)
    a = cosim.compare_models(["lqr-step"], ["full", "linear"], "full", **kw)
    b = cosim.compare_models(["lqr-step"], ["full", "linear"], "full", coupling="jacobi",
                             **kw)
    da = a.scenarios["lqr-step"]["models"]["linear"]["max_dev_m"]
    db = b.scenarios["lqr-step"]["models"]["linear"]["max_dev_m"]
    assert da != db  # every run took the other coupling, the reference's too
    r = cosim.run_scenario("lqr-step", plant="linear", coupling="jacobi")
    f = cosim.run_scenario("lqr-step", plant="full", coupling="jacobi")
    want = float(np.hypot(r["u"] - f["u"], r["v"] - f["v"]).max())
    assert db == pytest.approx(want, rel=1e-12)
    with pytest.raises(cosim.ConfigurationError, match=r"coupling 'gauss' is unknown"):
        cosim.compare_models(["lqr-step"], ["full"], coupling="gauss", **kw)


def test_a_second_run_with_an_ssp_plant_starts_afresh_and_gives_the_same_bits(plant_ssp):
    from cosim.studies.scenarios import SCENARIOS
    from cosim.studies.systems import build
    m, _ = build(SCENARIOS["lqr-step"], plant_ssp)
    a = m.run(1.0, record=["plant.u", "plant.F_n"])
    b = m.run(1.0, record=["plant.u", "plant.F_n"])
    for s in a.signals:
        assert np.array_equal(a[s], b[s]), s
    assert a["plant.F_n"][0] == b["plant.F_n"][0]  # the same initial inputs
