"""Closed-loop scenarios as plain, serialisable descriptions a worker can rebuild.

``lqr-step``: Rentsch's continuous LQR state feedback (§4.2, Q = 10, R = 1, gains from
python-control on the double integrator of eq 4.8) run as a discrete controller every
10 ms on each plate axis, through the plate servo, tracking a 10 cm reference step on
both axes at t = 0.5 s; 5 s. Hollow ball m = 0.01 kg, r = 0.02 m (Rentsch §4.1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .component import Signal
from .master import Master
from .observers import Recorder
from .plants import REGISTRY, ball_from_settings, make_plant
from .servo import PlateServo
from .errors import ConfigurationError
from cosim.controllers import StateFeedback, lqr_axis
from cosim.models import Ball


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    stop_time: float = 5.0
    controller_period: float = 0.010
    step_time: float = 0.5
    step_u: float = 0.1
    step_v: float = 0.1
    q: float = 10.0
    r: float = 1.0
    ball: dict = field(default_factory=lambda: {"ball.m": 0.01, "ball.r": 0.02,
                                                "ball.hollow": True})


SCENARIOS = {
    "lqr-step": Scenario("lqr-step", "Rentsch §4.2 LQR (Q=10, R=1) at 10 ms through the "
                         "servo, 10 cm reference step on both axes"),
}

RECORDED = ("u", "v", "u_dot", "v_dot", "u_ref", "v_ref", "alpha_cmd", "beta_cmd",
            "alpha", "beta")


def build(scn: Scenario, plant: str, settings: dict | None = None, h: float = 1e-3,
          seed: int = 0) -> tuple[Master, Recorder]:
    """The master and recorder of scenario ``scn`` on ``plant``."""
    entry = REGISTRY.get(plant)
    if entry is not None and entry.input_kind != "kinematic":
        raise ConfigurationError(plant, f"scenario '{scn.name}' drives the plate by angles",
                                 variable="plant", expected="a kinematically driven plate plant")
    settings = {**scn.ball, **(settings or {})}
    ball = ball_from_settings(settings, Ball())
    dv = lqr_axis(ball, scn.q, scn.r, axis="v")
    du = lqr_axis(ball, scn.q, scn.r, axis="u")
    m = Master(h=h, seed=seed)
    t0, su, sv = scn.step_time, scn.step_u, scn.step_v
    m.add(Signal("reference", {"u_ref": lambda t: su if t >= t0 else 0.0,
                               "v_ref": lambda t: sv if t >= t0 else 0.0}),
          period=scn.controller_period)
    m.add(StateFeedback(du.K, du.k0, dv.K, dv.k0), period=scn.controller_period)
    m.add(PlateServo())
    p = m.add(make_plant(plant, settings))
    for s in ("u", "u_dot", "v", "v_dot"):
        m.connect(f"plant.{s}", f"controller.{s}")
    m.connect("reference.u_ref", "controller.u_ref")
    m.connect("reference.v_ref", "controller.v_ref")
    m.connect("controller.alpha_cmd", "servo.alpha_cmd")
    m.connect("controller.beta_cmd", "servo.beta_cmd")
    for s in p.inputs:
        m.connect(f"servo.{s}", f"plant.{s}")
    sources = {"u": "plant.u", "v": "plant.v", "u_dot": "plant.u_dot", "v_dot": "plant.v_dot",
               "u_ref": "reference.u_ref", "v_ref": "reference.v_ref",
               "alpha_cmd": "controller.alpha_cmd", "beta_cmd": "controller.beta_cmd",
               "alpha": "servo.alpha", "beta": "servo.beta"}
    rec = Recorder([sources[n] for n in RECORDED], names=list(RECORDED))
    m.observe(rec)
    return m, rec
