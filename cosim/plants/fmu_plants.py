"""The ball-on-plate plants as FMUs: the glue between the plant registry and :mod:`cosim.fmi`.

Plant names: ``fmu:NAME`` (FMI 2.0 Co-Simulation), ``fmu3:NAME`` (FMI 3.0), ``fmu-me:NAME``
and ``fmu3-me:NAME`` (Model Exchange) for NAME in :data:`BUILT` -- every analytic plant:
full, reduced, linear, linear-di, beam, beam-linear, ker, ker-decoupled, ker-full (built
from ``models/fmu`` by :mod:`cosim.models.fmu.build`, each the C twin of its Python form), and
``path/to/any.fmu`` (or ``fmu:path``, ``fmu-me:path``, ...) for a user's own. What only a ball-on-plate plant means is added
here: the units of our signals checked against the FMU's declared units, ``substeps`` (the
RK4 sub-steps of the project's FMUs), and a ball off the plate named as
:class:`~cosim.models.plate.BallOffPlate` from the FMU's ``plate.half_u``/``plate.half_v``.

Settings are ``--set`` style text: the FMU's parameters, ``map:OURS`` entries (mapping),
``substeps``, ``contact.mu`` (the Coulomb coefficient, default 0.4, which every plant
takes: not an FMU variable, it is kept as the component's ``contact_mu`` for the run
summaries, against the demand |F_t| / F_n of the project's FMUs' outputs F_n, F_t) and
the run options :data:`ISOLATE` and :data:`STEP_TIMEOUT`.
"""

from __future__ import annotations

from pathlib import Path

from cosim.core.errors import ConfigurationError
from cosim.models.plate import BallOffPlate
from cosim.core.settings import parse_bool, parse_float, parse_int
from cosim.models.motion import extrapolate, kinematic_triples
from cosim.fmi import fmu
from cosim.fmi.archive import CS, ME, FMUFile
from cosim.fmi.instance import step_as_plant
from cosim.fmi.naming import split_settings
from cosim.models.contact import MU_DEFAULT, MU_KEY, parse_contact_mu

__all__ = ["SIGNAL_UNITS", "BUILT", "PREFIXES", "ISOLATE", "STEP_TIMEOUT", "is_fmu_plant",
           "make_fmu_plant", "fmu_factory", "check_units", "isolation_settings", "fmu_path",
           "fmu_paths"]

#: units of the scenario's signals (ours), as a unit name and base-unit exponents
SIGNAL_UNITS = {}
for _n in ("alpha", "beta", "theta_x", "theta_y"):
    SIGNAL_UNITS[_n] = ("rad", {})
    SIGNAL_UNITS[_n + "_dot"] = ("rad/s", {"s": -1})
    SIGNAL_UNITS[_n + "_ddot"] = ("rad/s2", {"s": -2})
for _n in ("u", "v", "x", "y"):
    SIGNAL_UNITS[_n] = ("m", {"m": 1})
    SIGNAL_UNITS[_n + "_dot"] = ("m/s", {"m": 1, "s": -1})
    SIGNAL_UNITS[_n + "_ddot"] = ("m/s2", {"m": 1, "s": -2})
for _n in ("omega_u", "omega_v", "omega_w"):
    SIGNAL_UNITS[_n] = ("rad/s", {"s": -1})
SIGNAL_UNITS["F1"] = SIGNAL_UNITS["F2"] = ("N", {"kg": 1, "m": 1, "s": -2})
SIGNAL_UNITS["F_n"] = SIGNAL_UNITS["F_t"] = SIGNAL_UNITS["F1"]   # the contact force

#: plant name -> (FMU model, settings it implies)
BUILT = {"full": ("full", {}), "reduced": ("reduced", {}),
         "linear": ("linear", {"r_term": "true"}), "linear-di": ("linear", {"r_term": "false"}),
         "beam": ("beam", {"linear": "false"}), "beam-linear": ("beam", {"linear": "true"}),
         "ker": ("ker", {"coupled": "true"}), "ker-decoupled": ("ker", {"coupled": "false"}),
         "ker-full": ("ker_full", {})}
#: prefix -> (FMI version, kind)
PREFIXES = {"fmu": ("2.0", CS), "fmu3": ("3.0", CS), "fmu-me": ("2.0", ME),
            "fmu3-me": ("3.0", ME)}
#: settings keys of the run options (true/false; seconds)
ISOLATE, STEP_TIMEOUT = "fmu:isolate", "fmu:step_timeout"
_SUBSTEP = "rk4.h_max"


