"""The implicit coupling (cosim.core.implicit): a loop through a component without
feedthrough stepped with state rollback until the inputs held over the step equal the
coupled outputs at its end; where the explicit coupling of the same loop diverges."""

from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.core.errors import ConfigurationError, SimulationError
from tests import ssp_files as S

pytestmark = pytest.mark.skipif(not S.REF.is_dir(), reason=f"no Reference-FMUs at {S.REF}")

SS = str(S.REF / "3" / "StateSpace.fmu")
FT = str(S.REF / "2" / "Feedthrough.fmu")
IDX = (1, 2, 3)


def _state_space(coupling, loops=None, isolate=False, kind=None):
    """StateSpace (A = B = C = D = I) stepped without feedthrough: its y at the step's
    end; the controller u = 1 - 2 y."""
    m = cosim.Master(h=0.01, coupling=coupling, loops=loops)
    m.add(cosim.fmu(SS, name="ss", isolate=isolate, feedthrough=False, kind=kind))
    m.add(cosim.FunctionBlock("k", lambda t, x: {f"u[{i}]": 1.0 - 2.0 * x[f"y[{i}]"]
                                                 for i in IDX},
                              [f"y[{i}]" for i in IDX], [f"u[{i}]" for i in IDX]))
    for i in IDX:
        m.connect(f"ss.y[{i}]", f"k.y[{i}]")
        m.connect(f"k.u[{i}]", f"ss.u[{i}]")
    return m


@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_the_implicit_step_leaves_no_residual_where_the_explicit_one_diverges(kind):
    explicit = _state_space("feedthrough", kind=kind).run(3.0)
    assert abs(explicit["ss.y[1]"][-1]) > 1e10  # u_k+1 = 1 - 2 x - 2 u_k: a gain of -2
    r = _state_space("implicit", kind=kind).run(3.0)
    for i in IDX:
        y, u = r[f"ss.y[{i}]"], r[f"k.u[{i}]"]
        # the input held from tick k is the controller's output on y at tick k + 1
        residual = np.abs(u[:-2] - (1.0 - 2.0 * y[1:-1]))
        assert residual.max() <= 1e-10, i
        rate = np.polyfit(r.time[1:], np.log(y[1:]), 1)[0]
        assert rate == pytest.approx(1.0 / 3.0, rel=5e-3)  # y = (x + 1)/3 ~ e^(t/3)
    (lp,) = r.metrics["loops"]
    assert lp["implicit"] and lp["loop"] == "loop ss, k" and lp["ticks"] == 300
    assert lp["iterations_max"] <= 3 and lp["residual_max"] <= 1e-10


def test_the_feedthrough_fmu_stepped_implicitly_holds_the_loop_root():
    """The Reference Feedthrough (y = u), stepped as a plant with rollback, closed by
    u = 1 - y/2: from the first step on its output is 2/3, by Newton and by fixed
    point (a contraction of 1/2)."""
    for loops in ("newton", "fixed-point"):
        m = cosim.Master(h=0.01, coupling="implicit", loops=loops)
        m.add(cosim.fmu(FT, name="ft", isolate=False))
        m.add(cosim.FunctionBlock("g", lambda t, x: {"y": 1.0 - 0.5 * x["u"]}, ["u"], ["y"]))
        m.connect("ft.Float64_continuous_output", "g.u")
        m.connect("g.y", "ft.Float64_continuous_input")
        r = m.run(0.2)
        y = r["ft.Float64_continuous_output"]
        assert np.max(np.abs(y[1:] - 2.0 / 3.0)) < 1e-10, loops
        assert np.max(np.abs(r["g.y"][:-1] - 2.0 / 3.0)) < 1e-10, loops


def test_fixed_point_on_a_gain_of_minus_2_does_not_converge():
    with pytest.raises(SimulationError, match=r"the implicit loop ss, k did not converge "
                       r"by fixed-point at tick 0") as e:
        _state_space("implicit", loops="fixed-point").run(1.0)
    assert e.value.exit_code == 1


def test_a_member_that_cannot_save_its_state_is_refused():
    with pytest.raises(ConfigurationError, match=r"component 'ss', variable 'save_state': "
                       r"in the implicit loop ss, k, it cannot save and restore its state "
                       r"\(expected an FMU that can get and set its state "
                       r"\(canGetAndSetFMUstate, in this process: isolate=False\)"):
        _state_space("implicit", isolate=True).run(0.1)


def test_a_loop_of_several_rates_runs_as_under_feedthrough_to_the_bit():
    """lqr-step: the controller at 10 ms, servo and plant at 1 ms; a loop whose members
    do not share a period is not iterated."""
    a = cosim.run_scenario("lqr-step", plant="fmu:reduced", stop_time=1.0)
    b = cosim.run_scenario("lqr-step", plant="fmu:reduced", stop_time=1.0,
                           coupling="implicit")
    assert all(np.array_equal(a[s], b[s]) for s in a.signals)
