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

import functools
import math
from dataclasses import dataclass, field

from cosim.blocks import sensors
from cosim.blocks.servo import PlateServo, ServoParams
from cosim.blocks.sources import Constant, Signal
from cosim.core.errors import ConfigurationError
from cosim.core.master import Master
from cosim.models.motion import tick_motion
from cosim.core.settings import parse_float
from cosim.core.observers import Recorder
from cosim.models import BILLIARD_BALL, KER_BALL, RENTSCH_BALL, Ball
from cosim.plants import registry
from cosim.studies import excitations, references

__all__ = ["Scenario", "SCENARIOS", "CONTROLLERS", "register", "register_controller",
           "build", "check_plant", "controller_factory"]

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
    # the seed's controller: a kind registered in CONTROLLERS and its parameters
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

RECORDED = ("u", "v", "u_dot", "v_dot", "u_ref", "v_ref", "alpha_cmd", "beta_cmd",
            "alpha", "beta")


# --- controllers: factories ``factory(ball, period) -> component`` -----------------------
#: kind -> maker(spec, start) -> factory(ball, period); the seeds' controllers
CONTROLLERS: dict = {}

#: what a robot scenario's controller may measure, and its commands
ROBOT_MEASURED = ("u", "v", "u_dot", "v_dot", "u_ref", "v_ref")
ROBOT_COMMANDS = ("alpha_cmd", "beta_cmd")
#: what a force-driven (Ker) scenario's controller may measure, and its commands
KER_MEASURED = ("u", "v", "theta_x", "theta_y", "u_ref", "v_ref")
KER_COMMANDS = ("F1", "F2")


def register_controller(kind: str):
    """Register ``maker(spec, start) -> factory`` as the controller ``kind`` of scenarios.

    ``spec`` is the scenario's controller dict, ``start`` the ball's start (u0, v0) (m);
    the factory it returns is called as ``factory(ball, period) -> component``.
    """
    def deco(maker):
        CONTROLLERS[kind] = maker
        return maker
    return deco


@register_controller("lqr")
def _lqr(spec, start):
    def factory(ball: Ball, period: float):
        from cosim import controllers as C  # python-control: only when a scenario is built
        du = C.lqr_axis(ball, spec.get("q", 10.0), spec.get("r", 1.0), axis="u")
        dv = C.lqr_axis(ball, spec.get("q", 10.0), spec.get("r", 1.0), axis="v")
        return C.StateFeedback(du.K, du.k0, dv.K, dv.k0)
    return factory


def _rentsch_discrete(which: str):
    def maker(spec, start):
        kw = {k: v for k, v in spec.items() if k != "kind"}

        def factory(ball: Ball, period: float):
            from cosim import controllers as C
            design = C.design_rentsch_44 if which == "4.4" else C.design_rentsch_45
            cls = C.Rentsch44Controller if which == "4.4" else C.Rentsch45Controller
            du = design(ball, T=period, axis="u", **kw)
            dv = design(ball, T=period, axis="v", **kw)
            return cls(du, dv, "controller", x_hat0_u=(start[0], 0.0),
                       x_hat0_v=(start[1], 0.0))
        return factory
    return maker


register_controller("rentsch-4.4")(_rentsch_discrete("4.4"))
register_controller("rentsch-4.5")(_rentsch_discrete("4.5"))


@register_controller("ker-backstepping")
def _ker(spec, start):
    gx, gy = spec["gains"]
    ref_spec = spec["reference"]

    def factory(ball: Ball, period: float):
        from cosim import controllers as C
        return C.KerBackstepping(gx, gy, reference=_ker_reference(ref_spec), dt=period)
    return factory


def controller_factory(scn: "Scenario", start: tuple[float, float]):
    """The factory of the scenario's own controller (``scn.controller['kind']``)."""
    kind = scn.controller.get("kind")
    if kind not in CONTROLLERS:
        raise ConfigurationError("controller", f"unknown controller kind {kind!r}",
                                 variable="controller",
                                 expected="one of: " + ", ".join(CONTROLLERS))
    return CONTROLLERS[kind](scn.controller, start)


