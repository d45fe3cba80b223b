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

import math
from dataclasses import dataclass, field

from cosim.blocks.sources import Constant, Signal
from cosim.core.errors import ConfigurationError
from cosim.core.master import Master
from cosim.core.observers import Recorder
from cosim.plants.registry import REGISTRY, ball_from_settings, make_plant
from cosim.blocks.servo import PlateServo, ServoParams
from cosim.studies import excitations, references
from cosim.blocks import sensors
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
    excitation: dict | None = None        # open loop: the plate motion (cosim.studies.excitations)
    servo: dict = field(default_factory=dict)  # ServoParams fields (wn, zeta, accel_max, ...)
    models: tuple[str, ...] = ("exudyn", "full", "reduced", "linear", "linear-di")  # compare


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


def _controller(spec: dict, ball: Ball, period: float, start: tuple[float, float]):
    """(component, measured ports, delay the design puts on its output in s)."""
    # controllers import python-control (seconds): only when a scenario is built
    from cosim import controllers as C
    kind = spec.get("kind")
    if kind == "lqr":
        dv = C.lqr_axis(ball, spec.get("q", 10.0), spec.get("r", 1.0), axis="v")
        du = C.lqr_axis(ball, spec.get("q", 10.0), spec.get("r", 1.0), axis="u")
        return C.StateFeedback(du.K, du.k0, dv.K, dv.k0), ("u", "u_dot", "v", "v_dot"), 0.0
    if kind == "rentsch-4.4":
        kw = {k: v for k, v in spec.items() if k != "kind"}
        du = C.design_rentsch_44(ball, T=period, axis="u", **kw)
        dv = C.design_rentsch_44(ball, T=period, axis="v", **kw)
        ctrl = C.Rentsch44Controller(du, dv, "controller", x_hat0_u=(start[0], 0.0),
                                     x_hat0_v=(start[1], 0.0))
        return ctrl, ("u", "v"), 0.0
    if kind == "rentsch-4.5":
        kw = {k: v for k, v in spec.items() if k != "kind"}
        du = C.design_rentsch_45(ball, T=period, axis="u", **kw)
        dv = C.design_rentsch_45(ball, T=period, axis="v", **kw)
        ctrl = C.Rentsch45Controller(du, dv, "controller", x_hat0_u=(start[0], 0.0),
                                     x_hat0_v=(start[1], 0.0))
        return ctrl, ("u", "v"), ctrl.output_delay_s
    raise ConfigurationError("controller", f"unknown controller kind {kind!r}",
                             variable="controller", expected="lqr, rentsch-4.4 or rentsch-4.5")


def build(scn: Scenario, plant: str | None = None, settings: dict | None = None,
          h: float = 1e-3, seed: int = 0, servo: bool = True) -> tuple[Master, Recorder]:
    """The master and recorder of scenario ``scn`` on ``plant`` (default: its own)."""
    plant = plant or scn.default_plant
    if scn.family == "open-loop":
        return _build_open_loop(scn, plant, settings, h, seed)
    if scn.family == "ker":
        return _build_ker(scn, plant, settings, h, seed)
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
    start = (float(settings.get("u0", 0.0)), float(settings.get("v0", 0.0)))
    ctrl, measured, design_delay = _controller(scn.controller, ball, scn.controller_period,
                                               start)
    delay = scn.actuation_delay + design_delay
    p = m.add(make_plant(plant, settings))
    if scn.sensor is not None:
        sen = scn.sensor
        sensors.camera(m, period=sen.get("period", scn.controller_period),
                       sigma=sen.get("sigma", 0.0), pixel=sen.get("pixel", 0.0))
        source = "camera"
    else:
        source = "plant"
    m.add(ctrl, period=scn.controller_period)
    for s in measured:
        m.connect(f"{source}.{s}", f"controller.{s}")
    m.connect("reference.u_ref", "controller.u_ref")
    m.connect("reference.v_ref", "controller.v_ref")
    if servo:
        m.add(PlateServo(params=ServoParams(**scn.servo)))
        for cmd in ("alpha_cmd", "beta_cmd"):
            m.connect(f"controller.{cmd}", f"servo.{cmd}", delay=delay)
        for s in p.inputs:
            m.connect(f"servo.{s}", f"plant.{s}")
        cmd_sig = {"alpha_cmd": "servo.alpha_cmd", "beta_cmd": "servo.beta_cmd",
                   "alpha": "servo.alpha", "beta": "servo.beta"}
    else:
        m.connect("controller.alpha_cmd", "plant.alpha", delay=delay)
        m.connect("controller.beta_cmd", "plant.beta", delay=delay)
        cmd_sig = {"alpha_cmd": "plant.alpha", "beta_cmd": "plant.beta",
                   "alpha": "plant.alpha", "beta": "plant.beta"}
    sources = {"u": "plant.u", "v": "plant.v", "u_dot": "plant.u_dot", "v_dot": "plant.v_dot",
               "u_ref": "reference.u_ref", "v_ref": "reference.v_ref", **cmd_sig}
    rec = Recorder([sources[n] for n in RECORDED], names=list(RECORDED))
    m.observe(rec)
    return m, rec


