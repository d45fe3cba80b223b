"""SSPs as the standard and its main tools write them: values on the systems' own
connectors, the enclosing system's connectors without a start element, connections
written end first, Integer to Enumeration, a mapping with two targets, component-level
names with the component's prefix, FMI 3.0 Model Exchange FMUs without states, signal
tables, schema validation first, and no traceback for any mutated file.

Each system is on the Reference-FMUs and written in OMSimulator's style (a model
``model`` around a system ``root``, FMUs under ``resources/``, element and connector
geometry, its own annotations, ``startElement=""`` for the enclosing system)."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest

from cosim.cli.main import main
from cosim.core.errors import CosimError
from cosim.ssp import SSPError, load_ssp, run_ssp
from tests import ssp_files as S

pytestmark = pytest.mark.skipif(not S.REF.is_dir(), reason=f"no Reference-FMUs at {S.REF}")

FT_IN, FT_OUT = "Float64_continuous_input", "Float64_continuous_output"
OMS_NS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
GEOMETRY = '<ssd:ElementGeometry x1="10" y1="-10" x2="30" y2="10" rotation="0"/>'


def oms_connector(name, kind, typ="Real", unit=None):
    """A connector as OMSimulator writes it: its type element, then its geometry."""
    u = f' unit="{unit}"' if unit else ""
    return (f'<ssd:Connector name="{name}" kind="{kind}"><ssc:{typ}{u}/>'
            '<ssd:ConnectorGeometry x="0" y="0.5"/></ssd:Connector>')


def oms_component(name, fmu, connectors, bindings="", typ="application/x-fmu-sharedlibrary"):
    return (f'<ssd:Component name="{name}" type="{typ}" source="resources/{fmu}">'
            f'<ssd:Connectors>{"".join(connectors)}</ssd:Connectors>{GEOMETRY}{bindings}'
            '</ssd:Component>')


def link(a, b, extra=""):
    """``a`` -> ``b``: "element.connector", or ".connector" for the enclosing system
    (written ``startElement=""`` as OMSimulator does)."""
    (ae, ac), (be, bc) = a.split(".", 1), b.split(".", 1)
    return (f'<ssd:Connection startElement="{ae}" startConnector="{ac}" endElement="{be}" '
            f'endConnector="{bc}">{extra}</ssd:Connection>')


def inline(values: dict, ssm: str = "") -> str:
    return (f'<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
            f'{S.params(values)}</ssd:ParameterValues>{ssm}</ssd:ParameterBinding>'
            '</ssd:ParameterBindings>')


def oms_system(name, elements, connections=(), connectors=(), bindings=""):
    c = f'<ssd:Connectors>{"".join(connectors)}</ssd:Connectors>' if connectors else ""
    conns = (f'<ssd:Connections>{"".join(connections)}</ssd:Connections>'
             if connections else "")
    return (f'<ssd:System name="{name}">{c}{bindings}<ssd:Elements>{"".join(elements)}'
            f'</ssd:Elements>{conns}<ssd:Annotations><ssc:Annotation type="org.openmodelica">'
            f'<oms:Annotations xmlns:oms="{OMS_NS}"><oms:SimulationInformation>'
            '<oms:FixedStepMaster description="oms-ma" stepSize="0.001000" '
            'absoluteTolerance="0.000100" relativeTolerance="0.000100"/>'
            '</oms:SimulationInformation></oms:Annotations></ssc:Annotation>'
            '</ssd:Annotations></ssd:System>')


def oms_ssd(top, stop=0.01):
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription '
            f'{S.NS} name="model" version="1.0">{top}<ssd:DefaultExperiment startTime="0" '
            f'stopTime="{stop}"><ssd:Annotations><ssc:Annotation type="org.openmodelica">'
            f'<oms:Annotations xmlns:oms="{OMS_NS}"><oms:SimulationInformation '
            'resultFile="model_res.mat" loggingInterval="0.000000" bufferSize="10" '
            'signalFilter="resources/signalFilter.xml"/></oms:Annotations></ssc:Annotation>'
            '</ssd:Annotations></ssd:DefaultExperiment></ssd:SystemStructureDescription>')


def write(tmp_path, text, fmus=("Feedthrough",), files=None, version="2"):
    res = tmp_path / "resources"
    res.mkdir(parents=True, exist_ok=True)
    for f in fmus:
        src = S.REF / version / f"{f}.fmu" if "/" not in f else S.REF / f
        shutil.copy(src, res / f"{f.rsplit('/', 1)[-1]}.fmu")
    for name, body in (files or {}).items():
        (tmp_path / name).write_text(body)
    (tmp_path / "SystemStructure.ssd").write_text(text)
    return tmp_path / "SystemStructure.ssd"


def ft(name="ft", extra=(), bindings=""):
    return oms_component(name, "Feedthrough.fmu", [oms_connector(FT_IN, "input"),
                                                   oms_connector(FT_OUT, "output"),
                                                   *extra], bindings)


def run(path, **kw):
    m = load_ssp(path, isolate=False, **kw)
    return m, m.run(m.default_experiment.stop)


# --- 1. values on system connectors --------------------------------------------------------

@pytest.mark.parametrize("start", ["absent", "empty"])
def test_a_value_bound_to_a_top_level_input_reaches_the_fmu(tmp_path, start):
    conn = (f'<ssd:Connection startConnector="input1" endElement="ft" endConnector="{FT_IN}"/>'
            if start == "absent" else link(".input1", f"ft.{FT_IN}"))
    top = oms_system("root", [ft()], [conn], [oms_connector("input1", "input")],
                     bindings=inline({"input1": 300.0}))
    p = write(tmp_path, oms_ssd(top))
    _, r = run(p)
    assert np.all(r[f"ft.{FT_OUT}"] == 300.0)
    for key in ("input1", "root.input1"):  # --set by its bare name and by its path
        _, r = run(p, settings={key: 7.5})
        assert np.all(r[f"ft.{FT_OUT}"] == 7.5), key


def test_values_reach_through_nested_systems_from_ssv_and_ssm(tmp_path):
    """A value bound on a nested system's input (an .ssv through an .ssm that scales
    by 2) reaches the FMU inside through a transformation (x 3); the outer system's
    binding of ``sub.in`` overrides it (outer over inner); --set names it by path."""
    inner = oms_system("sub", [ft()], [link(".in", f"ft.{FT_IN}",
                                            '<ssc:LinearTransformation factor="3" offset="0"/>'),
                                       link(f"ft.{FT_OUT}", ".out")],
                       [oms_connector("in", "input"), oms_connector("out", "output")],
                       bindings='<ssd:ParameterBindings><ssd:ParameterBinding '
                       'source="resources/sub.ssv"><ssd:ParameterMapping '
                       'source="resources/sub.ssm"/></ssd:ParameterBinding>'
                       '</ssd:ParameterBindings>')
    files = {"resources/sub.ssv": S.ssv_file({"x": 1.5}),
             "resources/sub.ssm": S.ssm_file([("x", "in", 2.0)])}
    top = oms_system("root", [inner], [link("sub.out", ".y")], [oms_connector("y", "output")])
    p = write(tmp_path, oms_ssd(top), files=files)
    m, r = run(p)
    assert np.all(r[f"sub/ft.{FT_OUT}"] == 9.0)  # 1.5 * 2 * 3
    out = run_ssp(p, tmp_path / "out", isolate=False)
    assert np.all(out.data["root.y"] == 9.0) and np.all(out.data["sub.out"] == 9.0)
    assert "root.y" in (tmp_path / "out" / "trajectory.csv").read_text().splitlines()[0]
    _, r = run(p, settings={"sub.in": 4.0})
    assert np.all(r[f"sub/ft.{FT_OUT}"] == 12.0)
    outer = top.replace("<ssd:Elements>", inline({"sub.in": 5.0}) + "<ssd:Elements>", 1)
    _, r = run(write(tmp_path, oms_ssd(outer), files=files))
    assert np.all(r[f"sub/ft.{FT_OUT}"] == 15.0)


# --- 2. directions, types, names --------------------------------------------------------

def test_a_connection_written_end_first_is_taken_the_way_its_kinds_allow(tmp_path):
    back = (f'<ssd:Connection startElement="" startConnector="y" endElement="ft" '
            f'endConnector="{FT_OUT}"/>')
    top = oms_system("root", [ft()], [link(".u", f"ft.{FT_IN}"), back],
                     [oms_connector("u", "input"), oms_connector("y", "output")],
                     bindings=inline({"u": 2.0}))
    out = run_ssp(write(tmp_path, oms_ssd(top)), isolate=False)
    assert np.all(out.data["root.y"] == 2.0)
    scaled = back.replace("/>", '><ssc:LinearTransformation factor="2" offset="0"/>'
                          "</ssd:Connection>")
    with pytest.raises(SSPError, match=r"connection 'y -> ft.Float64_continuous_output': "
                       r"connects output 'y' to output .*in either order where no "
                       r"transformation says which"):
        load_ssp(write(tmp_path, oms_ssd(top.replace(back, scaled))), isolate=False)


def test_an_integer_feeds_an_enumeration_and_back(tmp_path):
    """Integer a -> Enumeration b -> Integer c (SSP: an Enumeration connects as an
    Integer); the Reference Feedthrough's enumeration has the items 1 and 2."""
    enum = '<ssc:Enumeration name="Option"/>'
    extra = [oms_connector("Int32_input", "input", "Integer"),
             oms_connector("Int32_output", "output", "Integer"),
             oms_connector("Enumeration_input", "input", "Enumeration").replace(
                 "<ssc:Enumeration/>", enum),
             oms_connector("Enumeration_output", "output", "Enumeration").replace(
                 "<ssc:Enumeration/>", enum)]
    top = oms_system("root", [ft("a", extra, inline({"Int32_input": 2})), ft("b", extra),
                              ft("c", extra)],
                     [link("a.Int32_output", "b.Enumeration_input"),
                      link("b.Enumeration_output", "c.Int32_input")])
    enums = ('<ssd:Enumerations><ssc:Enumeration name="Option"><ssc:Item name="Option1" '
             'value="1"/><ssc:Item name="Option2" value="2"/></ssc:Enumeration>'
             '</ssd:Enumerations>')
    text = oms_ssd(top).replace("<ssd:DefaultExperiment", enums + "<ssd:DefaultExperiment")
    _, r = run(write(tmp_path, text))
    assert np.all(r["b.Enumeration_output"] == 2.0) and np.all(r["c.Int32_output"] == 2.0)


