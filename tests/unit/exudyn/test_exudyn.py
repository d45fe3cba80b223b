"""Checks of the Exudyn multibody plant (models/exudyn/).

The multibody model is checked against physics it must obey (rolling without slip, no
lift-off, Rentsch eq 3.35 for the spin, Newton's law for the contact forces, energy of
the free coupled system) and against the analytic models run by the same master with the
same inputs: Rentsch's full model (kinematic plate) and Ker's coupled model (force-driven
plate). The whole file runs in about half a minute on two cores.
"""

from __future__ import annotations

import functools
import math
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("exudyn")

from cosim.core.component import Component  # noqa: E402
from cosim.plants.analytic import ModelPlant  # noqa: E402
from cosim.blocks.sources import Signal  # noqa: E402
from cosim.core.errors import ConfigurationError, SimulationError  # noqa: E402
from cosim.models.plate import BallOffPlate  # noqa: E402
from cosim.core.master import Master  # noqa: E402
from cosim.models import Ball, KerCoupled, RentschFull  # noqa: E402
from cosim.models.ball import G  # noqa: E402
from cosim.models.exudyn import make_exudyn_ker_plant, make_exudyn_plant  # noqa: E402
from cosim.models.exudyn.kinematics import omega_local, rot_xyz  # noqa: E402
from cosim.models.ker import KerParams  # noqa: E402
from cosim.core.observers import Recorder  # noqa: E402

H = 1e-3
BALL = Ball(m=0.01, r=0.02, hollow=True)      # the analytic models' default ball


def sines(A_alpha=0.05, A_beta=0.05, f_alpha=0.5, f_beta=0.65):
    """Smooth two-axis plate motion with its exact derivatives."""
    wa, wb = 2 * math.pi * f_alpha, 2 * math.pi * f_beta
    return {"alpha": lambda t: A_alpha * math.sin(wa * t),
            "alpha_dot": lambda t: A_alpha * wa * math.cos(wa * t),
            "alpha_ddot": lambda t: -A_alpha * wa * wa * math.sin(wa * t),
            "beta": lambda t: A_beta * math.sin(wb * t),
            "beta_dot": lambda t: A_beta * wb * math.cos(wb * t),
            "beta_ddot": lambda t: -A_beta * wb * wb * math.sin(wb * t)}


def drift_free_ic(ball, A=0.05, f_alpha=0.5, f_beta=0.65, u0=0.02, v0=-0.03):
    """Initial rates that cancel the mean velocity a sine tilt would give the ball
    (u'' ~ c g beta, v'' ~ -c g alpha), so it stays near the middle for 10 s."""
    c = ball.c
    return {"u0": u0, "v0": v0, "u_dot0": -c * G * A / (2 * math.pi * f_beta),
            "v_dot0": c * G * A / (2 * math.pi * f_alpha)}


class Diagnostics:
    """Observer: the plant's contact checks at every tick."""

    def __init__(self, plant):
        self.plant = plant
        self.rows = []

    def start(self, master, n_end):
        pass

    def observe(self, tick):
        d = self.plant.diagnostics()
        self.rows.append((d["slip"], d["normal_velocity"], d["gap"]))

    def finish(self, tick):
        self.data = np.array(self.rows)


def kinematic_pair(fns, T, ic, ball=BALL, d=0.0, params=None):
    """Exudyn plant and ModelPlant(RentschFull) on the same inputs in one master."""
    m = Master(h=H)
    m.add(Signal("src", fns))
    p = {"ball.m": ball.m, "ball.r": ball.r, "ball.hollow": ball.hollow, "d": d, **ic,
         **(params or {})}
    exu = m.add(make_exudyn_plant(p, name="exu"))
    ref = m.add(ModelPlant(RentschFull(ball=ball, d=d), name="ref", initial=ic))
    for n in exu.inputs:
        m.connect(f"src.{n}", f"exu.{n}")
        m.connect(f"src.{n}", f"ref.{n}")
    rec = Recorder([f"exu.{o}" for o in exu.outputs] + [f"ref.{o}" for o in ref.outputs])
    diag = Diagnostics(exu)
    m.observe(rec)
    m.observe(diag)
    m.run(T)
    return rec.as_dict(), diag.data, exu


