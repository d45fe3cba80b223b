"""The plants ``simulate`` and the scenarios can use, by name.

Each entry builds a component from ``--set KEY=VALUE`` settings. Settings common to the
analytic models: ``ball.m`` (kg), ``ball.r`` (m), ``ball.hollow`` (true/false),
``ball.J`` (kg m^2, overrides the solid/hollow inertia), ``g`` (m/s^2), ``substeps``
(RK4 steps per tick); the initial state ``u0``, ``v0`` (m), ``u_dot0``, ``v_dot0`` (m/s)
relative to the plate; the plate half-sizes ``plate.half_u``, ``plate.half_v`` (m).
Kinematic models also take ``d`` (m, rotation-centre offset), the full model
``omega_w0`` (rad/s, spin relative to the plate). Ker's plants take ``theta_x0``,
``theta_y0`` (rad), ``theta_x_dot0``, ``theta_y_dot0`` (rad/s); their plate half-sizes
default to Table 1 (0.192 m, 0.1515 m), the Rentsch plants' to an unbounded plate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from cosim.plants.analytic import ModelPlant
from cosim.core.errors import ConfigurationError
from cosim import models as M

BALL_KEYS = ("ball.m", "ball.r", "ball.hollow", "ball.J")


@dataclass(frozen=True)
class PlantEntry:
    name: str
    description: str
    factory: Callable      # factory(settings: dict[str, str], name: str, initial_inputs) -> Component
    input_kind: str        # "kinematic", "beam" or "force"


REGISTRY: dict[str, PlantEntry] = {}


def register(entry: PlantEntry) -> None:
    REGISTRY[entry.name] = entry


def parse_bool(key: str, text: str) -> bool:
    t = str(text).strip().lower()
    if t in ("1", "true", "yes", "on"):
        return True
    if t in ("0", "false", "no", "off"):
        return False
    raise ConfigurationError("plant", f"{key}={text!r}", variable=key, expected="true or false")


def parse_float(key: str, text) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        raise ConfigurationError("plant", f"{key}={text!r} is not a number", variable=key,
                                 expected="a number in SI units") from None


def ball_from_settings(settings: dict, default: M.Ball) -> M.Ball:
    m = parse_float("ball.m", settings.get("ball.m", default.m))
    r = parse_float("ball.r", settings.get("ball.r", default.r))
    hollow = parse_bool("ball.hollow", settings.get("ball.hollow", default.hollow))
    J = settings.get("ball.J", default.J_override)
    try:
        return M.Ball(m=m, r=r, hollow=hollow,
                      J_override=None if J is None else parse_float("ball.J", J))
    except ValueError as exc:
        raise ConfigurationError("plant", str(exc), variable="ball",
                                 expected="positive mass and radius") from None


def _check_keys(settings: dict, allowed: tuple[str, ...], plant: str) -> None:
    unknown = sorted(set(settings) - set(allowed))
    if unknown:
        raise ConfigurationError(plant, f"unknown setting '{unknown[0]}'", variable=unknown[0],
                                 expected="one of: " + ", ".join(allowed))


def _analytic(cls, ic_keys: tuple[str, ...], kind: str, default_ball=M.Ball()):
    extra = ("d",) if kind != "force" else ()
    allowed = BALL_KEYS + ("g", "substeps", "plate.half_u", "plate.half_v") + extra + ic_keys

    def factory(settings: dict, name: str = "plant", initial_inputs=None):
        _check_keys(settings, allowed, cls.name)
        ball = ball_from_settings(settings, default_ball)
        kw = {"ball": ball}
        if "g" in settings:
            kw["g"] = parse_float("g", settings["g"])
        if kind != "force":
            kw["d"] = parse_float("d", settings.get("d", 0.0))
        if "plate.half_u" in settings or "plate.half_v" in settings:
            hu = parse_float("plate.half_u", settings.get("plate.half_u", "inf"))
            hv = parse_float("plate.half_v", settings.get("plate.half_v", "inf"))
            kw["half_sizes"] = (hu,) if kind == "beam" else (hu, hv)
        model = cls(**kw)
        ic = {k: parse_float(k, settings[k]) for k in ic_keys if k in settings}
        sub = settings.get("substeps", 1)
        try:
            sub = int(sub)
        except ValueError:
            raise ConfigurationError(name, f"substeps={sub!r}", variable="substeps",
                                     expected="a positive integer") from None
        return ModelPlant(model, name=name, initial=ic, initial_inputs=initial_inputs,
                          substeps=sub)

    return factory


_PLATE_IC = ("u0", "v0", "u_dot0", "v_dot0")
for _cls, _ic, _desc in (
    (M.RentschFull, _PLATE_IC + ("omega_w0",), "Rentsch full model with spin (eq 3.50/3.51)"),
    (M.RentschReduced, _PLATE_IC, "Rentsch reduced model (eq 3.69), offset d"),
    (M.RentschLinear, _PLATE_IC, "linearised full model with the r*alpha'' term (eq 3.53/3.54)"),
    (M.RentschDoubleIntegrator, _PLATE_IC, "decoupled double integrators (eq 3.71)"),
):
    register(PlantEntry(_cls.name, _desc, _analytic(_cls, _ic, "kinematic"), "kinematic"))
for _cls, _desc in ((M.BeamNonlinear, "ball and beam, nonlinear (eq 3.12)"),
                    (M.BeamLinear, "ball and beam, linearised (eq 3.13)")):
    register(PlantEntry(_cls.name, _desc, _analytic(_cls, ("u0", "u_dot0"), "beam"), "beam"))
_KER_IC = _PLATE_IC + ("theta_x0", "theta_y0", "theta_x_dot0", "theta_y_dot0")
for _cls, _desc in ((M.KerCoupled, "Ker et al. coupled plant with plate inertia (eq 5-9)"),
                    (M.KerDecoupled, "Ker et al. decoupled plant (eq 10-11)")):
    register(PlantEntry(_cls.name, _desc, _analytic(_cls, _KER_IC, "force", M.ker.KER_BALL),
                        "force"))

# The lightweight plants as FMUs built from models/fmu (cosim.fmi): fmu:NAME
# (FMI 2.0 Co-Simulation), fmu3:NAME (FMI 3.0), fmu-me:NAME / fmu3-me:NAME (Model Exchange).
from cosim.plants.fmu_plants import BUILT as _FMU_BUILT, PREFIXES as _FMU_PREFIXES  # noqa: E402
from cosim.plants.fmu_plants import fmu_factory, is_fmu_plant  # noqa: E402
for _pre, (_ver, _kind) in _FMU_PREFIXES.items():
    for _m in _FMU_BUILT:
        register(PlantEntry(f"{_pre}:{_m}", f"'{_m}' as an FMU (FMI {_ver} {_kind}), built "
                            "from models/fmu", fmu_factory(f"{_pre}:{_m}"),
                            "force" if _m == "ker" else "kinematic"))


# The multibody plants (models/exudyn); Exudyn is imported only when one is built.
def _exudyn(factory_name: str):
    def factory(settings: dict, name: str = "plant", initial_inputs=None):
        from cosim.models import exudyn as X
        return getattr(X, factory_name)(settings, name=name, initial_inputs=initial_inputs)
    return factory


register(PlantEntry("exudyn", "multibody ball on Rentsch's gimbal plate (Exudyn): rolling "
                    "without slip, spin, prescribed plate motion", _exudyn("make_exudyn_plant"),
                    "kinematic"))
register(PlantEntry("exudyn-ker", "multibody ball on Ker's force-driven plate (Exudyn): plate "
                    "inertia, contact forces load the plate", _exudyn("make_exudyn_ker_plant"),
                    "force"))


def make_plant(plant: str, settings: dict | None = None, name: str = "plant",
               initial_inputs: dict | None = None):
    """Build the plant registered as ``plant`` with ``--set`` style settings."""
    entry = REGISTRY.get(plant)
    if entry is None and is_fmu_plant(plant):  # a user's own FMU: path/to/file.fmu
        return fmu_factory(plant)(dict(settings or {}), name, initial_inputs)
    if entry is None:
        raise ConfigurationError(name, f"unknown plant '{plant}'", variable="plant",
                                 expected="one of: " + ", ".join(REGISTRY))
    return entry.factory(dict(settings or {}), name, initial_inputs)


def parse_settings(pairs: list[str] | None) -> dict[str, str]:
    """``["ball.m=0.1", ...]`` -> dict; each flag holds exactly one KEY=VALUE."""
    out = {}
    for p in pairs or []:
        key, sep, value = p.partition("=")
        if not sep or not key.strip() or "," in value and "=" in value:
            raise ConfigurationError("plant", f"--set {p!r}", variable=key or p,
                                     expected="one KEY=VALUE per --set flag")
        out[key.strip()] = value.strip()
    return out