def test_a_mapping_source_with_two_targets_sets_both(tmp_path):
    """x -> dq1.k and x -> dq2.k (x 2): Dahlquist's first Euler step x1 = 1 - k h."""
    dq = [oms_connector("x", "output"), oms_connector("k", "parameter")]
    ssm = ('<ssd:ParameterMapping><ssm:ParameterMapping version="1.0">'
           '<ssm:MappingEntry source="x" target="dq1.k"/>'
           '<ssm:MappingEntry source="x" target="dq2.k"><ssc:LinearTransformation '
           'factor="2" offset="0"/></ssm:MappingEntry></ssm:ParameterMapping>'
           '</ssd:ParameterMapping>')
    top = oms_system("root", [oms_component("dq1", "Dahlquist.fmu", dq),
                              oms_component("dq2", "Dahlquist.fmu", dq)],
                     bindings=inline({"x": 3.0}, ssm))
    _, r = run(write(tmp_path, oms_ssd(top, stop=0.2), fmus=("Dahlquist",)), h=0.1)
    assert (1.0 - r["dq1.x"][1]) / 0.1 == pytest.approx(3.0, rel=1e-12)
    assert (1.0 - r["dq2.x"][1]) / 0.1 == pytest.approx(6.0, rel=1e-12)


def test_component_level_names_may_repeat_the_component_prefix(tmp_path):
    dq = [oms_connector("x", "output"), oms_connector("k", "parameter")]
    binding = ('<ssd:ParameterBindings><ssd:ParameterBinding source="resources/dq.ssv"/>'
               '</ssd:ParameterBindings>')
    top = oms_system("root", [oms_component("dq", "Dahlquist.fmu", dq, binding)])
    p = write(tmp_path, oms_ssd(top, stop=0.2), fmus=("Dahlquist",),
              files={"resources/dq.ssv": S.ssv_file({"dq.k": 4.0})})
    _, r = run(p, h=0.1)
    assert (1.0 - r["dq.x"][1]) / 0.1 == pytest.approx(4.0, rel=1e-12)