def _make_controller(factory, ball: Ball, period: float, measured: tuple, commands: tuple,
                     scenario: str):
    """Call ``factory`` and check its ports against what the scenario offers."""
    ctrl = factory(ball, period)
    for port in ctrl.inputs:
        if port not in measured:
            raise ConfigurationError(ctrl.name, f"scenario '{scenario}' cannot feed input "
                                     f"'{port}'", variable=port,
                                     expected="inputs among: " + ", ".join(measured))
    missing = [c for c in commands if c not in ctrl.outputs]
    if missing:
        raise ConfigurationError(ctrl.name, f"scenario '{scenario}' needs the output "
                                 f"'{missing[0]}'", variable=missing[0],
                                 expected="outputs " + ", ".join(commands))
    if not ctrl.feedthrough:
        raise ConfigurationError(ctrl.name, "a controller without feedthrough",
                                 variable="feedthrough",
                                 expected="a sampled controller (feedthrough=True)")
    return ctrl


_WANTED = {"robot": (("kinematic",), "drives the plate by angles"),
           "open-loop": (("kinematic", "beam"), "moves the plate by angles"),
           "ker": (("force",), "drives the plate by forces")}


def _settings(scn: "Scenario", plant: str, settings: dict | None) -> dict:
    """The plant's settings: the scenario's ball, start and plate edges under the user's.
    A user's FMU gets no plate edges (it may not know the keys)."""
    edges = scn.plate if plant in registry.REGISTRY else {}
    return {**scn.ball, **scn.initial, **edges, **(settings or {})}


def _contact_columns(plant, sources: dict) -> list[str]:
    """F_n, F_t where the plant gives the contact forces its motion implies (recorded
    under those names, for the summaries' contact figures)."""
    cols = [c for c in ("F_n", "F_t") if c in plant.outputs]
    if len(cols) < 2:
        return []
    # a plant with unilateral contact also says how high the ball flies
    cols += [c for c in ("gap", "slip_speed") if c in plant.outputs]
    sources.update({c: f"plant.{c}" for c in cols})
    return cols


def check_plant(scn: "Scenario", plant: str, wanted: tuple[str, ...] | None = None,
                what: str = "") -> None:
    """Refuse a plant whose kind of input the scenario cannot drive (no plant is built)."""
    if wanted is None:
        wanted, what = _WANTED[scn.family]
    kind = registry.input_kind(plant)
    if kind is not None and kind not in wanted:
        raise ConfigurationError(plant, f"scenario '{scn.name}' {what}", variable="plant",
                                 expected="a plant of kind " + " or ".join(wanted) + ": "
                                 + ", ".join(n for n, e in registry.REGISTRY.items()
                                             if e.input_kind in wanted))