OPEN_LOOP_RECORDED = ("u", "v", "u_dot", "v_dot", "u_ref", "v_ref", "alpha", "beta")


def _build_open_loop(scn: Scenario, plant: str, settings: dict | None, h: float, seed: int):
    """Plate motion straight into the plant; beam plants get it as alpha, plate plants
    as beta = -alpha (see the Rentsch §4.1 scenarios above)."""
    entry = REGISTRY.get(plant)
    if entry is not None and entry.input_kind == "force":
        raise ConfigurationError(plant, f"scenario '{scn.name}' moves the plate by angles",
                                 variable="plant", expected="a beam or plate plant")
    f = excitations.excitation(scn.excitation)
    beam = entry is not None and entry.input_kind == "beam"
    sign = 1.0 if beam else -1.0
    # The acceleration held over a tick is the excitation's mean over that tick, so the
    # plate rate the plant integrates is exact at every tick (the plant extrapolates the
    # angle with the held acceleration; a sampled acceleration would lag it by h/2).
    rate = (lambda t: sign * f(t)[1])
    signals = {"angle": lambda t: sign * f(t)[0], "rate": rate,
               "acc": excitations.tick_mean(rate, h)}
    m = Master(h=h, seed=seed)
    m.add(Signal("plate", signals))
    m.add(Constant("level", {"zero": 0.0}))
    settings = {**scn.ball, **scn.initial, **(settings or {})}
    if not beam and "u0" in settings and "v0" not in settings:
        settings["v0"] = 0.0
    p = m.add(make_plant(plant, settings))
    moving = ("alpha", "alpha_dot", "alpha_ddot") if beam else ("beta", "beta_dot", "beta_ddot")
    for port, sig in zip(moving, ("angle", "rate", "acc")):
        m.connect(f"plate.{sig}", f"plant.{port}")
    for port in p.inputs:
        if port not in moving:
            m.connect("level.zero", f"plant.{port}")
    pos = {"u": "plant.u", "u_dot": "plant.u_dot",
           "v": "plant.v" if not beam else "level.zero",
           "v_dot": "plant.v_dot" if not beam else "level.zero",
           "u_ref": "level.zero", "v_ref": "level.zero",
           "alpha": "plate.angle" if beam else "level.zero",
           "beta": "level.zero" if beam else "plate.angle"}
    rec = Recorder([pos[n] for n in OPEN_LOOP_RECORDED], names=list(OPEN_LOOP_RECORDED))
    m.observe(rec)
    return m, rec


ANGLE_LIMIT = ServoParams().angle_max


# --- Rentsch §4.4-4.5: camera-based discrete control of the robot ---------------------
BILLIARD = {"ball.m": 0.1, "ball.r": 0.027, "ball.hollow": False}
_STEP_04 = {"kind": "step", "t0": 1.0, "u_from": 0.4, "u_to": 0.5, "v_from": 0.4,
            "v_to": 0.5}