# --- 4. FMI 3.0 Model Exchange without continuous states -------------------------------

@pytest.mark.parametrize("name, stop", [("Stair", 5.0), ("Feedthrough", 1.0),
                                        ("Resource", 1.0)])
def test_fmi3_model_exchange_fmus_without_states_run_as_fmpy_runs_them(name, stop):
    """Reference-FMUs v0.0.37 (which refuse a zero-size state call): every tick's
    outputs equal fmpy's (after its events; the stop time's own event fmpy leaves)."""
    import fmpy

    import cosim
    path = str(S.REF / "3-v0.0.37" / f"{name}.fmu")
    for isolate in (False, True):
        m = cosim.Master(h=0.01)
        c = m.add(cosim.fmu(path, name="f", kind="ModelExchange", isolate=isolate))
        r = m.run(stop)
        ref = fmpy.simulate_fmu(path, fmi_type="ModelExchange", stop_time=stop,
                                output_interval=0.01)
        ticks = np.round(ref["time"] / 0.01).astype(int)
        for o in (o for o in c.outputs if o in ref.dtype.names):
            last = dict(zip(ticks, ref[o]))  # an event's time: the value after it
            ours = r[f"f.{o}"][:-1]
            assert np.array_equal(ours, [last[k] for k in range(len(ours))]), (o, isolate)
    if name == "Stair":
        assert [e[1] for e in r.events][:3] == [1.0, 2.0, 3.0]


