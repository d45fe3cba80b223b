"""Every plant by name, in one registry: analytic models, FMUs, multibody plants.

:func:`plant` builds a component from a registered name (``full``, ``exudyn``,
``fmu:reduced``, ...) or the path of a user's FMU, with settings as typed values or
their text. Adding a plant is one :func:`register` call here (or in the module that
provides it) and nothing else: the scenarios, ``simulate``, ``compare-models`` and the
CLI read the entry's ``input_kind`` and ``description``.

Settings common to the analytic models: ``ball.m`` (kg), ``ball.r`` (m), ``ball.hollow``
(true/false), ``ball.J`` (kg m^2, overrides the solid/hollow inertia), ``g`` (m/s^2),
``substeps`` (RK4 steps per tick); the initial state ``u0``, ``v0`` (m), ``u_dot0``,
``v_dot0`` (m/s) relative to the plate; the plate half-sizes ``plate.half_u``,
``plate.half_v`` (m). Kinematic models also take ``d`` (m, rotation-centre offset), the
full model ``omega_w0`` (rad/s, spin relative to the plate). Ker's plants take
``theta_x0``, ``theta_y0`` (rad), ``theta_x_dot0``, ``theta_y_dot0`` (rad/s); their plate
half-sizes default to Table 1 (0.192 m, 0.1515 m), the Rentsch plants' to an unbounded
plate. Every plant (analytic, FMU, Exudyn) takes ``contact.mu``, the Coulomb coefficient
of the ball's contact (default 0.4, ``inf``: never slides): ``exudyn-contact`` and
``exudyn-contact-ker`` slide with it, the others keep the ball rolling and expose it as
the component's ``contact_mu`` for the run summaries (friction demand |F_t| / F_n of
their outputs F_n, F_t against it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from cosim import models as M
from cosim.core.errors import ConfigurationError
from cosim.core.settings import check_keys, parse_bool, parse_float, parse_int
from cosim.models.ball import BALL_KEYS
from cosim.plants.analytic import ModelPlant

__all__ = ["plant", "register", "PlantEntry", "REGISTRY", "entry_for", "input_kind",
           "physical_plant"]


@dataclass(frozen=True)
class PlantEntry:
    """A registered plant.

    ``factory(settings, name, initial_inputs) -> Component`` builds it; ``input_kind``
    is ``"kinematic"`` (plate angles with derivatives), ``"beam"`` (one angle) or
    ``"force"`` (actuator forces F1, F2); ``needs_angle_derivatives`` is False for a
    model that an ideal actuator may drive with a held angle.

    What a comparison needs to know of a plant, declared here rather than read from its
    name: ``rank`` orders the rolling plants by the physics they keep (the default
    reference of ``compare-models`` is the highest-ranked one present); ``contact`` is
    True for a plant with unilateral contact (the ball may lift off and slide: the
    physical ball of its input kind); ``refine_key`` is the setting that sets its solver
    steps per tick and ``order`` its convergence order in them (the reference's error
    bar, by Richardson extrapolation); ``refine_key=None``: no such knob.
    """

    name: str
    description: str
    factory: Callable
    input_kind: str
    needs_angle_derivatives: bool = True
    rank: int = 0
    contact: bool = False
    refine_key: str | None = "substeps"
    order: int = 4

    @property
    def inputs(self) -> tuple[str, ...]:
        """The plant's inputs, known without building it."""
        from cosim.models.base import BEAM_INPUTS, FORCE_INPUTS, KINEMATIC_INPUTS
        return {"kinematic": KINEMATIC_INPUTS, "beam": BEAM_INPUTS,
                "force": FORCE_INPUTS}[self.input_kind]


REGISTRY: dict[str, PlantEntry] = {}


def register(entry: PlantEntry) -> PlantEntry:
    """Add ``entry`` to the registry (a later entry of the same name replaces it)."""
    REGISTRY[entry.name] = entry
    return entry


def is_file_plant(kind: str) -> bool:
    """Whether ``kind`` names a plant by its file: an FMU (``.fmu``, ``fmu:NAME``, ...)
    or an SSP system (``.ssp``, ``.ssd``)."""
    from cosim.plants.fmu_plants import is_fmu_plant
    from cosim.ssp.plant import is_ssp
    return is_fmu_plant(kind) or is_ssp(kind)


def entry_for(kind: str, component: str = "plant") -> PlantEntry | None:
    """The entry of ``kind``; None for a user's FMU or SSP path; refuses an unknown
    name."""
    entry = REGISTRY.get(kind)
    if entry is None and not is_file_plant(kind):
        raise ConfigurationError(component, f"unknown plant '{kind}'", variable="plant",
                                 expected="a path to an FMU or an SSP, or one of: "
                                 + ", ".join(REGISTRY))
    return entry


def input_kind(kind: str) -> str | None:
    """``"kinematic"``, ``"beam"`` or ``"force"`` for a registered plant; None for a
    user's FMU (its inputs are its own)."""
    entry = entry_for(kind)
    return None if entry is None else entry.input_kind