def build(scn: Scenario, plant: str | None = None, settings: dict | None = None,
          h: float = 1e-3, seed: int = 0, servo: bool = True,
          controller=None, mapping: dict | None = None) -> tuple[Master, Recorder]:
    """The master and recorder of scenario ``scn`` on ``plant`` (default: its own).

    ``controller`` replaces the scenario's own with ``factory(ball, period) ->
    component`` (inputs among u, v, u_dot, v_dot, u_ref, v_ref — theta_x, theta_y
    instead of the rates in force-driven scenarios —, outputs alpha_cmd, beta_cmd or
    F1, F2; a design delay as its ``output_delay_s``).
    """
    plant = plant or scn.default_plant
    if scn.family == "open-loop":
        if controller is not None:
            raise ConfigurationError("controller", f"scenario '{scn.name}' is open loop",
                                     variable="controller", expected="a closed-loop scenario")
        return _build_open_loop(scn, plant, settings, h, seed, mapping)
    if scn.family == "ker":
        return _build_ker(scn, plant, settings, h, seed, controller, mapping)
    check_plant(scn, plant, ("kinematic",), "drives the plate by angles")
    entry = registry.REGISTRY.get(plant)
    if not servo and entry is not None and entry.needs_angle_derivatives:
        raise ConfigurationError(plant, "without the servo the plate angle reaches the "
                                 "plant without its derivatives", variable="servo",
                                 expected="a plant that needs no angle derivatives "
                                 "(linear-di)")
    settings = _settings(scn, plant, settings)
    servo_params = ServoParams(**{**scn.servo, **{
        SERVO_KEYS[k]: parse_float(k, settings.pop(k), "servo", finite=k != "servo.accel_limit")
        for k in list(settings) if k in SERVO_KEYS}})
    ball = Ball.from_settings(settings, RENTSCH_BALL)
    m = Master(h=h, seed=seed, coupling=scn.coupling)
    m.add(references.Reference("reference", scn.reference), period=scn.controller_period)
    start = (float(settings.get("u0", 0.0)), float(settings.get("v0", 0.0)))
    factory = controller if controller is not None else controller_factory(scn, start)
    measured = ("u", "v", "u_ref", "v_ref") if scn.sensor is not None else ROBOT_MEASURED
    ctrl = _make_controller(factory, ball, scn.controller_period, measured, ROBOT_COMMANDS,
                            scn.name)
    delay = scn.actuation_delay + float(getattr(ctrl, "output_delay_s", 0.0))
    p = m.add(registry.plant(plant, settings, mapping=mapping))
    if scn.sensor is not None:
        sen = scn.sensor
        sensors.camera(m, period=sen.get("period", scn.controller_period),
                       sigma=sen.get("sigma", 0.0), pixel=sen.get("pixel", 0.0))
        source = "camera"
    else:
        source = "plant"
    m.add(ctrl, period=scn.controller_period)
    c = ctrl.name
    for s in ctrl.inputs:
        m.connect(f"reference.{s}" if s.endswith("_ref") else f"{source}.{s}", f"{c}.{s}")
    if servo:
        m.add(PlateServo(params=servo_params))
        for cmd in ROBOT_COMMANDS:
            m.connect(f"{c}.{cmd}", f"servo.{cmd}", delay=delay)
        for s in p.inputs:
            m.connect(f"servo.{s}", f"plant.{s}")
        cmd_sig = {"alpha_cmd": "servo.alpha_cmd", "beta_cmd": "servo.beta_cmd",
                   **{s: f"servo.{s}" for s in p.inputs}}
    else:
        m.connect(f"{c}.alpha_cmd", "plant.alpha", delay=delay)
        m.connect(f"{c}.beta_cmd", "plant.beta", delay=delay)
        cmd_sig = {"alpha_cmd": "plant.alpha", "beta_cmd": "plant.beta",
                   "alpha": "plant.alpha", "beta": "plant.beta"}
    sources = {"u": "plant.u", "v": "plant.v", "u_dot": "plant.u_dot", "v_dot": "plant.v_dot",
               "u_ref": "reference.u_ref", "v_ref": "reference.v_ref", **cmd_sig}
    names = list(RECORDED) + [s for s in p.inputs if s not in RECORDED and servo]
    names += _contact_columns(p, sources)
    if scn.sensor is not None:  # what the controller saw: where two runs part first
        sources.update({"u_meas": "camera.u", "v_meas": "camera.v"})
        names += ["u_meas", "v_meas"]
    rec = Recorder([sources[n] for n in names], names=names)
    m.observe(rec)
    return m, rec


OPEN_LOOP_RECORDED = ("u", "v", "u_dot", "v_dot", "u_ref", "v_ref", "alpha", "beta")