def _exponents(base) -> dict:
    """Base-unit exponents of an fmpy BaseUnit, without rad (angles are dimensionless)."""
    return {k: getattr(base, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd")
            if getattr(base, k)}


def check_units(comp) -> None:
    """Refuse a port whose declared unit is not that of our signal of the same name."""
    f = comp.file
    for ours, var in comp.ports.variable.items():
        theirs = f.unit_of(var)
        if theirs is None or ours not in SIGNAL_UNITS:
            continue
        name, exps = SIGNAL_UNITS[ours]
        if theirs == name:
            continue
        unit = f.units.get(theirs)
        base = unit.baseUnit if unit is not None else None
        if base is not None and _exponents(base) == exps and base.factor == 1.0 \
                and base.offset == 0.0:
            continue
        raise ConfigurationError(comp.name, f"{f.path}: variable '{var.name}' is in "
                                 f"'{theirs}' but signal '{ours}' is in '{name}'",
                                 variable=var.name, expected=f"unit '{name}' (or one with the "
                                 "same base units and factor 1)")


def _off_plate(comp, t: float, message: str) -> None:
    """The FMU ended the simulation: a BallOffPlate where the ball is past a half-size."""
    plate = [(o, f"plate.half_{o}") for o in ("u", "v")
             if f"plate.half_{o}" in comp.file.variables and o in comp.outputs]
    if not plate:
        return
    y = comp.get_outputs()
    halves = comp.read([h for _, h in plate])
    for (o, _), half in zip(plate, halves):
        val = y[comp.outputs.index(o)]
        if not abs(val) < half * (1.0 - 1e-9):  # a located crossing sits on the edge
            raise BallOffPlate(comp.name, f"ball left the plate at {o}={val:.4f} m "
                               f"(FMU: {message})", variable=o, time=t,
                               expected=f"|{o}| <= {half:g} m")


def is_fmu_plant(plant: str) -> bool:
    prefix, sep, _ = plant.partition(":")
    return plant.endswith(".fmu") or (bool(sep) and prefix in PREFIXES)


def fmu_path(plant: str) -> str | None:
    """The FMU file the plant ``plant`` runs (built here, from the cache, for
    ``fmu:NAME``); None for a plant that is not an FMU."""
    if not is_fmu_plant(plant):
        return None
    prefix, sep, rest = plant.partition(":")
    target = rest if sep and prefix in PREFIXES else plant
    if target.endswith(".fmu"):
        return target
    from cosim.models.fmu.build import build
    return str(build(BUILT[target][0], PREFIXES[prefix][0]).path)


def fmu_paths(plants) -> dict:
    """``{plant: FMU file}`` of the FMU plants among ``plants`` (a summary's
    provenance)."""
    return {p: path for p in plants if (path := fmu_path(p)) is not None}


def isolation_settings(isolate: bool | None, step_timeout: float | None) -> dict:
    """The run options as settings (what the command line passes through)."""
    out = {}
    if isolate is not None:
        out[ISOLATE] = "true" if isolate else "false"
    if step_timeout is not None:
        out[STEP_TIMEOUT] = str(step_timeout)
    return out


def make_fmu_plant(plant: str, settings: dict | None = None, name: str = "plant",
                   initial_inputs: dict | None = None):
    """Build the FMU plant ``plant`` (see the module doc) from ``--set`` style settings."""
    from cosim.models.fmu.build import build
    starts, mapping = split_settings(dict(settings or {}))
    isolate = starts.pop(ISOLATE, None)
    if isolate is not None:
        isolate = parse_bool(ISOLATE, isolate, name)
    timeout = parse_float(STEP_TIMEOUT, starts.pop(STEP_TIMEOUT, 10.0), name)
    substeps = starts.pop("substeps", None)
    mu = parse_contact_mu(starts.pop(MU_KEY, MU_DEFAULT), name)
    if substeps is not None:
        substeps = parse_int("substeps", substeps, name)
    prefix, sep, rest = plant.partition(":")
    version, kind = PREFIXES.get(prefix, (None, None)) if sep else (None, None)
    target = rest if sep and prefix in PREFIXES else plant
    if target.endswith(".fmu"):
        path = Path(target)
        if version is not None:
            f = FMUFile(path, name)
            if f.version[0] != version[0]:
                raise ConfigurationError(name, f"{path} is an FMI {f.version} FMU, "
                                         f"'{prefix}:' names FMI {version}", variable="plant",
                                         expected="fmu:/fmu-me: for FMI 2.0, fmu3:/fmu3-me: "
                                         "for FMI 3.0, or the bare path")
    elif target in BUILT:
        model, implied = BUILT[target]
        path = build(model, version).path
        starts = {**implied, **starts}
    else:
        raise ConfigurationError(name, f"unknown FMU plant '{plant}'", variable="plant",
                                 expected="one of: " + ", ".join(
                                     f"{p}:{m}" for p in PREFIXES for m in BUILT)
                                 + ", or path/to/file.fmu")
    for k, v in (initial_inputs or {}).items():  # an input's start value, by our name
        starts[mapping.get(k, k)] = v
    if substeps is not None and _SUBSTEP not in FMUFile(path, name).variables:
        raise ConfigurationError(name, f"{path}: 'substeps' applies to the project's own "
                                 f"FMUs only (no {_SUBSTEP})", variable="substeps",
                                 expected="an FMU built from models/fmu")
    comp = fmu(path, name=name, mapping=mapping, settings=starts, isolate=isolate,
               step_timeout=timeout, kind=kind, input_motion=PlateMotion())
    check_units(comp)
    # the contact force F_n, F_t depends on the plate's acceleration of the instant, the
    # ball's state not: read at the step's end, with the plate motion the step
    # integrated, as ModelPlant reads it
    step_as_plant(comp)
    if substeps is not None:
        comp.on_setup = lambda h: {_SUBSTEP: h / substeps}
    comp.on_terminate = _off_plate
    comp.contact_mu = mu
    return comp


class PlateMotion:
    """The plate's motion inside a step, for a plant integrated by the master's side (a
    Model Exchange FMU): each held (angle, rate, acceleration) triple among its inputs,
    ``X``, ``X_dot``, ``X_ddot`` (cosim.models.motion.kinematic_triples), moves by
    :func:`cosim.models.motion.extrapolate`, the rule every kinematic plant uses; the other
    inputs are held."""

    def __init__(self, triples=None):
        self.triples = triples

    def bind(self, inputs) -> "PlateMotion":
        return PlateMotion(kinematic_triples(inputs))

    def __call__(self, w, tau: float):
        return extrapolate(w, self.triples, tau)


def fmu_factory(plant: str):
    """A registry factory for ``plant`` (the signature of cosim.plants' factories)."""
    def factory(settings: dict, name: str = "plant", initial_inputs=None):
        return make_fmu_plant(plant, settings, name, initial_inputs)
    return factory