register(Scenario(
    "rentsch-sync", "Rentsch §4.4: synchronous camera at 250 ms (2 mm noise), estimator "
    "x(k+1|k), integrator, state feedback; 10 cm step from 0.4 m on both axes",
    stop_time=10.0, controller={"kind": "rentsch-4.4"}, controller_period=0.25,
    reference=_STEP_04, initial={"u0": 0.4, "v0": 0.4}, ball=dict(BILLIARD),
    sensor={"period": 0.25, "sigma": 0.002, "pixel": 0.001},
    paper_claim="Rentsch §4.4, Fig 4.25/4.26: simulated step responses with full state "
                "estimator, state feedback and integrator, without and with 2 mm position "
                "noise; no figure of merit is printed (design: omega_n = 4 rad/s, zeta = 0.8, "
                "a 'particularly good' set also on the real plant)"))
register(Scenario(
    "rentsch-async", "Rentsch §4.5: asynchronous camera at 200 ms (2 mm noise), the angle "
    "applied 70 ms after the image; reduced estimator, PI state feedback; 10 cm step "
    "from 0.4 m", stop_time=10.0, controller={"kind": "rentsch-4.5", "tau": 0.07},
    controller_period=0.2, reference=_STEP_04, initial={"u0": 0.4, "v0": 0.4},
    ball=dict(BILLIARD), sensor={"period": 0.2, "sigma": 0.002, "pixel": 0.001},
    paper_claim="Rentsch §4.5, Fig 4.32/4.33: 'only minor differences between the "
                "controllers based on the full and the reduced estimator' (compare with "
                "rentsch-sync)"))
register(Scenario(
    "rentsch-circle", "Rentsch §4.4 controller at 250 ms following a circle (radius 0.1 m, "
    "period 10 s; Rentsch prints no radius or period for Fig 4.28, these are ours)",
    stop_time=20.0, controller={"kind": "rentsch-4.4"}, controller_period=0.25,
    reference={"kind": "circle", "radius": 0.1, "period": 10.0}, initial={"u0": 0.1},
    ball=dict(BILLIARD), sensor={"period": 0.25, "sigma": 0.002, "pixel": 0.001},
    paper_claim="Rentsch §4.4, Fig 4.28/4.29: experimental 'attempt to follow a circle "
                "trajectory'; no figure of merit is printed"))


# --- Ker et al. §VI: backstepping on the force-driven plant ------------------------------
KER_BALL = {"ball.m": 0.085, "ball.r": 0.025, "ball.hollow": False}