def _build_open_loop(scn: Scenario, plant: str, settings: dict | None, h: float, seed: int,
                     mapping: dict | None = None):
    """Plate motion straight into the plant; beam plants get it as alpha, plate plants
    as beta = -alpha (see the Rentsch §4.1 scenarios above)."""
    check_plant(scn, plant, ("kinematic", "beam"), "moves the plate by angles")
    f = excitations.excitation(scn.excitation)
    beam = registry.input_kind(plant) == "beam"
    sign = 1.0 if beam else -1.0
    # Per tick the quadratic through the excitation's angles at both tick ends with the
    # tick-mean acceleration (cosim.models.motion.tick_triple): the angle is continuous and
    # the rate exact in the mean (a sampled acceleration would lag the motion by h/2).
    # the excitation at t and t + h serves the angle and the rate (and t + h is often
    # the next tick's t)
    f = functools.lru_cache(maxsize=4)(f)
    angle, rate, acc = tick_motion(lambda t: sign * f(t)[0], lambda t: sign * f(t)[1], h)
    signals = {"angle": angle, "rate": rate, "acc": acc}
    m = Master(h=h, seed=seed, coupling=scn.coupling)
    m.add(Signal("plate", signals))
    m.add(Constant("level", {"zero": 0.0}))
    settings = _settings(scn, plant, settings)
    if not beam and "u0" in settings and "v0" not in settings:
        settings["v0"] = 0.0
    p = m.add(registry.plant(plant, settings, mapping=mapping))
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
    names = list(OPEN_LOOP_RECORDED) + _contact_columns(p, pos)
    rec = Recorder([pos[n] for n in names], names=names)
    m.observe(rec)
    return m, rec


ANGLE_LIMIT = ServoParams().angle_max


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


# --- Ker et al. §VI: backstepping on the force-driven plant ------------------------------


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


def _build_ker(scn: Scenario, plant: str, settings: dict | None, h: float, seed: int,
               controller=None, mapping: dict | None = None):
    """Touch panel (10 ms, 0.1 mm, Ker eq 2) and plate-angle sensor -> backstepping
    (10 ms, Ker §V) -> F1, F2 -> a force-driven plant."""
    check_plant(scn, plant, ("force",), "drives the plate by forces")
    settings = _settings(scn, plant, settings)
    ball = Ball.from_settings(settings, KER_BALL)
    ref = _ker_reference(scn.reference)
    m = Master(h=h, seed=seed, coupling=scn.coupling)
    T = scn.controller_period
    m.add(Signal("reference", {"u_ref": lambda t: ref(t)[0][0],
                               "v_ref": lambda t: ref(t)[1][0]}), period=T)
    m.add(registry.plant(plant, settings, mapping=mapping))
    sensors.touch_panel(m, period=T, resolution=scn.sensor.get("resolution", 1e-4))
    sensors.attach_sampler(m, "angles", {"theta_x": "plant.theta_x",
                                         "theta_y": "plant.theta_y"}, T)
    factory = controller if controller is not None else controller_factory(scn, (0.0, 0.0))
    ctrl = _make_controller(factory, ball, T, KER_MEASURED, KER_COMMANDS, scn.name)
    m.add(ctrl, period=T)
    c = ctrl.name
    src = {"u": "touch.u", "v": "touch.v", "theta_x": "angles.theta_x",
           "theta_y": "angles.theta_y", "u_ref": "reference.u_ref", "v_ref": "reference.v_ref"}
    for port in ctrl.inputs:
        m.connect(src[port], f"{c}.{port}")
    for f in KER_COMMANDS:
        m.connect(f"{c}.{f}", f"plant.{f}")
    sources = {n: f"plant.{n}" for n in KER_RECORDED}
    sources.update({"u_ref": "reference.u_ref", "v_ref": "reference.v_ref",
                    "F1": f"{c}.F1", "F2": f"{c}.F2", "u_meas": "touch.u", "v_meas": "touch.v"})
    names = list(KER_RECORDED) + ["u_meas", "v_meas"] + _contact_columns(
        m.components["plant"], sources)
    rec = Recorder([sources[n] for n in names], names=names)
    m.observe(rec)
    return m, rec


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
