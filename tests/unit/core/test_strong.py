"""The strong coupling (cosim.core.strong): Model Exchange FMUs integrated as one ODE,
their algebraic loops solved at every evaluation: two FMUs coupled through a loop match
the closed form of their monolithic system, where jacobi is first order in h off."""

from __future__ import annotations

import numpy as np
import pytest

import cosim
from cosim.core.errors import ConfigurationError
from tests import ssp_files as S

pytestmark = pytest.mark.skipif(not S.REF.is_dir(), reason=f"no Reference-FMUs at {S.REF}")

SS = str(S.REF / "3" / "StateSpace.fmu")
FT = str(S.REF / "3" / "Feedthrough.fmu")
BB = str(S.REF / "3" / "BouncingBall.fmu")


def _loop(coupling, d12=0.0, h=0.01, isolate=False):
    """StateSpace (A = -I, B = C = I, D with D[1,2] = d12) and Feedthrough (y = u), both
    Model Exchange, in a loop: ss.y[1] -> ft -> ss.u[2]; a step w = 1 into ss.u[1]. As
    one ODE: y1 = x1 + d12 y1, x1' = -x1 + 1, x2' = -x2 + y1, from x = 0."""
    D = " ".join(["0", repr(d12)] + ["0"] * 7)
    m = cosim.Master(h=h, coupling=coupling)
    m.add(cosim.fmu(SS, name="ss", kind="ModelExchange", isolate=isolate,
                    settings={"A": "-1 0 0 0 -1 0 0 0 -1", "D": D}))
    m.add(cosim.fmu(FT, name="ft", kind="ModelExchange", isolate=isolate))
    m.add(cosim.FunctionBlock("w", lambda t, x: {"w": 1.0}, [], ["w"]))
    m.connect("w.w", "ss.u[1]")
    m.connect("ss.y[1]", "ft.Float64_continuous_input")
    m.connect("ft.Float64_continuous_output", "ss.u[2]")
    return m


@pytest.mark.parametrize("d12", [0.0, 0.5], ids=["dynamic loop", "and an algebraic one"])
def test_two_model_exchange_fmus_in_a_loop_are_their_monolithic_solution(d12):
    r = _loop("strong", d12).run(2.0)
    t, g = r.time, 1.0 / (1.0 - d12)
    x1 = 1.0 - np.exp(-t)
    x2 = g * (1.0 - np.exp(-t) - t * np.exp(-t))
    assert np.max(np.abs(r["ss.y[1]"] - g * x1)) < 1e-7
    assert np.max(np.abs(r["ss.y[2]"] - x2)) < 1e-7
    assert np.max(np.abs(r["ft.Float64_continuous_output"] - g * x1)) < 1e-7
    (grp,) = r.metrics["loops"]
    assert grp["group"] == "group ss, ft" and grp["rhs_calls"] > 0
    # the same system under jacobi: first order in h away from it
    errs = []
    for h in (0.01, 0.005):
        rj = _loop("jacobi", d12, h=h).run(2.0)
        errs.append(np.max(np.abs(rj["ss.y[2]"] - g * (1.0 - np.exp(-rj.time)
                                                      - rj.time * np.exp(-rj.time)))))
    assert 1e-3 < errs[0] and errs[0] / errs[1] == pytest.approx(2.0, rel=0.1)


def _bouncing(t, h0=1.0, g=9.81, e=0.7):
    """The ball's height in closed form: free fall, bounces with restitution e."""
    out = np.empty_like(t)
    t_hit, v_up = np.sqrt(2 * h0 / g), None
    for j, tt in enumerate(t):
        start, v = 0.0, 0.0
        h, at, vv = h0, t_hit, None
        while tt > at:  # past a bounce: the flight after it
            vv = e * g * (at - start) if vv is None else e * vv
            start, h, v = at, 0.0, vv
            at = start + 2 * v / g
        out[j] = h + v * (tt - start) - g * (tt - start) ** 2 / 2
    return out


def test_events_of_a_member_are_handled_in_the_group():
    """The Reference BouncingBall (FMI 3.0, a state event at each bounce) in the group:
    its height the closed form's at every tick, two bounces in 1.5 s."""
    m = cosim.Master(h=0.01, coupling="strong")
    m.add(cosim.fmu(BB, name="bb", kind="ModelExchange", isolate=False))
    r = m.run(1.5)
    assert np.max(np.abs(r["bb.h"] - _bouncing(r.time))) < 1e-7
    bounces = [e[1] for e in r.events if e[2] == "state"]
    assert bounces == pytest.approx([np.sqrt(2 / 9.81), np.sqrt(2 / 9.81) * 2.4], abs=1e-9)


def test_an_isolated_member_is_refused_naming_what_it_lacks():
    with pytest.raises(ConfigurationError, match=r"component 'ss', variable 'ode_begin': "
                       r"cannot be integrated with the others as one ODE \(expected a "
                       r"Model Exchange FMU in this process"):
        m = _loop("strong", isolate=True)
        m.run(0.1)


def test_the_analytic_plants_join_the_group_and_agree_with_their_rk4():
    """lqr-step's plant (reduced, an ODE with its plate motion inside the tick) in the
    group, integrated by DOP853 instead of its RK4 at 1 ms: the same ball to 1e-10 m."""
    a = cosim.run_scenario("lqr-step", plant="reduced", stop_time=1.0)
    b = cosim.run_scenario("lqr-step", plant="reduced", stop_time=1.0, coupling="strong")
    assert np.max(np.hypot(a["u"] - b["u"], a["v"] - b["v"])) < 1e-10
    assert np.ptp(b["u"]) > 0.01  # the ball moved