class FourPoints:
    """Ker eq 32/33: P = (A cos((2n+1) pi/4), A sin((2n+1) pi/4)), n = int(t / T_P)
    (the printed eq 32 divides by T_i; see docs/controllers.md)."""

    def __init__(self, amplitude: float = 0.1 * 2 ** 0.5, period: float = 20.0):
        self.amplitude, self.period = amplitude, period

    def __call__(self, t: float):
        n = int(t // self.period)
        a = (2 * n + 1) * math.pi / 4
        return ((self.amplitude * math.cos(a), 0.0, 0.0, 0.0, 0.0),
                (self.amplitude * math.sin(a), 0.0, 0.0, 0.0, 0.0))


def _ker_reference(spec: dict):
    from cosim import controllers as C
    kind = spec["kind"]
    if kind == "setpoint":
        return C.SetPoint(spec.get("x", 0.0), spec.get("y", 0.0))
    if kind == "four-points":
        return FourPoints(spec.get("amplitude", 0.1 * 2 ** 0.5), spec.get("period", 20.0))
    if kind == "circle":
        return C.CircleReference(spec["radius"], spec["radius"], spec["omega"])
    raise ConfigurationError("reference", f"unknown reference {kind!r}", variable="reference",
                             expected="setpoint, four-points or circle")


KER_RECORDED = ("u", "v", "u_dot", "v_dot", "u_ref", "v_ref", "F1", "F2", "theta_x",
                "theta_y")


def _build_ker(scn: Scenario, plant: str, settings: dict | None, h: float, seed: int):
    """Touch panel (10 ms, 0.1 mm, Ker eq 2) and plate-angle sensor -> backstepping
    (10 ms, Ker §V) -> F1, F2 -> a force-driven plant."""
    from cosim import controllers as C
    entry = REGISTRY.get(plant)
    if entry is not None and entry.input_kind != "force":
        raise ConfigurationError(plant, f"scenario '{scn.name}' drives the plate by forces",
                                 variable="plant", expected="a force-driven plant (ker, "
                                 "ker-decoupled, fmu:ker, exudyn-ker)")
    settings = {**scn.ball, **scn.initial, **(settings or {})}
    ref = _ker_reference(scn.reference)
    m = Master(h=h, seed=seed)
    T = scn.controller_period
    m.add(Signal("reference", {"u_ref": lambda t: ref(t)[0][0],
                               "v_ref": lambda t: ref(t)[1][0]}), period=T)
    m.add(make_plant(plant, settings))
    sensors.touch_panel(m, period=T, resolution=scn.sensor.get("resolution", 1e-4))
    sensors.attach_sampler(m, "angles", {"theta_x": "plant.theta_x",
                                         "theta_y": "plant.theta_y"}, T)
    gx, gy = scn.controller["gains"]
    m.add(C.KerBackstepping(gx, gy, reference=ref, dt=T), period=T)
    for port, src in (("u", "touch.u"), ("v", "touch.v"), ("theta_x", "angles.theta_x"),
                      ("theta_y", "angles.theta_y")):
        m.connect(src, f"controller.{port}")
    for f in ("F1", "F2"):
        m.connect(f"controller.{f}", f"plant.{f}")
    sources = {n: f"plant.{n}" for n in KER_RECORDED}
    sources.update({"u_ref": "reference.u_ref", "v_ref": "reference.v_ref",
                    "F1": "controller.F1", "F2": "controller.F2"})
    rec = Recorder([sources[n] for n in KER_RECORDED], names=list(KER_RECORDED))
    m.observe(rec)
    return m, rec


_KER = "Ker et al. §VI"
_KER_MODELS = ("exudyn-ker", "ker", "ker-decoupled", "fmu:ker")
register(Scenario(
    "ker-test1", f"{_KER} test 1: backstepping at 10 ms stabilises the ball at the centre "
    "from (0.14, 0.11) m", family="ker", default_plant="ker", stop_time=6.0,
    controller={"gains": ((3.5, 6.5, 25.0, 10.0), (3.5, 6.5, 25.0, 10.0))},
    reference={"kind": "setpoint"}, ball=dict(KER_BALL), sensor={"resolution": 1e-4},
    initial={"u0": 0.14, "theta_x0": -0.04, "v0": 0.11, "theta_y0": -0.04},
    models=_KER_MODELS,
    paper_claim="Ker §VI.1, Fig 7/8: after three seconds the ball is settled at the centre"))
register(Scenario(
    "ker-test2", f"{_KER} test 2: four stable points (+-0.1, +-0.1) m, 20 s each",
    family="ker", default_plant="ker", stop_time=80.0,
    controller={"gains": ((3.5, 7.5, 25.0, 13.0), (3.0, 6.0, 22.0, 10.0))},
    reference={"kind": "four-points", "period": 20.0}, ball=dict(KER_BALL),
    sensor={"resolution": 1e-4},
    initial={"u0": 0.14, "theta_x0": -0.05, "v0": 0.12, "theta_y0": -0.04},
    models=_KER_MODELS,
    paper_claim="Ker §VI.2, Fig 9/10: the ball goes through the four points and is held "
                "for 20 s at each"))
register(Scenario(
    "ker-test3", f"{_KER} test 3: circle of radius 0.1 m, period 20 s", family="ker",
    default_plant="ker", stop_time=20.0,
    controller={"gains": ((3.5, 9.5, 35.0, 20.0), (2.5, 6.5, 25.0, 11.0))},
    reference={"kind": "circle", "radius": 0.1, "omega": 0.3141592653589793},
    ball=dict(KER_BALL), sensor={"resolution": 1e-4},
    initial={"u0": 0.14, "theta_x0": -0.05, "v0": 0.11, "theta_y0": -0.04},
    models=_KER_MODELS,
    paper_claim="Ker §VI.3, Fig 11/12: tracking error below +-20 mm after two seconds"))
