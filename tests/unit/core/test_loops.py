"""Algebraic loops solved at every tick (cosim.core.loops): the Reference-FMU
Feedthrough closed by a function block, the FMI 3.0 StateSpace with D = I closed by a
gain of -2, both methods, in-process and isolated; what cannot converge ends the run in
one line; a loop is refused by default, naming the option."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cosim
from cosim.cli.main import main
from cosim.core.component import Component
from cosim.core.errors import ConfigurationError, SimulationError
from cosim.core.loops import strongly_connected
from tests import ssp_files as S

pytestmark = pytest.mark.skipif(not S.REF.is_dir(), reason=f"no Reference-FMUs at {S.REF}")

FT = str(S.REF / "2" / "Feedthrough.fmu")
SS = str(S.REF / "3" / "StateSpace.fmu")
FT_IN, FT_OUT = "Float64_continuous_input", "Float64_continuous_output"


def _feedthrough_loop(fn, loops, isolate=False, **kw):
    m = cosim.Master(h=0.01, loops=loops, **kw)
    m.add(cosim.fmu(FT, name="ft", isolate=isolate))
    m.add(cosim.FunctionBlock("g", fn, ["u"], ["y"]))
    m.connect(f"ft.{FT_OUT}", "g.u")
    m.connect("g.y", f"ft.{FT_IN}")
    return m


@pytest.mark.parametrize("loops", ["fixed-point", "newton"])
@pytest.mark.parametrize("fn, root", [(lambda t, x: {"y": 1.0 - 0.5 * x["u"]}, 2.0 / 3.0),
                                      (lambda t, x: {"y": math.cos(x["u"])},
                                       0.7390851332151607)], ids=["linear", "cos"])
def test_the_feedthrough_loop_is_its_root_at_every_tick(loops, fn, root):
    for isolate in (False, True):
        r = _feedthrough_loop(fn, loops, isolate).run(0.2)
        y = r[f"ft.{FT_OUT}"]
        assert np.max(np.abs(y - root)) < 1e-10, (loops, isolate)
        assert np.max(np.abs(r["g.y"] - root)) < 1e-10
        (lp,) = r.metrics["loops"]
        assert lp["loop"] == "loop ft, g" and lp["tears"] == ["g.y"] and lp["ticks"] == 21
        # from the tick before's values only the first tick iterates
        assert lp["iterations_max"] >= 1 and lp["iterations_mean"] < lp["iterations_max"]
        assert lp["residual_max"] < 1e-10


def _state_space(loops):
    """StateSpace (A = B = C = D = I, x(0) = 0) with u = 1 - 2 y element-wise: y = (x +
    1)/3, x' = x + u = (x + 1)/3, so x + 1 and y grow as e^(t/3)."""
    m = cosim.Master(h=0.01, loops=loops)
    m.add(cosim.fmu(SS, name="ss", isolate=False, feedthrough=True))
    idx = (1, 2, 3)
    m.add(cosim.FunctionBlock("k", lambda t, x: {f"u[{i}]": 1.0 - 2.0 * x[f"y[{i}]"]
                                                 for i in idx},
                              [f"y[{i}]" for i in idx], [f"u[{i}]" for i in idx]))
    for i in idx:
        m.connect(f"ss.y[{i}]", f"k.y[{i}]")
        m.connect(f"k.u[{i}]", f"ss.u[{i}]")
    return m


def test_the_state_space_loop_converges_with_newton_and_grows_as_e_to_t_over_3():
    r = _state_space("newton").run(3.0)
    (lp,) = r.metrics["loops"]
    assert lp["residual_max"] <= 1e-10 and lp["iterations_max"] == 1  # a linear loop
    for i in (1, 2, 3):
        y, u = r[f"ss.y[{i}]"], r[f"k.u[{i}]"]
        assert np.max(np.abs(u - (1.0 - 2.0 * y))) < 1e-12
        assert y[0] == pytest.approx(1.0 / 3.0, abs=1e-12)
        # the co-simulation's rate is the continuous 1/3 to O(h): with u held over the
        # 10 ms step, x + 1 grows by (e^h + 2)/3 a step, a rate of 0.3344 (the FMU's own
        # solver moves it a little further)
        rate = np.polyfit(r.time, np.log(y), 1)[0]
        assert rate == pytest.approx(1.0 / 3.0, rel=5e-3)


def test_fixed_point_on_a_gain_of_minus_2_ends_the_run_in_one_line():
    with pytest.raises(SimulationError, match=r"component 'ss', variable 'k.u\[1\], k.u\[2\], "
                       r"k.u\[3\]', t=0.000 s: the algebraic loop ss, k did not converge by "
                       r"fixed-point at tick 0: residual .* after 100 iterations \(expected "
                       r"a residual below loop_tol 1e-12 \(newton for a loop") as e:
        _state_space("fixed-point").run(1.0)
    assert e.value.exit_code == 1 and "\n" not in str(e.value)


def test_a_loop_is_refused_by_default_naming_the_options():
    with pytest.raises(ConfigurationError, match=r"algebraic loop through feedthrough "
                       r"components ft, g: .*expected .*loops='fixed-point' or 'newton'"):
        _feedthrough_loop(lambda t, x: {"y": x["u"]}, None).run(0.1)