def physical_plant(kind: str) -> str | None:
    """The plant with unilateral contact (lift-off, slip) for plants of input kind
    ``kind`` (``"kinematic"``, ``"force"``), None where none is registered (the beam)."""
    return next((e.name for e in REGISTRY.values() if e.contact and e.input_kind == kind),
                None)


def plant(kind: str, settings: dict | None = None, *, name: str = "plant",
          mapping: dict | None = None, initial_inputs: dict | None = None):
    """Build a plant component by name.

    Parameters
    ----------
    kind : str
        A registered name (``full``, ``reduced``, ``linear``, ``linear-di``, ``beam``,
        ``beam-linear``, ``ker``, ``ker-decoupled``, ``exudyn``, ``exudyn-ker``,
        ``fmu:reduced``, ``fmu3-me:linear``, ...; see ``python -m cosim plants``) or the
        path of an FMU (``path/to/plant.fmu``).
    settings : dict, optional
        Parameters and initial state by their keys (see the module docstring), typed
        (``{"ball.m": 0.1, "ball.hollow": False}``) or as text (``{"ball.m": "0.1"}``).
        For an FMU: start values by the FMU's variable names.
    name : str
        Component name.
    mapping : dict, optional
        For an FMU whose variables are named otherwise: ``{ours: theirs}``.
    initial_inputs : dict, optional
        The inputs at t = 0 (the plate's initial angles and rates).

    Returns
    -------
    Component
        A plant (no feedthrough) with the registered model's inputs and outputs.

    Raises
    ------
    ConfigurationError
        for an unknown plant, an unknown setting or a value that is refused.

    Examples
    --------
    >>> import cosim
    >>> p = cosim.plant("full", {"ball.m": 0.1, "ball.hollow": False, "u0": 0.05})
    >>> p.inputs[:3], p.outputs[:2]
    (('alpha', 'alpha_dot', 'alpha_ddot'), ('u', 'v'))
    """
    settings = dict(settings or {})
    entry = entry_for(kind, name)
    from cosim.ssp.plant import is_ssp
    if entry is None and is_ssp(kind):
        return _ssp_plant(kind, settings, name, mapping, initial_inputs)
    if entry is None or kind.startswith(("fmu", "fmu3")) and ":" in kind:
        if mapping:
            from cosim.fmi.naming import MAP_PREFIX
            settings.update({MAP_PREFIX + k: v for k, v in mapping.items()})
        if entry is None:
            from cosim.plants.fmu_plants import fmu_factory
            return fmu_factory(kind)(settings, name, initial_inputs)
    elif mapping:
        raise ConfigurationError(name, f"plant '{kind}' takes no variable mapping",
                                 variable="mapping", expected="a mapping for FMU plants only")
    return entry.factory(settings, name, initial_inputs)


def _ssp_plant(path: str, settings: dict, name: str, mapping, initial_inputs):
    """An SSP system whose top-level connectors carry the plant's port names."""
    from cosim.plants.fmu_plants import ISOLATE, STEP_TIMEOUT
    from cosim.ssp.plant import SystemComponent
    if mapping:
        raise ConfigurationError(name, f"plant '{path}' takes no variable mapping",
                                 variable="mapping", expected="top-level connectors named "
                                 "as the plant's signals")
    isolate = settings.pop(ISOLATE, None)
    if isolate is not None:
        isolate = parse_bool(ISOLATE, isolate, name)
    timeout = parse_float(STEP_TIMEOUT, settings.pop(STEP_TIMEOUT, 10.0), name)
    return SystemComponent(path, name, settings, initial_inputs, isolate=isolate,
                           step_timeout=timeout)


def _analytic(cls, ic_keys: tuple[str, ...], kind: str, default_ball=M.Ball()):
    extra = ("d",) if kind != "force" else ()
    allowed = (BALL_KEYS + ("g", "substeps", "plate.half_u", "plate.half_v", "contact.mu")
               + extra + ic_keys)

    def factory(settings: dict, name: str = "plant", initial_inputs=None):
        check_keys(settings, allowed, name)
        kw = {"ball": M.Ball.from_settings(settings, default_ball, name)}
        if "g" in settings:
            kw["g"] = parse_float("g", settings["g"], name, finite=True)
        if kind != "force":
            kw["d"] = parse_float("d", settings.get("d", 0.0), name, finite=True)
        if "plate.half_u" in settings or "plate.half_v" in settings:
            hu = parse_float("plate.half_u", settings.get("plate.half_u", "inf"), name)
            hv = parse_float("plate.half_v", settings.get("plate.half_v", "inf"), name)
            kw["half_sizes"] = (hu,) if kind == "beam" else (hu, hv)
        model = cls(**kw)
        ic = {k: parse_float(k, settings[k], name, finite=True) for k in ic_keys
              if k in settings}
        return ModelPlant(model, name=name, initial=ic, initial_inputs=initial_inputs,
                          substeps=parse_int("substeps", settings.get("substeps", 1), name),
                          contact_mu=settings.get("contact.mu", M.contact.MU_DEFAULT))

    return factory


