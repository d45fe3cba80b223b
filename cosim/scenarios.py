"""Named scenarios: plain, serialisable descriptions that a worker can rebuild and run.

A :class:`Scenario` holds only data (names, numbers, dicts); :func:`build` turns it into a
master with its components and a recorder. Robot scenarios (Rentsch) drive a kinematic
plate through the plate servo (or, with ``servo=False``, the ideal actuator of his §4.2
simulations); Ker scenarios drive a force-driven plant.

``lqr-step``: Rentsch's continuous LQR state feedback (§4.2, Q = 10, R = 1, gains from
python-control on the double integrator of eq 4.8) run as a discrete controller every
10 ms on each plate axis, through the servo, tracking a 10 cm reference step on both
axes at t = 0.5 s; 5 s; hollow ball m = 0.01 kg, r = 0.02 m (Rentsch §4.1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .component import Signal
from .errors import ConfigurationError
from .master import Master
from .observers import Recorder
from .plants import REGISTRY, ball_from_settings, make_plant
from .servo import PlateServo, ServoParams
from . import references
from cosim.controllers import StateFeedback, lqr_axis
from cosim.models import Ball

HOLLOW = {"ball.m": 0.01, "ball.r": 0.02, "ball.hollow": True}


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    family: str = "robot"                 # "robot" (angles via servo) or "ker" (forces)
    default_plant: str = "full"
    stop_time: float = 5.0
    controller: dict = field(default_factory=lambda: {"kind": "lqr", "q": 10.0, "r": 1.0})
    controller_period: float = 0.010
    actuation_delay: float = 0.0          # s, controller -> servo
    reference: dict = field(default_factory=dict)
    initial: dict = field(default_factory=dict)
    ball: dict = field(default_factory=lambda: dict(HOLLOW))
    sensor: dict | None = None            # {"period", "sigma", "pixel"}; None: true state
    paper_claim: str = ""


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

RECORDED = ("u", "v", "u_dot", "v_dot", "u_ref", "v_ref", "alpha_cmd", "beta_cmd",
            "alpha", "beta")


def needs_servo_check(plant: str, servo: bool) -> None:
    entry = REGISTRY.get(plant)
    if not servo and entry is not None and entry.input_kind == "kinematic":
        probe = make_plant(plant)
        if getattr(probe.model, "needs_angle_derivatives", True):
            raise ConfigurationError(plant, "--no-servo feeds the plate angle without its "
                                     "derivatives", variable="plant",
                                     expected="a plant that needs no angle derivatives "
                                     "(linear-di)")


def _controller(spec: dict, ball: Ball, period: float):
    kind = spec.get("kind")
    if kind == "lqr":
        dv = lqr_axis(ball, spec.get("q", 10.0), spec.get("r", 1.0), axis="v")
        du = lqr_axis(ball, spec.get("q", 10.0), spec.get("r", 1.0), axis="u")
        return StateFeedback(du.K, du.k0, dv.K, dv.k0), ("u", "u_dot", "v", "v_dot")
    raise ConfigurationError("controller", f"unknown controller kind {kind!r}",
                             variable="controller", expected="lqr")


def build(scn: Scenario, plant: str | None = None, settings: dict | None = None,
          h: float = 1e-3, seed: int = 0, servo: bool = True) -> tuple[Master, Recorder]:
    """The master and recorder of scenario ``scn`` on ``plant`` (default: its own)."""
    plant = plant or scn.default_plant
    entry = REGISTRY.get(plant)
    if scn.family == "robot" and entry is not None and entry.input_kind != "kinematic":
        raise ConfigurationError(plant, f"scenario '{scn.name}' drives the plate by angles",
                                 variable="plant", expected="a kinematically driven plate plant")
    needs_servo_check(plant, servo)
    settings = {**scn.ball, **scn.initial, **(settings or {})}
    ball = ball_from_settings(settings, Ball())
    m = Master(h=h, seed=seed)
    u_ref, v_ref = references.make(scn.reference)
    m.add(Signal("reference", {"u_ref": u_ref, "v_ref": v_ref}), period=scn.controller_period)
    ctrl, measured = _controller(scn.controller, ball, scn.controller_period)
    m.add(ctrl, period=scn.controller_period)
    p = m.add(make_plant(plant, settings))
    for s in measured:
        m.connect(f"plant.{s}", f"controller.{s}")
    m.connect("reference.u_ref", "controller.u_ref")
    m.connect("reference.v_ref", "controller.v_ref")
    if servo:
        m.add(PlateServo())
        for cmd in ("alpha_cmd", "beta_cmd"):
            m.connect(f"controller.{cmd}", f"servo.{cmd}", delay=scn.actuation_delay)
        for s in p.inputs:
            m.connect(f"servo.{s}", f"plant.{s}")
        cmd_sig = {"alpha_cmd": "servo.alpha_cmd", "beta_cmd": "servo.beta_cmd",
                   "alpha": "servo.alpha", "beta": "servo.beta"}
    else:
        m.connect("controller.alpha_cmd", "plant.alpha", delay=scn.actuation_delay)
        m.connect("controller.beta_cmd", "plant.beta", delay=scn.actuation_delay)
        cmd_sig = {"alpha_cmd": "plant.alpha", "beta_cmd": "plant.beta",
                   "alpha": "plant.alpha", "beta": "plant.beta"}
    sources = {"u": "plant.u", "v": "plant.v", "u_dot": "plant.u_dot", "v_dot": "plant.v_dot",
               "u_ref": "reference.u_ref", "v_ref": "reference.v_ref", **cmd_sig}
    rec = Recorder([sources[n] for n in RECORDED], names=list(RECORDED))
    m.observe(rec)
    return m, rec


ANGLE_LIMIT = ServoParams().angle_max
