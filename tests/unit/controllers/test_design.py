"""Rentsch §4.2-4.5 designs: printed numbers, pole locations, timing in co-simulation."""

import argparse
import json
import math

import control
import numpy as np
import pytest

from cosim.core.component import Component
from cosim.blocks.sources import Constant
from cosim.plants.analytic import ModelPlant
from cosim.controllers import design as D
from cosim.controllers import discrete as Dd
from cosim.cli import main as cosim_main
from cosim.cli.design import add_parser
from cosim.core.errors import ConfigurationError
from cosim.core.master import Master
from cosim.models import Ball, RentschDoubleIntegrator
from cosim.core.observers import Recorder

HOLLOW = Ball(m=0.01, r=0.02, hollow=True)       # Rentsch §4.1, c = 0.6
SOLID = Dd.SOLID_BALL                             # m = 0.1 kg, r = 0.027 m, c = 5/7


# --- §4.2 and Appendix C --------------------------------------------------------------
def test_eq_C13_rise_time_T05_zeta07():
    # Rentsch prints omega_n = 5 rad/s; his Appendix D script uses 5.0276
    assert D.rise_time_natural_frequency(0.5, 0.7) == pytest.approx(5.0276, abs=5e-5)


@pytest.mark.parametrize("zeta", [0.3, 0.7, 1.0, 1.4])
def test_rise_time_definition_tangent_through_inflection(zeta):
    """Eq C.13 / C.8 / C.7: the tangent through the inflection point of the step response
    reaches 1 at t = T (checked on a simulated step response, not on the formula)."""
    T = 0.5
    wn = D.rise_time_natural_frequency(T, zeta)
    sys = control.tf([wn * wn], [1.0, 2.0 * zeta * wn, wn * wn])
    t = np.linspace(0.0, 2.0, 20001)
    y = np.squeeze(control.step_response(sys, t).outputs)
    dy = np.gradient(y, t)
    i = int(np.argmax(dy))                  # inflection point = steepest point
    T_found = t[i] + (1.0 - y[i]) / dy[i]
    assert T_found == pytest.approx(T, abs=2e-4)


# (factory, printed k1, k2, k0, bandwidth) from §4.2
PRINTED_42 = [
    ("rise-time T=0.5 zeta=0.7", lambda ax: D.rise_time_axis(HOLLOW, 0.5, 0.7, ax),
     -4.29, -1.20, -4.29, 5.1),
    ("ITAE w0=4", lambda ax: D.itae_axis(HOLLOW, 4.0, ax), -2.72, -0.96, -2.72, 4.0),
    ("Bessel w0=4", lambda ax: D.bessel_axis(HOLLOW, 4.0, ax), -2.72, -1.18, -2.72, 3.1),
    ("LQR Q=10", lambda ax: D.lqr_axis(HOLLOW, 10.0, 1.0, ax), -3.16, -1.04, -3.16, 4.3),
]


@pytest.mark.parametrize("label, make, k1, k2, k0, bw", PRINTED_42, ids=[p[0] for p in PRINTED_42])
def test_section_4_2_printed_gains_and_bandwidths(label, make, k1, k2, k0, bw):
    d = make("v")
    assert d.K[0] == pytest.approx(k1, abs=0.005)
    assert d.K[1] == pytest.approx(k2, abs=0.005)
    assert d.k0 == pytest.approx(k0, abs=0.005)
    assert d.bandwidth == pytest.approx(bw, abs=0.05)


def test_section_4_2_rise_time_poles_and_lqr_q5():
    d = D.rise_time_axis(HOLLOW, 0.5, 0.7)
    assert sorted((round(p.real, 2), round(abs(p.imag), 2)) for p in d.poles) == \
        [(-3.52, 3.59), (-3.52, 3.59)]
    assert D.lqr_axis(HOLLOW, 5.0).bandwidth == pytest.approx(3.6, abs=0.05)


def test_lqr_q10_amplitude_ratio_at_half_hertz():
    d = D.lqr_axis(HOLLOW, 10.0)
    cl = D.closed_loop(D.plate_axis_plant(HOLLOW), d.K, d.k0)
    assert D.gain_at(cl, 2 * math.pi * 0.5) == pytest.approx(0.88, abs=0.005)
    # the bandwidth is where the gain is 1/sqrt(2)
    assert D.gain_at(cl, d.bandwidth) == pytest.approx(10 ** (-3 / 20), rel=1e-6)


