"""The kinematic Exudyn plant under plate motions whose acceleration jumps at the ticks.

The analytic full model (Rentsch §3.2, eq 3.50/3.51, in cosim.component.ModelPlant) is
integrated by RK4 on the plate's Taylor polynomial of each tick, so for a plate with
piecewise-constant angular acceleration (what the servo delivers) it is exact to
O(h^4). The multibody plant must then agree with it to its own integrator's error, and
where the next tick's inputs do not continue the last tick's polynomial (open-loop
excitations sampled from a function) both must treat the jump of the plate alike.
Each test runs in well under two seconds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("exudyn")

from cosim.core.component import Component  # noqa: E402
from cosim.plants.analytic import ModelPlant  # noqa: E402
from cosim.core.master import Master  # noqa: E402
from cosim.models import Ball, RentschFull  # noqa: E402
from cosim.models.exudyn import make_exudyn_ker_plant, make_exudyn_plant  # noqa: E402
from cosim.models.exudyn.builder import consistent_accelerations  # noqa: E402
from cosim.core.observers import Recorder  # noqa: E402
from cosim.blocks.servo import PlateServo  # noqa: E402

H = 1e-3
BALL = Ball(m=0.01, r=0.02, hollow=True)
BALL_SET = {"ball.m": BALL.m, "ball.r": BALL.r, "ball.hollow": BALL.hollow}


class Commands(Component):
    """Plate commands that change every 0.1 s between values drawn once (seeded)."""

    feedthrough = True
    outputs = ("alpha_cmd", "beta_cmd")

    def __init__(self, name="cmd", seed=3, amplitude=0.12, hold=0.1, n=40):
        rng = np.random.default_rng(seed)
        self.name, self.hold = name, hold
        self.values = rng.uniform(-amplitude, amplitude, size=(n, 2))
        self._y = [0.0, 0.0]

    def set_inputs(self, values):
        pass

    def do_step(self, tick, n):
        self._y = list(self.values[int(tick * self.h / self.hold) % len(self.values)])

    def get_outputs(self):
        return self._y


def servo_pair(T, ic, params=None, amplitude=0.12, hold=0.1):
    """Exudyn plant and ModelPlant(RentschFull) behind one plate servo, which moves the
    plate with a piecewise-constant angular acceleration that jumps at every tick."""
    m = Master(h=H)
    m.add(Commands(amplitude=amplitude, hold=hold))
    m.add(PlateServo())
    m.connect("cmd.alpha_cmd", "servo.alpha_cmd")
    m.connect("cmd.beta_cmd", "servo.beta_cmd")
    exu = m.add(make_exudyn_plant({**BALL_SET, **ic, **(params or {})}, name="exu"))
    ref = m.add(ModelPlant(RentschFull(ball=BALL), name="ref", initial=ic))
    for p in exu.inputs:
        m.connect(f"servo.{p}", f"exu.{p}")
        m.connect(f"servo.{p}", f"ref.{p}")
    rec = Recorder(["exu.u", "exu.v", "ref.u", "ref.v", "servo.alpha_ddot", "servo.beta_ddot",
                    "servo.alpha_dot"])
    m.observe(rec)
    m.run(T)
    return rec.as_dict(), exu


def test_servo_driven_plate_agrees_with_full_model_to_a_micrometre():
    """Servo-driven plate, commands of up to 0.03 rad changing every 0.2 s: the plate's
    acceleration (up to ~40 rad/s^2) jumps at every tick, by up to ~40 rad/s^2 where the
    command changes; the ball starts off centre and rolls 0.17 m. The multibody ball
    stays within 1e-6 m of the analytic full model over 2 s (measured 5.3e-7 m). The
    servo starts every tick where the last one ended, so no plate jump is carried.
    (What is left is generalized-alpha's O(h^2): commands of 0.12 rad every 0.1 s give
    1.3e-5 m, 8e-7 m with 4 substeps.)"""
    ic = {"u0": 0.12, "v0": -0.08, "u_dot0": -0.05, "v_dot0": 0.1}
    D, exu = servo_pair(2.0, ic, amplitude=0.03, hold=0.2)
    dev = np.hypot(D["exu.u"] - D["ref.u"], D["exu.v"] - D["ref.v"])
    jumps = np.abs(np.diff(D["servo.alpha_ddot"])).max()
    assert jumps > 5.0                                         # rad/s^2 from tick to tick
    assert np.abs(D["servo.alpha_dot"]).max() > 0.3           # the plate really moves
    assert np.abs(D["ref.u"] - ic["u0"]).max() > 0.02          # and so does the ball
    assert exu.jumps == 0 and exu.cut_steps == 0
    assert dev.max() <= 1e-6


def test_plate_jump_moves_the_ball_with_the_plate():
    """The next tick's inputs put the plate 0.01 rad and 0.05 rad/s away from where the
    last tick's polynomial ended. The analytic plant keeps the ball's state relative to
    the plate; the multibody plant must do the same (its ball moves with the plate), not
    let the plate jump under it -- which would move u, v by about r * 0.01 = 2e-4 m.
    What is left is generalized-alpha's answer to the sudden change of the gravity's pull
    along the plate (c g 0.01 = 0.06 m/s^2; the method takes the acceleration at a step's
    start from the last step's end): a velocity error of (1 - gamma) h c g 0.01 = 3e-5 m/s,
    2.5e-7 m in position after ten ticks."""
    ic = {"u0": 0.2, "v0": 0.1, "u_dot0": 0.05, "v_dot0": -0.03}
    w0 = {"alpha": 0.02, "alpha_dot": 0.1, "beta": -0.03, "beta_dot": 0.2}
    exu = make_exudyn_plant({**BALL_SET, **ic}, name="exu", initial_inputs=w0)
    ref = ModelPlant(RentschFull(ball=BALL), name="ref", initial=ic, initial_inputs=w0)
    w = [w0["alpha"], w0["alpha_dot"], 0.0, w0["beta"], w0["beta_dot"], 0.0]
    for p in (exu, ref):
        p.setup(H)
    for k in range(11):
        if k == 1:   # the jump: neither angle nor rate continue the last polynomial
            w = [w[0] + 0.01, w[1] + 0.05, 0.0, w[3] - 0.01, w[4] - 0.05, 0.0]
        for p in (exu, ref):
            p.set_inputs(w)
            p.do_step(k, 1)
        w = [w[0] + w[1] * H, w[1], 0.0, w[3] + w[4] * H, w[4], 0.0]
        for name in ("u", "v"):
            assert exu.get(name) == pytest.approx(ref.get(name), abs=1e-6)
        for name in ("u_dot", "v_dot"):
            assert exu.get(name) == pytest.approx(ref.get(name), abs=1e-4)
    assert exu.jumps == 1


def test_open_loop_remainder_is_the_integrators_second_order_error():
    """Rentsch's 20 deg step (plate-step: rates up to 5.5 rad/s, accelerations up to
    170 rad/s^2 with the ball 0.6 m from the pivot). With the plate jumps carried, what
    is left between the multibody and the analytic plant is generalized-alpha's O(h_s^2)
    truncation error: halving the solver step divides it by four."""
    from cosim.studies.scenarios import SCENARIOS
    from cosim.studies.systems import build

    def run(plant, settings=None):
        m, rec = build(SCENARIOS["plate-step"], plant, settings)
        m.run(SCENARIOS["plate-step"].stop_time)
        return rec.column("u")

    ref = run("full")
    d = [np.abs(run("exudyn", {"solver.substeps": s}) - ref).max() for s in (1, 2)]
    assert 3.7 < d[0] / d[1] < 4.3


def _record(plant, inputs):
    plant.setup(H)
    out = [list(plant.get_outputs())]
    for k, w in enumerate(inputs):
        plant.set_inputs(w)
        plant.do_step(k, 1)
        out.append(list(plant.get_outputs()))
    return out


@pytest.mark.parametrize("kind", ["kinematic", "ker"])
def test_second_setup_restarts_from_the_initial_state(kind):
    """The master calls setup at every run: a second run of the same plant object must
    give the same bits as the first, from the initial state and initial inputs (not the
    last run's inputs)."""
    if kind == "kinematic":
        w0 = {"alpha": 0.01, "alpha_dot": 0.2, "beta": -0.02}
        plant = make_exudyn_plant({"u0": 0.05, "v_dot0": 0.02}, initial_inputs=w0)
        inputs = [[0.01 + 0.2 * k * H, 0.2, 0.0, -0.02, 0.0, 0.0] for k in range(50)]
        inputs += [[0.3, 1.0, 5.0, 0.2, -1.0, 3.0]]        # ends far from the start
    else:
        plant = make_exudyn_ker_plant({"u0": 0.05, "theta_x0": 0.01})
        inputs = [[0.5 * math.sin(0.1 * k), -0.3] for k in range(50)]
    first = _record(plant, inputs)
    second = _record(plant, inputs)
    assert first == second
    assert first[0] != first[-1]


def test_force_jump_accelerations_are_exudyns_initial_accelerations():
    """The force-driven plant solves for the accelerations a new force causes itself
    (models/exudyn/builder.py, ``consistent_accelerations``) instead of Exudyn's
    initial-acceleration step, which also differentiates the constraints numerically.
    At states along a forced run and for forces it has not seen, the two agree to
    rounding, on the plate's angular and the ball's accelerations alike."""
    plant = make_exudyn_ker_plant({**BALL_SET, "plate.half_u": "inf", "plate.half_v": "inf",
                                   "u0": 0.05, "v0": -0.03})
    plant.setup(H)
    rng = np.random.default_rng(7)
    s = plant._sys
    worst = 0.0
    for k in range(300):
        plant.set_inputs(list(rng.uniform(-0.5, 0.5, 2)))
        plant.do_step(k, 1)
        if k % 50 == 49:
            F1, F2 = rng.uniform(-2.0, 2.0, 2)
            s.mbs.SetLoadParameter(s.loads[0], "loadVector", [0.0, 0.0, F1])
            s.mbs.SetLoadParameter(s.loads[1], "loadVector", [0.0, 0.0, F2])
            ours = np.array(consistent_accelerations(s))
            initial = s.exu.ConfigurationType.Initial
            s.sd.SetODE2Coordinates(s.q, configuration=initial)
            s.sd.SetODE2Coordinates_t(s.v, configuration=initial)
            t = s.it.currentTime
            s.solver.InitializeSolverInitialConditions(s.mbs, s.settings)  # Exudyn's solve
            s.it.currentTime = t
            theirs = s.sd.GetODE2Coordinates_tt()
            assert np.abs(theirs).max() > 1.0          # rad/s^2: the forces act
            worst = max(worst, np.abs(ours - theirs).max() / np.abs(theirs).max())
            plant.w = [F1, F2]
            s.loads_applied = [F1, F2]
    assert worst < 1e-14