# --- set-up and refusals -------------------------------------------------------------------
def test_import_does_not_need_exudyn():
    code = ("import sys, cosim.models, cosim.models.exudyn; "
            "sys.exit(1 if 'exudyn' in sys.modules else 0)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


@pytest.mark.parametrize("factory,key", [(make_exudyn_plant, "theta_x0"),
                                         (make_exudyn_plant, "ball.mass"),
                                         (make_exudyn_ker_plant, "d")])
def test_unknown_parameter_is_refused(factory, key):
    with pytest.raises(ConfigurationError, match=f"unknown setting '{key}'"):
        factory({key: 1.0})


@pytest.mark.parametrize("params,match", [({"ball.r": "-1"}, "positive mass and radius"),
                                          ({"ball.m": "heavy"}, "is not a number"),
                                          ({"ball.hollow": "maybe"}, "true or false"),
                                          ({"solver.substeps": 1.5}, "positive integer"),
                                          ({"plate.half_u": 0}, "positive half-size")])
def test_bad_values_are_refused(params, match):
    with pytest.raises(ConfigurationError, match=match):
        make_exudyn_plant(params)


def test_settings_from_strings_and_ports():
    p = make_exudyn_plant({"ball.m": "0.02", "ball.r": "0.015", "ball.hollow": "false",
                           "u0": "0.01", "plate.half_u": "inf"})
    assert p.spec.ball.J == pytest.approx(0.4 * 0.02 * 0.015 ** 2)
    assert p.inputs == RentschFull.inputs
    assert p.outputs[:7] == RentschFull.outputs[:7]
    k = make_exudyn_ker_plant({})
    assert k.inputs == KerCoupled.inputs and k.outputs[:8] == KerCoupled.outputs[:8]
    assert k.spec.half_sizes == (KerParams().half_x, KerParams().half_y)
    assert not p.feedthrough and not k.feedthrough


def test_plate_frames_are_exudyns():
    """rot_xyz and omega_local agree with Exudyn's own Rxyz node (Rx Ry Rz, local rate)."""
    import exudyn as exu
    from exudyn import itemInterface as ii
    mbs = exu.SystemContainer().AddSystem()
    q, qd = [0.3, -0.2, 0.1], [1.0, 2.0, -3.0]
    n = mbs.AddNode(ii.NodeRigidBodyRxyz(referenceCoordinates=[0.0] * 6,
                                         initialCoordinates=[0, 0, 0, *q],
                                         initialVelocities=[0, 0, 0, *qd]))
    mbs.AddObject(ii.ObjectRigidBody(nodeNumber=n, mass=1.0, inertia=[1, 1, 1, 0, 0, 0]))
    mbs.Assemble()
    A = mbs.GetNodeOutput(n, exu.OutputVariableType.RotationMatrix).reshape(3, 3)
    W = mbs.GetNodeOutput(n, exu.OutputVariableType.AngularVelocityLocal)
    assert np.allclose(A, np.array(rot_xyz(*q)), atol=1e-15)
    assert np.allclose(W, omega_local(*q, *qd), atol=1e-14)


# --- kinematic plate ------------------------------------------------------------------------
def test_fixed_tilt_is_exact_and_forces_obey_newton():
    """A fixed tilt: u'' = c g cos(a) sin(b), v'' = -c g sin(a) (Rentsch eq 3.50 with
    Omega = 0); the contact force is m g's normal part plus the rolling friction."""
    a, b, T = 0.02, 0.03, 1.0
    fns = {"alpha": lambda t: a, "beta": lambda t: b}
    fns.update({k: (lambda t: 0.0) for k in ("alpha_dot", "alpha_ddot", "beta_dot", "beta_ddot")})
    D, diag, plant = kinematic_pair(fns, T, {}, ball=BALL)
    c, m = BALL.c, BALL.m
    t = D["time"]
    assert np.abs(D["exu.u"] - 0.5 * c * G * math.cos(a) * math.sin(b) * t * t).max() < 1e-12
    assert np.abs(D["exu.v"] + 0.5 * c * G * math.sin(a) * t * t).max() < 1e-12
    assert np.abs(D["exu.omega_w"]).max() < 1e-12
    # contact force on the ball in plate coordinates: m (u'', v'', 0) = m g_p + F
    g_p = G * np.array([math.cos(a) * math.sin(b), -math.sin(a), -math.cos(a) * math.cos(b)])
    F = np.array([D["exu.F_u"][-1], D["exu.F_v"][-1], D["exu.F_n"][-1]])
    acc = np.array([c * G * math.cos(a) * math.sin(b), -c * G * math.sin(a), 0.0])
    assert np.allclose(F, m * (acc - g_p), rtol=1e-9, atol=1e-15)
    # and from the multibody state itself: m a_c = m g + A F
    A = np.array(rot_xyz(a, b))
    assert np.allclose(m * np.array(plant.ball_acceleration()),
                       m * np.array([0, 0, -G]) + A @ F, atol=1e-12)


@pytest.fixture(scope="module")
def two_axis_run():
    ic = drift_free_ic(BALL)
    D, diag, plant = kinematic_pair(sines(), 10.0, ic)
    return D, diag, plant, ic


def test_two_axis_agrees_with_rentsch_full(two_axis_run):
    """Smooth two-axis excitation, 10 s at 1 ms: ball position within 2e-6 m of the
    analytic full model run by the same master (measured 1.4e-6 m; 3.6e-7 m with two
    substeps: generalized-alpha's O(h^2)). The sampled inputs do not continue each
    other's polynomial, so the plate jumps at every tick; both plants carry the ball's
    state relative to the plate over the jump."""
    D, _, plant, _ = two_axis_run
    err = np.hypot(D["exu.u"] - D["ref.u"], D["exu.v"] - D["ref.v"])
    assert plant.jumps == 9999
    assert err.max() <= 2e-6
    assert np.abs(D["ref.u"]).max() > 0.03 and np.abs(D["ref.v"]).max() > 0.03  # it moved
    # u_dot, v_dot are the rates of the plate coordinates (not A^T v_ball): 1.1e-5 m/s
    assert np.hypot(D["exu.u_dot"] - D["ref.u_dot"], D["exu.v_dot"] - D["ref.v_dot"]).max() < 1e-4
    for w in ("omega_u", "omega_v", "omega_w"):
        assert np.abs(D["exu." + w] - D["ref." + w]).max() < 1e-3
    alpha = sines()["alpha"]
    assert np.abs(D["exu.alpha"] - [alpha(t) for t in D["time"]]).max() < 1e-8  # plate on track


class JoinedSines(Component):
    """The sines of :func:`sines` as a servo would deliver them: per tick the mean
    acceleration of the exact rate, angle and rate integrated exactly with it, so each
    tick starts where the last tick's polynomial ended (no plate jumps)."""

    feedthrough = True
    outputs = RentschFull.inputs

    def __init__(self, name="src"):
        self.name, self.f = name, sines()
        self._y = [0.0] * 6

    def setup(self, h):
        self.h = h
        f = self.f
        self.state = [f["alpha"](0.0), f["alpha_dot"](0.0), f["beta"](0.0), f["beta_dot"](0.0)]

    def set_inputs(self, values):
        pass

    def do_step(self, tick, n):
        h, t, f = self.h, tick * self.h, self.f
        a, ad, b, bd = self.state
        add = (f["alpha_dot"](t + h) - f["alpha_dot"](t)) / h
        bdd = (f["beta_dot"](t + h) - f["beta_dot"](t)) / h
        self._y = [a, ad, add, b, bd, bdd]
        self.state = [a + ad * h + 0.5 * add * h * h, ad + add * h,
                      b + bd * h + 0.5 * bdd * h * h, bd + bdd * h]

    def get_outputs(self):
        return self._y


def _exact_two_axis(ic, t):
    """Rentsch's full model integrated with the continuous sines (DOP853)."""
    from scipy.integrate import solve_ivp
    model = RentschFull(ball=BALL)
    f = list(sines().values())
    x0 = model.initial_state(ic, [g(0.0) for g in f])
    sol = solve_ivp(lambda tt, x: model.rhs(x, [g(tt) for g in f]), (0.0, t[-1]), x0,
                    method="DOP853", rtol=1e-11, atol=1e-13, t_eval=t)
    return sol.y[0], sol.y[1]


def test_two_axis_agrees_with_exact_integration(two_axis_run):
    """Against Rentsch's full model integrated with the continuous inputs: with the
    sampled inputs both plants carry the O(h) error of restarting the plate's polynomial
    every tick (measured 1.2e-5 m, 1.1e-5 m for the analytic plant); fed as a servo would
    feed them (:class:`JoinedSines`), the multibody plant is within 4e-6 m (measured
    3.0e-6 m; the analytic plant 1.6e-6 m, the angle's own O(h^2) trapezoid error)."""
    D, _, _, ic = two_axis_run
    t = D["time"][::10]
    u, v = _exact_two_axis(ic, t)
    e_sampled = np.hypot(D["exu.u"][::10] - u, D["exu.v"][::10] - v).max()
    m = Master(h=H)
    m.add(JoinedSines())
    exu = m.add(make_exudyn_plant({"ball.m": BALL.m, "ball.r": BALL.r, "ball.hollow": True,
                                   **ic}, name="exu"))
    for n in exu.inputs:
        m.connect(f"src.{n}", f"exu.{n}")
    rec = Recorder(["exu.u", "exu.v"])
    m.observe(rec)
    m.run(D["time"][-1])
    e_joined = np.hypot(rec.column("exu.u")[::10] - u, rec.column("exu.v")[::10] - v).max()
    assert exu.jumps == 0
    assert e_joined < 4e-6
    assert e_joined < 0.5 * e_sampled


def test_two_axis_rolls_without_slip_or_lift_off(two_axis_run):
    _, diag, plant, _ = two_axis_run
    assert plant.steps == 10000 and plant.cut_steps == 0
    slip, vn, gap = diag[:, 0], diag[:, 1], diag[:, 2]
    assert slip.max() <= 1e-6       # measured ~1e-9 m/s
    assert np.abs(vn).max() <= 1e-6  # rate of the gap: the index-3 integrator's O(h^2)
    assert np.abs(gap).max() <= 1e-9


def test_spin_obeys_rentsch_3_35(two_axis_run):
    """omega_w' = Omega_v omega_u - Omega_u omega_v (eq 3.35), from the multibody outputs
    alone; the printed eq 3.36 (beta' omega_w - alpha' cos(beta) omega_w) does not hold."""
    D, _, _, _ = two_axis_run
    ou, ov, ow = D["exu.omega_u"], D["exu.omega_v"], D["exu.omega_w"]
    ad, b, bd = D["exu.alpha_dot"], D["exu.beta"], D["exu.beta_dot"]
    Wu, Wv = ad * np.cos(b), bd
    dow = (ow[2:] - ow[:-2]) / (2 * H)
    rhs = (Wv * ou - Wu * ov)[1:-1]
    printed = (bd * ow - ad * np.cos(b) * ow)[1:-1]
    scale = np.abs(rhs).max()
    assert scale > 0.1                                   # there is spin to speak of
    assert np.abs(dow - rhs).max() < 2e-3 * scale
    assert np.abs(dow - printed).max() > 0.5 * scale


def test_pivot_offset_d_agrees_with_rentsch_full():
    ic = drift_free_ic(BALL)
    D, diag, _ = kinematic_pair(sines(), 4.0, ic, d=0.1)
    err = np.hypot(D["exu.u"] - D["ref.u"], D["exu.v"] - D["ref.v"])
    assert err.max() <= 1e-4
    assert diag[:, 0].max() <= 1e-6 and np.abs(diag[:, 2]).max() <= 1e-9


@pytest.mark.parametrize("given", [False, True])
def test_initial_plate_pose_comes_from_the_inputs(given):
    """The plate starts where the inputs say at t = 0 and the ball turns with it
    (omega_w = Omega_w = alpha' sin(beta)). Without ``initial_inputs`` the plant is rebuilt
    at the first step with the inputs delivered then, and only the t = 0 record, made
    before any input arrives, still shows the default pose (as for ModelPlant)."""
    w0 = {"alpha": 0.04, "alpha_dot": 0.2, "beta": -0.03}
    m = Master(h=H)
    m.add(Signal("src", {"alpha_ddot": lambda t: 0.0, "beta_dot": lambda t: 0.0,
                         "beta_ddot": lambda t: 0.0,
                         **{k: (lambda t, x=x: x) for k, x in w0.items()}}))
    p = m.add(make_exudyn_plant({"u0": 0.05}, name="exu", initial_inputs=w0 if given else None))
    for n in p.inputs:
        m.connect(f"src.{n}", f"exu.{n}")
    rec = Recorder([f"exu.{o}" for o in ("u", "u_dot", "alpha", "beta", "omega_w")])
    m.observe(rec)
    m.run(0.01)
    first = 0 if given else 1
    W_w = 0.2 * math.sin(-0.03)
    assert rec.column("exu.omega_w")[first] == pytest.approx(W_w, rel=1e-12 if given else 1e-3)
    assert rec.column("exu.alpha")[first] == pytest.approx(0.04 + 0.2 * first * H, abs=1e-15)
    assert rec.column("exu.beta")[first] == pytest.approx(-0.03, abs=1e-15)
    assert abs(rec.column("exu.u_dot")[1]) < 1e-3
    assert rec.column("exu.u")[first] == pytest.approx(0.05, abs=1e-6)
    assert p.steps == 10


def test_longer_plant_period_extrapolates_over_the_whole_step():
    """With a 2 ms plant period the plate moves on the Taylor polynomial over both ticks,
    as the analytic plant's inputs do; the two still agree."""
    ic = drift_free_ic(BALL)
    m = Master(h=H)
    m.add(Signal("src", sines()))
    exu = m.add(make_exudyn_plant({**ic, "solver.substeps": 2}, name="exu"), period=2 * H)
    ref = m.add(ModelPlant(RentschFull(ball=BALL), name="ref", initial=ic), period=2 * H)
    for n in exu.inputs:
        m.connect(f"src.{n}", f"exu.{n}")
        m.connect(f"src.{n}", f"ref.{n}")
    rec = Recorder(["exu.u", "exu.v", "ref.u", "ref.v"])
    m.observe(rec)
    m.run(2.0)
    assert exu.steps == 4000                       # solver steps: 1000 calls x 2 ticks x 2
    err = np.hypot(rec.column("exu.u") - rec.column("ref.u"),
                   rec.column("exu.v") - rec.column("ref.v"))
    assert err.max() < 1e-5


def test_non_finite_input_is_a_simulation_error():
    """A failed solve or a non-finite output is a SimulationError with name and time."""
    p = make_exudyn_plant({}, name="exu")
    p.setup(H)
    p.set_inputs([0.0] * 6)
    p.do_step(0, 1)
    p.set_inputs([math.nan] + [0.0] * 5)
    with pytest.raises(SimulationError, match="component 'exu'") as info:
        p.do_step(1, 1)
    assert info.value.time == pytest.approx(2 * H)


def test_ball_off_the_plate_ends_the_run():
    a = 0.1
    m = Master(h=H)
    m.add(Signal("src", {"alpha": lambda t: a, **{k: (lambda t: 0.0) for k in
                         ("alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")}}))
    p = m.add(make_exudyn_plant({"plate.half_v": 0.05}, name="exu"))
    for n in p.inputs:
        m.connect(f"src.{n}", f"exu.{n}")
    with pytest.raises(BallOffPlate, match="ball left the plate at v=") as info:
        m.run(2.0)
    t_off = math.sqrt(2 * 0.05 / (BALL.c * G * math.sin(a)))
    assert info.value.variable == "v"
    assert info.value.time == pytest.approx(t_off, abs=2 * H)
    assert info.value.result.t_end == pytest.approx(t_off, abs=2 * H)


# --- force-driven plate (Ker) ---------------------------------------------------------------
class PlatePD(Component):
    """A stabilising plate law for both force-driven plants: PD on the plate angles
    towards a reference, F1 = tau_x / a1, F2 = tau_y / b2 (Ker's F1 acts at (a1, 0),
    F2 at (0, b2)), sampled every tick from the plant's own outputs."""

    feedthrough = True
    inputs = ("theta_x", "theta_y", "theta_x_dot", "theta_y_dot")
    outputs = ("F1", "F2")

    def __init__(self, name, ref, J_ball, wn=60.0, zeta=0.7, plate=KerParams()):
        self.name, self.ref, self.wn, self.zeta, self.p = name, ref, wn, zeta, plate
        self.Jx, self.Jy = plate.J_px + J_ball, plate.J_py + J_ball
        self.w = [0.0] * 4
        self._y = [0.0, 0.0]

    def set_inputs(self, values):
        self.w = list(values)

    def do_step(self, tick, n):
        rx, ry = self.ref(tick * self.h)
        tx, ty, txd, tyd = self.w
        k, c = self.wn * self.wn, 2 * self.zeta * self.wn
        self._y = [self.Jx * (k * (rx - tx) - c * txd) / self.p.a1,
                   self.Jy * (k * (ry - ty) - c * tyd) / self.p.b2]

    def get_outputs(self):
        return self._y


@functools.lru_cache(maxsize=None)
def ker_pair(r, T=5.0, A=0.02):
    ball = Ball(m=0.085, r=r, hollow=False)
    fx, fy = 0.5, 0.35
    ref = lambda t: (A * math.sin(2 * math.pi * fx * t), A * math.sin(2 * math.pi * fy * t))
    c = ball.c
    ic = {"u0": -0.03, "v0": 0.02, "u_dot0": c * G * A / (2 * math.pi * fx),
          "v_dot0": c * G * A / (2 * math.pi * fy)}
    m = Master(h=H)
    exu = m.add(make_exudyn_ker_plant({"ball.m": ball.m, "ball.r": r, "ball.hollow": False, **ic},
                                      name="exu"))
    ker = m.add(ModelPlant(KerCoupled(ball=ball), name="ker", initial=ic))
    for pl in ("exu", "ker"):
        m.add(PlatePD("pd_" + pl, ref, ball.J))
        for s in PlatePD.inputs:
            m.connect(f"{pl}.{s}", f"pd_{pl}.{s}")
        for s in PlatePD.outputs:
            m.connect(f"pd_{pl}.{s}", f"{pl}.{s}")
    rec = Recorder([f"exu.{o}" for o in exu.outputs] + [f"ker.{o}" for o in ker.outputs])
    diag = Diagnostics(exu)
    m.observe(rec)
    m.observe(diag)
    m.run(T)
    assert exu.cut_steps == 0
    D = rec.as_dict()
    err = np.hypot(D["exu.u"] - D["ker.u"], D["exu.v"] - D["ker.v"])
    return D, diag.data, err


def test_force_driven_agrees_with_ker_coupled_where_the_physics_coincide():
    """Ker's eq 5 puts the ball centre in the plate plane and drops the O(r) coupling of
    the ball's rotation with the plate's: with a 1 mm ball (c = 5/7 as for any solid
    ball) the multibody plant follows KerCoupled, both under the same PD plate law, to
    well within the 1 mm asked for over 5 s (measured 3.5e-5 m; what is left is second
    order in the angles, which Ker's model drops too)."""
    D, diag, err = ker_pair(r=1e-3)
    assert err.max() <= 1e-4
    assert np.abs(D["ker.u"] - D["ker.u"][0]).max() > 0.02        # the ball rolled
    for th in ("theta_x", "theta_y"):   # measured 7e-6 rad
        assert np.abs(D["exu." + th] - D["ker." + th]).max() < 5e-5
    assert diag[:, 0].max() <= 1e-6 and np.abs(diag[:, 2]).max() <= 1e-9


def test_force_driven_table_ball_differs_by_the_radius_terms():
    """With Table 1's 25 mm ball the radius terms Ker's model neglects show (the centre
    r above the plate: u'' gains -r Omega_v', about 4 % of c g theta here): the
    difference grows to 0.74 mm against 0.035 mm for r = 1 mm, within 1 mm over 5 s."""
    _, _, err_big = ker_pair(r=0.025)
    _, _, err_small = ker_pair(r=1e-3)
    assert err_big.max() > 5 * err_small.max()
    assert err_big.max() <= 1e-3


def test_force_driven_ball_is_rentsch_full_on_its_own_plate_motion():
    """The explanation of the previous test: drive Rentsch's full model (which keeps the
    radius terms) with the plate motion the force-driven multibody plant produced --
    Ker's gimbal is Rentsch's with alpha = theta_y, beta = -theta_x, d = 0; per tick the
    angle and rate at its start and the mean angular acceleration over it (the rate
    difference / h: the actuator forces are held, the acceleration jumps at the ticks).
    With the 25 mm ball it follows the multibody ball to 4e-8 m (measured), while
    Ker's model is 0.74 mm off: the whole difference is Ker's simplification."""
    D, _, err_ker = ker_pair(r=0.025)
    ball = Ball(m=0.085, r=0.025, hollow=False)
    ic = {k: D["exu." + k[:-1]][0] for k in ("u0", "v0", "u_dot0", "v_dot0")}
    plant = ModelPlant(RentschFull(ball=ball), initial=ic)
    plant.setup(H)
    a_dd = np.diff(D["exu.theta_y_dot"]) / H
    b_dd = -np.diff(D["exu.theta_x_dot"]) / H
    u, v = [plant.get("u")], [plant.get("v")]
    for k in range(len(D["time"]) - 1):
        plant.set_inputs([D["exu.theta_y"][k], D["exu.theta_y_dot"][k], a_dd[k],
                          -D["exu.theta_x"][k], -D["exu.theta_x_dot"][k], b_dd[k]])
        plant.do_step(k, 1)
        u.append(plant.get("u"))
        v.append(plant.get("v"))
    err_full = np.hypot(D["exu.u"] - u, D["exu.v"] - v).max()
    assert err_full < 1e-6
    assert err_full < err_ker.max() / 100


def test_free_coupled_system_keeps_its_energy():
    """No actuator force, the ball off centre: the plate falls over while the ball
    rolls; the ideal constraints do no work, so energy stays (generalized-alpha with
    rho_inf = 0.9 loses a little: measured 1e-9 J of 7e-3 J exchanged)."""
    p = make_exudyn_ker_plant({"u0": 0.05, "v0": -0.03})
    p.setup(H)
    p.set_inputs([0.0, 0.0])
    E0 = p.energy()
    dE = 0.0
    for k in range(300):
        p.do_step(k, 1)
        dE = max(dE, abs(p.energy() - E0))
    y = dict(zip(p.outputs, p.get_outputs()))
    ke_plate = 0.5 * KerParams().J_px * y["theta_x_dot"] ** 2
    assert y["theta_x"] < -0.1            # the +x edge went down under the ball
    assert dE < 1e-6 * ke_plate