def test_u_axis_has_opposite_gains_and_same_poles():
    dv, du = D.itae_axis(HOLLOW, 4.0, "v"), D.itae_axis(HOLLOW, 4.0, "u")
    assert du.K == pytest.approx(tuple(-k for k in dv.K))
    assert du.k0 == pytest.approx(-dv.k0)
    assert np.allclose(sorted(du.poles, key=lambda p: p.imag),
                       sorted(dv.poles, key=lambda p: p.imag))


def test_design_refusals_are_value_errors():
    with pytest.raises(ValueError, match="rise time T=0"):
        D.rise_time_axis(HOLLOW, 0.0, 0.7)
    with pytest.raises(ValueError, match="w0=-4"):
        D.itae_axis(HOLLOW, -4.0)
    with pytest.raises(ValueError, match="left half-plane"):
        D.place_axis(HOLLOW, [1.0, -2.0])


# --- §4.3 / 4.4 ----------------------------------------------------------------------
def test_zoh_plant_is_eq_4_18():
    T, cg = 0.25, SOLID.c * 9.81
    sysd = Dd.zoh_plant(SOLID, T, "v")
    assert np.allclose(sysd.A, [[1.0, T], [0.0, 1.0]])
    assert np.allclose(np.ravel(sysd.B), [-cg * T * T / 2, -cg * T])
    assert sysd.dt == T


def test_rentsch_44_poles_prefilter_and_loop_functions():
    d = Dd.design_rentsch_44()                      # T=0.25, wn=4, zeta=0.8, -0.2, x1.5
    T = 0.25
    want_sf = np.exp(T * np.array([-3.2 + 2.4j, -3.2 - 2.4j, -0.2]))
    want_est = np.exp(T * np.array([-4.8 + 3.6j, -4.8 - 3.6j]))   # 6 rad/s, zeta 0.8
    p = d.poles()
    assert np.allclose(np.sort_complex(p["state_feedback"]), np.sort_complex(want_sf))
    assert np.allclose(np.sort_complex(p["estimator"]), np.sort_complex(want_est))
    # static gain one with the estimator (eq 4.22 with the integrator at rest)
    assert float(np.squeeze(d.closed_loop().dcgain())) == pytest.approx(1.0, abs=1e-9)
    # the compensator (y -> -u) in negative feedback has exactly the designed poles
    cl = control.feedback(d.plant(), d.compensator())
    assert np.allclose(np.sort_complex(cl.poles()), np.sort_complex(np.r_[want_sf, want_est]))
    # S + T = 1
    loop, S, Tc = d.loop_functions()
    w = np.geomspace(0.1, 12.0, 50)
    s = np.squeeze(S.frequency_response(w).complex)
    t = np.squeeze(Tc.frequency_response(w).complex)
    assert np.allclose(s + t, 1.0)
    rec = d.as_dict()
    assert rec["bandwidth_rad_s"] == pytest.approx(D.bandwidth(d.state_feedback_loop()))
    assert 0 < rec["crossover_rad_s"] < math.pi / T


def test_discrete_bandwidth_uses_e_jwT():
    # a first-order discrete low-pass with its pole at z = e^{-aT}: -3 dB not at a
    a, T = 2.0, 0.25
    zp = math.exp(-a * T)
    sys = control.tf([1 - zp], [1, -zp], T)
    bw = D.bandwidth(sys)
    z = complex(math.cos(bw * T), math.sin(bw * T))
    assert abs((1 - zp) / (z - zp)) == pytest.approx(10 ** (-3 / 20), rel=1e-8)


# --- §4.5 ----------------------------------------------------------------------------
def test_delayed_plant_is_eq_4_28():
    T, tau, cg = 0.2, 0.07, SOLID.c * 9.81
    p = Dd.delayed_zoh_plant(SOLID, T, tau, "v")
    assert np.allclose(p.A, [[1, T, -cg * tau * (T - tau / 2)], [0, 1, -cg * tau], [0, 0, 0]])
    assert np.allclose(np.ravel(p.B), [-0.5 * cg * (T - tau) ** 2, -cg * (T - tau), 1.0])


@pytest.mark.parametrize("tau", [0.2, 0.25, -0.01])
def test_delay_of_a_sample_or_more_is_refused(tau):
    with pytest.raises(ValueError, match=rf"tau={tau:g} s.*expected 0 <= tau < T = 0.2 s"):
        Dd.design_rentsch_45(T=0.2, tau=tau)


