"""Named scenarios: the papers' experiments as plain, serialisable values that a worker
can rebuild and run.

A :class:`Scenario` holds only data (names, numbers, dicts); :func:`cosim.studies.systems.build`
turns it and a plant into a master with its components and a recorder; its controller
is a kind of :mod:`cosim.controllers.registry`.

``lqr-step``: Rentsch's continuous LQR state feedback (§4.2, Q = 10, R = 1, gains from
python-control on the double integrator of eq 4.8) run as a discrete controller every
10 ms on each plate axis, through the servo, tracking a 10 cm reference step on both
axes at t = 0.5 s; 5 s; hollow ball m = 0.01 kg, r = 0.02 m (Rentsch §4.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cosim.models import BILLIARD_BALL, KER_BALL, RENTSCH_BALL

__all__ = ["Scenario", "SCENARIOS", "register", "SERVO_KEYS", "RENTSCH_PLATE", "KER_PLATE"]


HOLLOW = RENTSCH_BALL.settings()
#: Rentsch prints no size of his beam or of the robot's plate; his §4.1 simulations start
#: the ball 0.6 m from the pivot, so the rig is longer than that. We take edges at +-1 m
#: (a 2 m beam and plate): our assumption, not the thesis's.
RENTSCH_PLATE = {"plate.half_u": 1.0, "plate.half_v": 1.0}
#: settings that set the robot's plate servo (ServoParams fields), not the plant
SERVO_KEYS = {"servo.omega": "wn", "servo.zeta": "zeta", "servo.accel_limit": "accel_max"}
#: Ker et al. Table 1: the plate is 0.384 m x 0.303 m
KER_PLATE = {"plate.half_u": 0.192, "plate.half_v": 0.1515}


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    family: str = "robot"                 # "robot" (angles via servo) or "ker" (forces)
    default_plant: str = "full"
    stop_time: float = 5.0
    # the seed's controller: a kind of cosim.controllers.registry.CONTROLLERS and its parameters
    controller: dict = field(default_factory=lambda: {"kind": "lqr", "q": 10.0, "r": 1.0})
    controller_period: float = 0.010
    actuation_delay: float = 0.0          # s, controller -> servo
    reference: dict = field(default_factory=dict)
    initial: dict = field(default_factory=dict)
    ball: dict = field(default_factory=lambda: dict(HOLLOW))
    # the plate's edges (settings keys); registered plants stop there with "off-plate"
    plate: dict = field(default_factory=lambda: dict(RENTSCH_PLATE))
    sensor: dict | None = None            # {"period", "sigma", "pixel"}; None: true state
    paper_claim: str = ""
    excitation: dict | None = None        # open loop: the plate motion (cosim.studies.excitations)
    servo: dict = field(default_factory=dict)  # ServoParams fields (wn, zeta, accel_max, ...)
    models: tuple[str, ...] = ("exudyn", "full", "reduced", "linear", "linear-di")  # compare
    # what compare-models measures a model by (its max_dev_m): "closed loop", the runs as
    # the scenario runs them, or "shared motion", each model driven open loop by the
    # reference run's recorded plate motion (a quantising camera makes closed loops part
    # at the first differing reading, which is not the models' difference)
    headline: str = "closed loop"
    # the master's coupling (docs/semantics.md, "Couplings"): the seeds' loops are
    # designed for "feedthrough"; "jacobi" steps them as libcosim would
    coupling: str = "feedthrough"
    # the controller's timing on a real computer (cosim.Timing's keyword arguments:
    # jitter, latency, drop); None: sampled exactly on its ticks
    timing: dict | None = None


SCENARIOS: dict[str, Scenario] = {}


def register(s: Scenario) -> Scenario:
    SCENARIOS[s.name] = s
    return s


register(Scenario(
    "lqr-step", "Rentsch §4.2 LQR (Q=10, R=1) at 10 ms through the servo, 10 cm "
    "reference step on both axes",
    reference={"kind": "step", "t0": 0.5, "u_from": 0.0, "u_to": 0.1, "v_from": 0.0,
               "v_to": 0.1},
    paper_claim="Rentsch §4.2, Fig 4.17: LQR Q = 10 gives k1 = -3.16, k2 = -1.04 and a "
                "closed-loop bandwidth of 4.3 rad/s"))
register(Scenario(
    "rentsch-lqr-sine", "Rentsch §4.2 LQR (Q=10) at 10 ms tracking a 10 cm, 0.5 Hz sine "
    "on the v axis", stop_time=10.0,
    reference={"kind": "sine", "amplitude": 0.1, "freq_hz": 0.5, "axis": "v"},
    paper_claim="Rentsch §4.2, Fig 4.18: amplitude 8.8 cm of a 10 cm, 0.5 Hz reference, "
                "i.e. an amplitude ratio of 0.88"))

# Rentsch §4.1, beamsim.m: hollow ball, amplitude 20 deg, rise 0.1 s, step duration 1 s,
# u(0) = 0.6 m, at rest. On the beam the angle is alpha (eq 3.12); on the plate the same
# experiment tilts by beta = -alpha_beam with alpha = 0, which makes the full model's u
# equation the beam's (Rentsch p. 23) and the ball roll along u.
_BEAM_MODELS = ("beam", "beam-linear")
_PLATE_MODELS = ("exudyn", "full", "reduced", "linear", "linear-di")
_A20 = 0.3490658503988659  # 20 deg
_41 = "Rentsch §4.1"
def _rentsch_41(name: str, kind: str, stop: float, amplitude: float, u0: float,
                claim: str) -> None:
    """One §4.1 experiment, on the beam and on the plate."""
    exc = {"kind": kind, "amplitude_rad": amplitude, "rise": 0.1, "sdur": 1.0}
    if kind == "sine":  # beamsim case 4: omega 0.4 rad/s, phase asin(pos0/alpha[deg])
        exc = {"kind": "sine", "amplitude_rad": amplitude, "omega": 0.4,
               "phase": 0.03006763381395341}
    for where in ("beam", "plate"):
        register(Scenario(
            f"{where}-{name}", f"{_41} open loop on the {where}: smoothed {kind}, "
            f"{round(math.degrees(amplitude)):g} deg, u(0) = {u0:g} m",
            family="open-loop", default_plant="beam" if where == "beam" else "full",
            stop_time=stop, excitation=exc, initial={"u0": u0},
            plate={"plate.half_u": RENTSCH_PLATE["plate.half_u"]} if where == "beam"
            else dict(RENTSCH_PLATE),
            models=_BEAM_MODELS if where == "beam" else _PLATE_MODELS,
            paper_claim=f"{_41}, {claim}"))


_rentsch_41("step", "step", 1.0, _A20, 0.6, "Fig 4.5: non-linear and linearised responses")
_rentsch_41("pulse", "pulse", 2.0, _A20, 0.6, "Fig 4.6: non-linear and linearised responses")
_rentsch_41("wave", "wave", 3.0, _A20, 0.6, "Fig 4.7: non-linear and linearised responses")
_rentsch_41("sine", "sine", 20.0, _A20, 0.6, "beamsim case 4: non-linear and linearised "
            "responses")
_rentsch_41("step-u0.0", "step", 1.0, _A20, 0.0, "Fig 4.5: with u(0) = 0 the centrifugal "
            "term has little effect")
_rentsch_41("wave-10deg", "wave", 3.0, _A20 / 2, 0.6, "Fig 4.8: wave response for 20 deg "
            "and 10 deg")
_rentsch_41("wave-u0.4", "wave", 3.0, _A20, 0.4, "Fig 4.9: with u(0) = 0.4 m instead of "
            "0.6 m the ball rolls the opposite way after the transient")


# --- Rentsch §4.4-4.5: camera-based discrete control of the robot ---------------------
BILLIARD = BILLIARD_BALL.settings()
_STEP_04 = {"kind": "step", "t0": 1.0, "u_from": 0.4, "u_to": 0.5, "v_from": 0.4,
            "v_to": 0.5}
register(Scenario(
    "rentsch-sync", "Rentsch §4.4: synchronous camera at 250 ms (2 mm noise), estimator "
    "x(k+1|k), integrator, state feedback; 10 cm step from 0.4 m on both axes",
    stop_time=10.0, controller={"kind": "rentsch-4.4"}, controller_period=0.25,
    reference=_STEP_04, initial={"u0": 0.4, "v0": 0.4}, ball=dict(BILLIARD),
    headline="shared motion", sensor={"period": 0.25, "sigma": 0.002, "pixel": 0.001},
    paper_claim="Rentsch §4.4, Fig 4.25/4.26: simulated step responses with full state "
                "estimator, state feedback and integrator, without and with 2 mm position "
                "noise; no figure of merit is printed (design: omega_n = 4 rad/s, zeta = 0.8, "
                "a 'particularly good' set also on the real plant)"))
register(Scenario(
    "rentsch-async", "Rentsch §4.5: asynchronous camera at 200 ms (2 mm noise), the angle "
    "applied 70 ms after the image; reduced estimator, PI state feedback; 10 cm step "
    "from 0.4 m", stop_time=10.0, controller={"kind": "rentsch-4.5", "tau": 0.07},
    controller_period=0.2, reference=_STEP_04, initial={"u0": 0.4, "v0": 0.4},
    ball=dict(BILLIARD), headline="shared motion",
    sensor={"period": 0.2, "sigma": 0.002, "pixel": 0.001},
    paper_claim="Rentsch §4.5, Fig 4.32/4.33: 'only minor differences between the "
                "controllers based on the full and the reduced estimator' (compare with "
                "rentsch-sync)"))
register(Scenario(
    "rentsch-circle", "Rentsch §4.4 controller at 250 ms following a circle (radius 0.1 m, "
    "period 10 s; Rentsch prints no radius or period for Fig 4.28, these are ours)",
    stop_time=20.0, controller={"kind": "rentsch-4.4"}, controller_period=0.25,
    reference={"kind": "circle", "radius": 0.1, "period": 10.0}, initial={"u0": 0.1},
    ball=dict(BILLIARD), headline="shared motion",
    sensor={"period": 0.25, "sigma": 0.002, "pixel": 0.001},
    paper_claim="Rentsch §4.4, Fig 4.28/4.29: experimental 'attempt to follow a circle "
                "trajectory'; no figure of merit is printed"))


_KER = "Ker et al. §VI"
_KER_MODELS = ("exudyn-ker", "ker-full", "ker", "ker-decoupled", "fmu:ker")
register(Scenario(
    "ker-test1", f"{_KER} test 1: backstepping at 10 ms stabilises the ball at the centre "
    "from (0.14, 0.11) m", family="ker", default_plant="ker", stop_time=6.0,
    controller={"kind": "ker-backstepping", "reference": {"kind": "setpoint"},
                "gains": ((3.5, 6.5, 25.0, 10.0), (3.5, 6.5, 25.0, 10.0))},
    reference={"kind": "setpoint"}, ball=KER_BALL.settings(), plate=dict(KER_PLATE),
    sensor={"resolution": 1e-4},
    initial={"u0": 0.14, "theta_x0": -0.04, "v0": 0.11, "theta_y0": -0.04},
    models=_KER_MODELS,
    paper_claim="Ker §VI.1, Fig 7/8: after three seconds the ball is settled at the centre"))
register(Scenario(
    "ker-test2", f"{_KER} test 2: four stable points (+-0.1, +-0.1) m, 20 s each",
    family="ker", default_plant="ker", stop_time=80.0,
    controller={"kind": "ker-backstepping", "reference": {"kind": "four-points",
                                                          "period": 20.0},
                "gains": ((3.5, 7.5, 25.0, 13.0), (3.0, 6.0, 22.0, 10.0))},
    reference={"kind": "four-points", "period": 20.0}, ball=KER_BALL.settings(),
    plate=dict(KER_PLATE),
    sensor={"resolution": 1e-4},
    initial={"u0": 0.14, "theta_x0": -0.05, "v0": 0.12, "theta_y0": -0.04},
    models=_KER_MODELS,
    paper_claim="Ker §VI.2, Fig 9/10: the ball goes through the four points and is held "
                "for 20 s at each"))
register(Scenario(
    "ker-test3", f"{_KER} test 3: circle of radius 0.1 m, period 20 s", family="ker",
    default_plant="ker", stop_time=20.0,
    controller={"kind": "ker-backstepping",
                "reference": {"kind": "circle", "radius": 0.1, "omega": 0.3141592653589793},
                "gains": ((3.5, 9.5, 35.0, 20.0), (2.5, 6.5, 25.0, 11.0))},
    reference={"kind": "circle", "radius": 0.1, "omega": 0.3141592653589793},
    ball=KER_BALL.settings(), plate=dict(KER_PLATE), sensor={"resolution": 1e-4},
    initial={"u0": 0.14, "theta_x0": -0.05, "v0": 0.11, "theta_y0": -0.04},
    models=_KER_MODELS,
    paper_claim="Ker §VI.3, Fig 11/12: tracking error below +-20 mm after two seconds"))
