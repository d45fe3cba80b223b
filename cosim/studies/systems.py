"""Systems from scenarios: :func:`build` turns a :class:`~cosim.studies.scenarios.Scenario`
(plain data) and a plant into a master with its components, its connections and a
recorder. Robot scenarios (Rentsch) drive a kinematic plate through the plate servo (or,
with ``servo=False``, the ideal actuator of his §4.2 simulations); open-loop scenarios
move the plate straight; Ker scenarios drive a force-driven plant. The controllers come
from their registry (:mod:`cosim.controllers.registry`).
"""

from __future__ import annotations

import functools

from cosim.blocks import sensors
from cosim.blocks.servo import PlateServo, ServoParams
from cosim.blocks.sources import Constant, Signal
from cosim.controllers.registry import (KER_COMMANDS, KER_MEASURED, ROBOT_COMMANDS,
                                        ROBOT_MEASURED, controller_factory, ker_reference)
from cosim.core.errors import ConfigurationError
from cosim.core.master import Master
from cosim.core.observers import Recorder
from cosim.core.settings import parse_float
from cosim.core.timing import Timing
from cosim.models import KER_BALL, RENTSCH_BALL, Ball
from cosim.models.motion import tick_motion
from cosim.plants import registry
from cosim.studies import excitations, references
from cosim.studies.scenarios import SERVO_KEYS, Scenario

__all__ = ["build", "check_plant", "plant_settings", "controller_timing", "RECORDED", "OPEN_LOOP_RECORDED",
           "KER_RECORDED", "ANGLE_LIMIT"]

RECORDED = ("u", "v", "u_dot", "v_dot", "u_ref", "v_ref", "alpha_cmd", "beta_cmd",
            "alpha", "beta")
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
def controller_timing(scn: "Scenario") -> Timing | None:
    """The scenario's controller timing (``scn.timing``), or None."""
    return Timing(**scn.timing) if scn.timing else None


def plant_settings(scn: "Scenario", plant: str, settings: dict | None) -> dict:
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
def servo_twin(servo: PlateServo, h: float, version: str = "2.0", isolate: bool = False):
    """The C twin of ``servo``, an FMU built from ``models/fmu/servo`` with its
    parameters: the Python servo to the bit (tests/unit/fmi/test_fmu_blocks.py);
    ``isolate``: in a child process (the one of the run's other isolated FMUs)."""
    from cosim.fmi import fmu
    from cosim.models.fmu.build import build as build_fmu
    p, (a0, b0) = servo.p, servo._start
    return fmu(build_fmu("servo", version).path, name=servo.name, settings={
        "wn": p.wn, "zeta": p.zeta, "angle_max": p.angle_max, "rate_max": p.rate_max,
        "accel_max": p.accel_max, "h": h, "alpha0": a0, "beta0": b0}, isolate=isolate)