def test_rentsch_45_poles_and_compensator():
    d = Dd.design_rentsch_45()                 # T=0.2, tau=0.07, estimator -6 rad/s
    T = 0.2
    want_sf = np.exp(T * np.array([-3.2 + 2.4j, -3.2 - 2.4j, -0.2]))
    sf = np.sort_complex(d.poles()["state_feedback"])
    assert np.allclose(sf, np.sort_complex(np.r_[want_sf, 0.0]), atol=1e-9)
    assert 1 - d.l * T == pytest.approx(math.exp(-6.0 * T))
    assert d.Kd[0] + d.kP == pytest.approx(d.K_tilde[0])
    assert float(np.squeeze(d.closed_loop().dcgain())) == pytest.approx(1.0, abs=1e-9)
    # closed loop through the implemented compensator: the designed poles plus the
    # modes of its redundant states (y(k-1), u(k-2)) at z = 0
    cl = control.feedback(d.plant(), d.compensator())
    poles = cl.poles()
    for p in np.r_[want_sf, math.exp(-6.0 * T)]:
        assert np.min(np.abs(poles - p)) < 1e-6
    assert np.sum(np.abs(poles) < 1e-6) == len(poles) - 4


def test_rentsch_45_reduced_estimator_error_decays_as_eq_4_34():
    d = Dd.design_rentsch_45()
    ctl = Dd.Rentsch45Axis(d, x_hat0=(0.0, 0.3))      # velocity estimate off by 0.3 m/s
    Phid, Gd = d.Phid, d.Gammad
    x = np.array([0.05, 0.0, 0.0])                     # y, y', u(k-1)
    errs = []
    for k in range(12):
        u = ctl.sample(x[0], 0.1)
        errs.append(x[1] - ctl.velocity_estimate)
        x = Phid @ x + Gd * u
    ratios = np.array(errs[2:]) / np.array(errs[1:-1])
    assert np.allclose(ratios, math.exp(-6.0 * d.T), rtol=1e-9)


# --- co-simulation: sampling and output timing to the millisecond -------------------
class Hold(Component):
    """Puts the held commands straight on the kinematic plant inputs (rates zero)."""

    feedthrough = True
    inputs = ("alpha_cmd", "beta_cmd")
    outputs = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")

    def __init__(self):
        self.name, self.w, self._y = "hold", [0.0, 0.0], [0.0] * 6

    def set_inputs(self, values):
        self.w = list(values)

    def do_step(self, tick, n):
        self._y = [self.w[0], 0.0, 0.0, self.w[1], 0.0, 0.0]

    def get_outputs(self):
        return self._y


def _cosim(ctl, period, delay, stop, refs=(0.1, -0.05)):
    m = Master()
    m.add(Constant("ref", {"u_ref": refs[0], "v_ref": refs[1]}))
    m.add(ctl, period=period)
    m.add(Hold())
    p = m.add(ModelPlant(RentschDoubleIntegrator(SOLID)))
    for s in ("u", "v"):
        m.connect(f"plant.{s}", f"controller.{s}")
        m.connect(f"ref.{s}_ref", f"controller.{s}_ref")
    m.connect("controller.alpha_cmd", "hold.alpha_cmd", delay=delay)
    m.connect("controller.beta_cmd", "hold.beta_cmd", delay=delay)
    for s in p.inputs:
        m.connect(f"hold.{s}", f"plant.{s}")
    rec = Recorder(["plant.u", "plant.v", "hold.alpha", "hold.beta"])
    m.observe(rec)
    m.run(stop)
    return rec


@pytest.mark.parametrize("which", ["4.4", "4.5"])
def test_controller_in_cosim_is_the_designed_closed_loop(which):
    """Both axes on the continuous double integrator: the ball at every sample instant is
    the designed discrete closed loop (so the measurement is taken at t_k and the output
    reaches the plant one sample later (§4.4) or tau later (§4.5), not a tick off)."""
    if which == "4.4":
        du, dv = Dd.design_rentsch_44(axis="u"), Dd.design_rentsch_44(axis="v")
        ctl, delay = Dd.Rentsch44Controller(du, dv, "controller"), 0.0
        first_change, T = 250, 250
    else:
        du, dv = Dd.design_rentsch_45(axis="u"), Dd.design_rentsch_45(axis="v")
        ctl = Dd.Rentsch45Controller(du, dv, "controller")
        delay, first_change, T = ctl.output_delay_s, 70, 200
    assert ctl.inputs == ("u", "v", "u_ref", "v_ref")
    assert ctl.outputs == ("alpha_cmd", "beta_cmd")
    stop = 4.0
    rec = _cosim(ctl, dv.T, delay, stop)
    n = int(round(stop / dv.T))
    k = np.arange(n + 1)
    ticks = np.round(k * dv.T * 1000).astype(int)
    for col, d, r in ((0, du, 0.1), (1, dv, -0.05)):
        want = control.forced_response(d.closed_loop(), T=k * d.T, U=r * np.ones(n + 1)).outputs
        assert np.max(np.abs(rec.data[ticks, col] - want)) < 1e-9
    alpha = rec.data[:, 2]
    changes = np.nonzero(np.diff(alpha))[0] + 1
    assert changes[0] == first_change
    assert np.all((changes - first_change) % T == 0)
    # the beta command of the u axis has the opposite sign of alpha for the same sign of
    # error (u'' = +c g beta, v'' = -c g alpha); both axes settle near their references
    assert rec.data[-1, 0] == pytest.approx(0.1, abs=0.01)
    assert rec.data[-1, 1] == pytest.approx(-0.05, abs=0.005)