# --- 5. signal tables ------------------------------------------------------------------------

TABLE = "time,y,n\n0,0,1\n1,10,2\n2,10,5\n2,-4,7\n3,-4,7\n"


def _table_system(tmp_path, table=TABLE):
    tab = oms_component("tab", "table.csv", [oms_connector("y", "output"),
                                             oms_connector("n", "output", "Integer")],
                        typ="text/csv")
    extra = [oms_connector("Int32_input", "input", "Integer"),
             oms_connector("Int32_output", "output", "Integer")]
    top = oms_system("root", [tab, ft(extra=extra)], [link("tab.y", f"ft.{FT_IN}"),
                                                      link("tab.n", "ft.Int32_input")])
    p = write(tmp_path, oms_ssd(top, stop=4.0))
    (tmp_path / "resources" / "table.csv").write_text(table)
    return p


def test_a_signal_table_interpolates_reals_and_holds_integers(tmp_path):
    _, r = run(_table_system(tmp_path), h=0.25)
    t = r.time
    want_y = np.where(t < 1, 10 * t, np.where(t < 2, 10.0, -4.0))
    want_n = np.where(t < 1, 1, np.where(t < 2, 2, 7))
    assert np.allclose(r["tab.y"], want_y, rtol=0, atol=1e-14)
    assert np.array_equal(r["tab.n"], want_n)
    assert np.allclose(r[f"ft.{FT_OUT}"], want_y, rtol=0, atol=1e-14)  # through the FMU
    assert np.array_equal(r["ft.Int32_output"], want_n)


@pytest.mark.parametrize("table, match", [
    ("time,y\n0,1\n", r"table.csv line 1: no column 'n'"),
    ("time,y,n\n0,1,x\n", r"table.csv line 2, column 'n': 'x' is not a number"),
    ("time,y,n\n0,1,1\n2,1,1\n1,1,1\n", r"table.csv line 4, column 'time': time 1.0 after "
     r"2.0"),
    ("time,y,n\n0,nan,1\n", r"table.csv line 2, column 'y': 'nan' is not a finite number"),
    ("time,y,n\n", r"table.csv line 2: no data rows"),
])
def test_a_bad_table_is_refused_in_one_line(tmp_path, table, match):
    with pytest.raises(SSPError, match=r"component 'tab': " + match):
        load_ssp(_table_system(tmp_path, table), isolate=False)


# --- 6. the standard's schemas first ---------------------------------------------------------

def _bad_files(tmp_path):
    good = oms_system("root", [ft()], [link(".u", f"ft.{FT_IN}")], [oms_connector("u", "input")])
    return {
        "connector type=": (oms_ssd(good.replace('kind="input"><ssc:Real/>',
                                                 'kind="input" type="Real"><ssc:Real/>', 1)),
                            {}, r"SystemStructure.ssd line 2: schema: Element 'ssd:Connector', "
                            r"attribute 'type': The attribute 'type' is not allowed"),
        "ssv type=real": (oms_ssd(good.replace("<ssd:Elements>", '<ssd:ParameterBindings>'
                                               '<ssd:ParameterBinding source="p.ssv"/>'
                                               '</ssd:ParameterBindings><ssd:Elements>')),
                          {"p.ssv": S.ssv_file({"u": 1.0}).replace(
                              '<ssv:Parameter name="u">', '<ssv:Parameter name="u" type="real">')},
                          r"p.ssv line 2: schema: Element 'ssv:Parameter', attribute 'type'"),
        "ssm destination=": (oms_ssd(good.replace("<ssd:Elements>", '<ssd:ParameterBindings>'
                                                  '<ssd:ParameterBinding source="p.ssv">'
                                                  '<ssd:ParameterMapping source="m.ssm"/>'
                                                  '</ssd:ParameterBinding>'
                                                  '</ssd:ParameterBindings><ssd:Elements>')),
                             {"p.ssv": S.ssv_file({"x": 1.0}),
                              "m.ssm": S.ssm_file([("x", "u", None)]).replace("target=",
                                                                              "destination=")},
                             r"m.ssm line 2: schema: Element 'ssm:MappingEntry', attribute "
                             r"'destination': The attribute 'destination' is not allowed"),
    }