_PLATE_IC = ("u0", "v0", "u_dot0", "v_dot0")
for _cls, _ic, _desc in (
    (M.RentschFull, _PLATE_IC + ("omega_w0",), "Rentsch full model with spin (eq 3.50/3.51)"),
    (M.RentschReduced, _PLATE_IC, "Rentsch reduced model (eq 3.69), offset d"),
    (M.RentschLinear, _PLATE_IC, "linearised full model with the r*alpha'' term (eq 3.53/3.54)"),
    (M.RentschDoubleIntegrator, _PLATE_IC, "decoupled double integrators (eq 3.71)"),
):
    register(PlantEntry(_cls.name, _desc, _analytic(_cls, _ic, "kinematic"), "kinematic",
                        _cls.needs_angle_derivatives, rank=2 if _cls is M.RentschFull else 1))
for _cls, _desc in ((M.BeamNonlinear, "ball and beam, nonlinear (eq 3.12)"),
                    (M.BeamLinear, "ball and beam, linearised (eq 3.13)")):
    register(PlantEntry(_cls.name, _desc, _analytic(_cls, ("u0", "u_dot0"), "beam"), "beam",
                        _cls.needs_angle_derivatives, rank=2 if _cls is M.BeamNonlinear else 1))
_KER_IC = _PLATE_IC + ("theta_x0", "theta_y0", "theta_x_dot0", "theta_y_dot0")
for _cls, _desc in ((M.KerCoupled, "Ker et al. coupled plant with plate inertia (eq 5-9)"),
                    (M.KerDecoupled, "Ker et al. decoupled plant (eq 10-11)")):
    # Ker's coupled plant is the paper's own: the default reference without Exudyn
    register(PlantEntry(_cls.name, _desc, _analytic(_cls, _KER_IC, "force", M.KER_BALL),
                        "force", rank=2 if _cls is M.KerCoupled else 1))
register(PlantEntry("ker-full", "Ker's force-driven plate with the ball rolling r above it "
                    "(the radius terms of eq 5 kept; the physics of exudyn-ker)",
                    _analytic(M.KerFull, _KER_IC + ("omega_w0",), "force", M.KER_BALL),
                    "force", rank=1))


# The multibody plants (models/exudyn); Exudyn itself is imported only at set-up.
def _exudyn(factory_name: str, module: str = ""):
    def factory(settings: dict, name: str = "plant", initial_inputs=None):
        import importlib
        X = importlib.import_module("cosim.models.exudyn" + (f".{module}" if module else ""))
        return getattr(X, factory_name)(settings, name=name, initial_inputs=initial_inputs)
    return factory


#: Exudyn's generalized-alpha is second order in its steps per tick
_MULTIBODY = {"rank": 3, "refine_key": "solver.substeps", "order": 2}
register(PlantEntry("exudyn", "multibody ball on Rentsch's gimbal plate (Exudyn): rolling "
                    "without slip, spin, prescribed plate motion", _exudyn("make_exudyn_plant"),
                    "kinematic", **_MULTIBODY))
register(PlantEntry("exudyn-ker", "multibody ball on Ker's force-driven plate (Exudyn): plate "
                    "inertia, contact forces load the plate", _exudyn("make_exudyn_ker_plant"),
                    "force", **_MULTIBODY))
register(PlantEntry("exudyn-contact", "multibody ball on Rentsch's gimbal plate (Exudyn) with "
                    "unilateral contact: lift-off, flight, restitution, Coulomb friction, spin; "
                    "prescribed plate motion",
                    _exudyn("make_exudyn_contact_plant", "contact"), "kinematic",
                    contact=True, **_MULTIBODY))
register(PlantEntry("exudyn-contact-ker", "multibody ball on Ker's force-driven plate (Exudyn) "
                    "with unilateral contact, restitution and Coulomb friction",
                    _exudyn("make_exudyn_contact_ker_plant", "contact_ker"), "force",
                    contact=True, **_MULTIBODY))

# The lightweight plants as FMUs built from models/fmu: fmu:NAME (FMI 2.0
# Co-Simulation), fmu3:NAME (FMI 3.0), fmu-me:NAME / fmu3-me:NAME (Model Exchange).
from cosim.plants.fmu_plants import BUILT as _FMU_BUILT, PREFIXES as _FMU_PREFIXES  # noqa: E402
from cosim.plants.fmu_plants import fmu_factory as _fmu_factory  # noqa: E402

for _pre, (_ver, _kind) in _FMU_PREFIXES.items():
    for _m in _FMU_BUILT:
        _twin = REGISTRY[_m]  # the Python form the FMU is the C twin of
        register(PlantEntry(f"{_pre}:{_m}", f"'{_m}' as an FMU (FMI {_ver} {_kind}), built "
                            "from models/fmu", _fmu_factory(f"{_pre}:{_m}"),
                            _twin.input_kind, _twin.needs_angle_derivatives))