def test_controller_refuses_wrong_period_and_wrong_axis():
    dv = Dd.design_rentsch_44(axis="v")
    with pytest.raises(ConfigurationError, match="axis 'v' given for axis 'u'"):
        Dd.Rentsch44Controller(dv, None, "controller")
    ctl = Dd.Rentsch44Controller(None, dv, "controller")
    assert ctl.inputs == ("v", "v_ref") and ctl.outputs == ("alpha_cmd",)
    m = Master()
    m.add(Constant("ref", {"v": 0.0, "v_ref": 0.1}))
    m.add(ctl, period=0.2)
    m.connect("ref.v", "controller.v")
    m.connect("ref.v_ref", "controller.v_ref")
    with pytest.raises(ConfigurationError, match="stepped every 0.2 s"):
        m.run(1.0)


# --- the design command -----------------------------------------------------------------
def _run_cli(capsys, *argv):
    rc = cosim_main(["design", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_cli_json_lqr(capsys):
    rc, out, _ = _run_cli(capsys, "lqr", "--q", "10", "--json", "--gain-at-hz", "0.5")
    assert rc == 0
    doc = json.loads(out)
    assert doc["K"] == pytest.approx([-3.162, -1.037], abs=1e-3)
    assert doc["bandwidth_rad_s"] == pytest.approx(4.31, abs=0.01)
    assert doc["gain_at_hz"]["0.5"] == pytest.approx(0.883, abs=1e-3)
    assert doc["ball"] == {"m_kg": 0.01, "r_m": 0.02, "hollow": True, "c": pytest.approx(0.6)}


def test_cli_json_discrete_both_axes(capsys):
    rc, out, _ = _run_cli(capsys, "rentsch-4.5", "--json", "--axis", "both", "--solid")
    assert rc == 0
    doc = json.loads(out)
    assert doc["u"]["kP"] == pytest.approx(-doc["v"]["kP"])
    for key in ("K_d", "kI", "kP", "L", "bandwidth_rad_s", "closed_loop_poles_z"):
        assert key in doc["v"]


def test_cli_refuses_tau_not_below_T(capsys):
    rc, _, err = _run_cli(capsys, "rentsch-4.5", "--T", "0.2", "--tau", "0.2")
    assert rc == 2
    assert "tau=0.2 s" in err and "0 <= tau < T" in err


def test_cli_plot_writes_pngs(tmp_path, capsys):
    rc, out, _ = _run_cli(capsys, "rentsch-4.4", "--json", "--plot", str(tmp_path))
    assert rc == 0
    paths = json.loads(out)["plots"]
    assert sorted(p.rsplit("/", 1)[-1] for p in paths) == \
        ["rentsch-4.4-closed-loop.png", "rentsch-4.4-sensitivity.png"]
    for p in paths:
        with open(p, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"


def test_cli_every_option_is_explained():
    p = argparse.ArgumentParser()
    design = add_parser(p.add_subparsers())
    methods = next(a for a in design._actions if isinstance(a, argparse._SubParsersAction))
    assert set(methods.choices) == {"rise-time", "itae", "bessel", "lqr", "rentsch-4.4",
                                    "rentsch-4.5"}
    for name, sp in methods.choices.items():
        for action in sp._actions:
            assert action.help, f"{name}: option {action.option_strings} has no help"


def test_an_lqr_design_is_computed_once_per_ball_and_weights():
    """The same (ball, q, r, axis) gives the very same design, from the cache; another
    ball is designed anew."""
    from cosim.controllers.design import _lqr_axis
    from cosim.models import Ball
    ball = Ball(m=0.0123, r=0.02, hollow=True)
    a = D.lqr_axis(ball, 10.0, 1.0, axis="u")
    hits = _lqr_axis.cache_info().hits
    b = D.lqr_axis(ball, 10, 1, axis="u")
    assert b is a and _lqr_axis.cache_info().hits == hits + 1
    c = D.lqr_axis(Ball(m=0.0124, r=0.02, hollow=True), 10.0, 1.0, axis="u")
    assert c is not a and c.K != a.K