def plate_servo(params: ServoParams, plant, h: float, coupling=None, native: bool = True):
    """The plate servo of a robot scenario: its C twin (:func:`servo_twin`) where the
    plant is a Co-Simulation FMU and the coupling ``feedthrough``, so that the native
    tick loop (:mod:`cosim.core.native`) steps servo and plant between the controller's
    samples -- in this process, or for an isolated plant (a user's FMU) in the child
    process the twin then shares with it (``IsolatedFMU.gather``), unless the run
    cannot step them natively (``native`` False: delayed commands, a timing), where an
    isolated twin would cost a round trip a tick; the Python servo otherwise (the
    couplings that step a component with feedthrough as one without read an FMU's
    outputs after its step, the Python servo's before: the two are twins under
    ``feedthrough`` only)."""
    from cosim.fmi.cosim_slave import CoSimulationFMU
    from cosim.fmi.isolated import IsolatedFMU
    servo = PlateServo(params=params)
    name = getattr(coupling, "name", coupling) or "feedthrough"
    if name != "feedthrough":
        return servo
    if type(plant) is CoSimulationFMU:
        return servo_twin(servo, h, plant.file.standard.version)
    if (native and type(plant) is IsolatedFMU and plant.kind == "CoSimulation"
            and plant.may_gather):
        return servo_twin(servo, h, plant.file.standard.version, isolate=True)
    return servo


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
    settings = plant_settings(scn, plant, settings)
    servo_params = ServoParams(**{**scn.servo, **{
        SERVO_KEYS[k]: parse_float(k, settings.pop(k), "servo", finite=k != "servo.accel_limit")
        for k in list(settings) if k in SERVO_KEYS}})
    ball = Ball.from_settings(settings, RENTSCH_BALL)
    m = Master(h=h, seed=seed, coupling=scn.coupling)
    m.add(references.Reference("reference", scn.reference), period=scn.controller_period)
    start = (float(settings.get("u0", 0.0)), float(settings.get("v0", 0.0)))
    factory = controller if controller is not None else controller_factory(scn.controller, start)
    measured = ("u", "v", "u_ref", "v_ref") if scn.sensor is not None else ROBOT_MEASURED
    ctrl = _make_controller(factory, ball, scn.controller_period, measured, ROBOT_COMMANDS,
                            scn.name)
    # a timing's latency (or trace) says when the commands go out: it replaces the delay
    # the controller's design puts on them (cosim.studies.timings)
    timed = bool(scn.timing) and ("latency" in scn.timing or "trace" in scn.timing)
    delay = scn.actuation_delay + (0.0 if timed else
                                   float(getattr(ctrl, "output_delay_s", 0.0)))
    p = m.add(registry.plant(plant, settings, mapping=mapping))
    if scn.sensor is not None:
        sen = scn.sensor
        sensors.camera(m, period=sen.get("period", scn.controller_period),
                       sigma=sen.get("sigma", 0.0), pixel=sen.get("pixel", 0.0))
        source = "camera"
    else:
        source = "plant"
    m.add(ctrl, period=scn.controller_period, timing=controller_timing(scn))
    c = ctrl.name
    for s in ctrl.inputs:
        m.connect(f"reference.{s}" if s.endswith("_ref") else f"{source}.{s}", f"{c}.{s}")
    if servo:
        m.add(plate_servo(servo_params, p, h, scn.coupling,
                          native=not delay and not scn.timing))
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
    settings = plant_settings(scn, plant, settings)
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
KER_RECORDED = ("u", "v", "u_dot", "v_dot", "u_ref", "v_ref", "F1", "F2", "theta_x",
                "theta_y")
def _build_ker(scn: Scenario, plant: str, settings: dict | None, h: float, seed: int,
               controller=None, mapping: dict | None = None):
    """Touch panel (10 ms, 0.1 mm, Ker eq 2) and plate-angle sensor -> backstepping
    (10 ms, Ker §V) -> F1, F2 -> a force-driven plant."""
    check_plant(scn, plant, ("force",), "drives the plate by forces")
    settings = plant_settings(scn, plant, settings)
    ball = Ball.from_settings(settings, KER_BALL)
    ref = ker_reference(scn.reference)
    m = Master(h=h, seed=seed, coupling=scn.coupling)
    T = scn.controller_period
    m.add(Signal("reference", {"u_ref": lambda t: ref(t)[0][0],
                               "v_ref": lambda t: ref(t)[1][0]}), period=T)
    m.add(registry.plant(plant, settings, mapping=mapping))
    sensors.touch_panel(m, period=T, resolution=scn.sensor.get("resolution", 1e-4))
    sensors.attach_sampler(m, "angles", {"theta_x": "plant.theta_x",
                                         "theta_y": "plant.theta_y"}, T)
    factory = controller if controller is not None else controller_factory(scn.controller,
                                                                            (0.0, 0.0))
    ctrl = _make_controller(factory, ball, T, KER_MEASURED, KER_COMMANDS, scn.name)
    m.add(ctrl, period=T, timing=controller_timing(scn))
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