def test_a_member_that_cannot_be_evaluated_is_refused():
    class Stepper(Component):
        feedthrough, inputs, outputs = True, ("u",), ("y",)

        def __init__(self):
            self.name, self.w, self._y = "s", [0.0], [0.0]

        def set_inputs(self, values):
            self.w = list(values)

        def do_step(self, tick, n):
            self._y = [0.5 * self.w[0]]

        def get_outputs(self):
            return self._y
    m = cosim.Master(loops="newton")
    m.add(Stepper())
    m.add(cosim.FunctionBlock("g", lambda t, x: {"y": 1.0 - x["u"]}, ["u"], ["y"]))
    m.connect("s.y", "g.u")
    m.connect("g.y", "s.u")
    with pytest.raises(ConfigurationError, match=r"component 's', variable 'evaluate': in "
                       r"the algebraic loop s, g, it cannot be evaluated without a step"):
        m.run(0.01)


def test_recorded_iterations_and_bad_options():
    m = _feedthrough_loop(lambda t, x: {"y": 1.0 - 0.5 * x["u"]}, None)
    m.coupling = cosim.Feedthrough(loops="fixed-point", record_loops=True)
    r = m.run(0.05)
    trace = r.loops["loop ft, g"]
    assert [k for k, _, _ in trace] == list(range(6)) and trace[0][1] > 30
    assert all(res < 1e-10 for _, _, res in trace)
    with pytest.raises(ConfigurationError, match=r"loops='secant'.*expected None, "
                       r"'fixed-point' or 'newton'"):
        cosim.Master(loops="secant")
    with pytest.raises(ConfigurationError, match=r"loop_tol=0.*relative tolerance"):
        cosim.Master(loops="newton", loop_tol=0)


def test_strongly_connected_parts_in_topological_order():
    edges = {"a": ["b"], "b": ["c"], "c": ["b", "d"], "d": [], "e": ["e"]}
    parts = strongly_connected(list("abcde"), edges)
    assert sorted(map(sorted, parts)) == [["a"], ["b", "c"], ["d"], ["e"]]
    pos = {n: i for i, p in enumerate(parts) for n in p}
    assert pos["a"] < pos["b"] < pos["d"]


def test_ssp_run_solves_a_loop_of_two_fmus(tmp_path, capsys):
    """ft1 -> ft2 -> (x -0.5, +1) -> ft1: y = 1 - y/2 at every tick; by --loops or by
    the SSD's own annotation; refused with status 2 without either."""
    ft = [S.connector(FT_IN, "input"), S.connector(FT_OUT, "output")]
    comps = [S.component("ft1", "Feedthrough.fmu", ft), S.component("ft2", "Feedthrough.fmu", ft)]
    conns = [S.connection(f"ft1.{FT_OUT}", f"ft2.{FT_IN}"),
             S.connection(f"ft2.{FT_OUT}", f"ft1.{FT_IN}", -0.5, 1.0)]
    text = S.ssd(S.system("sys", comps, conns), stop=0.05)
    p = S.write(tmp_path / "a", text, [FT])
    assert main(["ssp", "run", str(p), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert "loops='fixed-point' or 'newton'" in capsys.readouterr().err
    out = tmp_path / "o2"
    assert main(["ssp", "run", str(p), "--loops", "newton", "--out", str(out),
                 "--no-progress", "--no-isolate"]) == 0
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    head = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert np.max(np.abs(rows[:, head.index(f"ft1.{FT_OUT}")] - 2.0 / 3.0)) < 1e-10
    annotated = text.replace("</ssd:DefaultExperiment>", '<ssd:Annotations><ssc:Annotation '
                             'type="org.ballplate-cosim"><c:Coupling xmlns:c="urn:ballplate-'
                             'cosim:ssp:1" name="feedthrough" loops="fixed-point"/>'
                             '</ssc:Annotation></ssd:Annotations></ssd:DefaultExperiment>')
    m = cosim.load_ssp(S.write(tmp_path / "b", annotated, [FT]), isolate=False)
    assert m.loops == "fixed-point"
    r = m.run(0.05)
    assert np.max(np.abs(r[f"ft2.{FT_OUT}"] - 2.0 / 3.0)) < 1e-10


def test_a_loop_of_several_rates_is_solved_at_the_ticks_its_members_are_due():
    """The Feedthrough FMU at every tick, closed by u = 1 - y/2 + t sampled every 10 ms:
    at a sample tick the loop's root (1 + t_s)/1.5, held by the block in between (the
    FMU alone is then no loop)."""
    m = cosim.Master(h=0.001, loops="newton")
    m.add(cosim.fmu(FT, name="ft", isolate=False))
    m.add(cosim.FunctionBlock("g", lambda t, x: {"y": 1.0 - 0.5 * x["u"] + t}, ["u"], ["y"]),
          period=0.01)
    m.connect(f"ft.{FT_OUT}", "g.u")
    m.connect("g.y", f"ft.{FT_IN}")
    r = m.run(0.05)
    ticks = np.round(r.time / 0.001).astype(int)
    sample = (ticks // 10) * 0.01
    assert np.max(np.abs(r[f"ft.{FT_OUT}"] - (1.0 + sample) / 1.5)) < 1e-12