@pytest.mark.parametrize("what", ["connector type=", "ssv type=real", "ssm destination="])
def test_files_that_break_the_schemas_are_refused_with_status_2(tmp_path, capsys, what):
    text, files, match = _bad_files(tmp_path)[what]
    p = write(tmp_path, text, files=files)
    with pytest.raises(SSPError, match=match):
        load_ssp(p, isolate=False)
    assert main(["ssp", "run", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "schema:" in err


@pytest.mark.parametrize("ssp", ["SSP1", "SSP2"])
def test_no_mutated_ssp_file_gives_a_traceback(tmp_path, ssp):
    """Attributes dropped, renamed or given junk, elements dropped or duplicated, in the
    SSD, an .ssv and an .ssm: every outcome is a run or one refusal (a CosimError); in
    the SSP 2.0 namespaces (no schema to check them first) as in SSP 1.0."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st
    from lxml import etree
    dq = [oms_connector("x", "output"), oms_connector("k", "parameter")]
    binding = ('<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv">'
               '<ssd:ParameterMapping source="resources/m.ssm"/></ssd:ParameterBinding>'
               '</ssd:ParameterBindings>')
    top = oms_system("root", [oms_component("dq", "Dahlquist.fmu", dq, binding), ft()],
                     [link("dq.x", f"ft.{FT_IN}",
                           '<ssc:LinearTransformation factor="2" offset="1"/>'),
                      link(f"ft.{FT_OUT}", ".y")], [oms_connector("y", "output", unit="m")])
    originals = {"SystemStructure.ssd": oms_ssd(top, stop=0.003),
                 "resources/p.ssv": S.ssv_file({"q": 2.0}),
                 "resources/m.ssm": S.ssm_file([("q", "k", 1.5)])}
    originals = {n: t.replace("ssp-standard.org/SSP1/", f"ssp-standard.org/{ssp}/")
                 for n, t in originals.items()}
    write(tmp_path, originals["SystemStructure.ssd"], fmus=("Dahlquist", "Feedthrough"))
    trees = {n: etree.fromstring(t.split("\n", 1)[1].encode()) for n, t in originals.items()}
    counts = {n: len(list(t.iter())) for n, t in trees.items()}
    junk = st.sampled_from(["", "x", "-1", "1e999", "nan", "true", "input", "output",
                            "dq", "ft.x", "../../etc", "\u00e9", "0.0015"])

    @settings(max_examples=int(os.environ.get('COSIM_FUZZ_EXAMPLES', 60)), deadline=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(st.sampled_from(sorted(originals)), st.integers(0, 200),
           st.sampled_from(["drop-attr", "junk-attr", "drop-el", "dup-el", "rename-attr"]),
           junk)
    def mutate(name, at, how, value):
        tree = etree.fromstring(etree.tostring(trees[name]))
        el = list(tree.iter())[at % counts[name]]
        keys = list(el.attrib)
        if how == "drop-attr" and keys:
            del el.attrib[keys[at % len(keys)]]
        elif how == "junk-attr" and keys:
            el.set(keys[at % len(keys)], value)
        elif how == "rename-attr" and keys:
            k = keys[at % len(keys)]
            el.set(k + "x", el.attrib.pop(k))
        elif how == "drop-el" and el.getparent() is not None:
            el.getparent().remove(el)
        elif how == "dup-el" and el.getparent() is not None:
            el.addnext(etree.fromstring(etree.tostring(el)))
        for n, t in originals.items():
            (tmp_path / n).write_text(t)
        (tmp_path / name).write_bytes(etree.tostring(tree, xml_declaration=True,
                                                     encoding="UTF-8"))
        try:
            m = load_ssp(tmp_path / "SystemStructure.ssd", isolate=False)
            m.run(0.003)
        except CosimError as exc:
            assert "\n" not in str(exc)
    mutate()
