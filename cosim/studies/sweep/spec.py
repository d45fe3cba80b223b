"""A sweep's SPEC: read, checked, and turned into points (see :mod:`cosim.studies.sweep`)."""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
import os
import tomllib
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from cosim.core.errors import ConfigurationError
from cosim.studies.scenarios import SERVO_KEYS as _SERVO_FIELDS

__all__ = ["SCENARIO_KEYS", "DISTRIBUTIONS", "Point", "SweepSpec", "load_spec", "key_kinds",
           "check_keys", "point_setup", "refuse", "is_number"]

#: scenario parameters a SPEC may sweep (besides the plant's settings and ``seed``)
SCENARIO_KEYS = ("servo.omega", "servo.zeta", "servo.accel_limit", "delay", "sensor.sigma",
                 "timing.jitter", "timing.latency", "timing.drop")
#: the controller's timing (cosim.Timing): jitter and latency in s, rounded to whole
#: ticks of 1 ms (a random draw lands between them), drop a probability
TIMING_KEYS = {"timing.jitter": "jitter", "timing.latency": "latency", "timing.drop": "drop"}
DISTRIBUTIONS = {"uniform": "[lo, hi], lo < hi", "normal": "[mean, std], std > 0",
                 "loguniform": "[lo, hi], 0 < lo < hi"}
_TOP_KEYS = ("scenario", "models", "reference", "seed", "samples", "stop_time", "grid",
             "random", "physical")
_BALL_KEYS = ("ball.m", "ball.r", "ball.hollow", "ball.J")


def refuse(message: str, variable: str, expected: str):
    return ConfigurationError("sweep", message, variable=variable, expected=expected)



@dataclass(frozen=True)
class Point:
    """One point of a sweep: its parameter values, sample index and noise seed."""
    index: int
    values: dict
    sample: int
    noise_seed: int


@dataclass(frozen=True)
class SweepSpec:
    """A checked SPEC (see the module doc); :func:`load_spec` makes one."""
    scenario: str
    models: tuple[str, ...]          # the reference first where compare-models puts it
    reference: str
    seed: int
    samples: int
    grid: dict                       # key -> list of values
    random: dict                     # key -> (distribution, a, b)
    stop_time: float | None
    source: dict = field(default_factory=dict)   # the SPEC as given
    physical: bool = False           # also the physical ball (unilateral contact)

    @property
    def keys(self) -> tuple[str, ...]:
        """The swept keys: the grid's, then the random table's, in SPEC order."""
        return tuple(self.grid) + tuple(self.random)

    def points(self) -> list[Point]:
        """Every point, grid points in the order of the Cartesian product (the first key
        slowest), each with its ``samples`` samples."""
        out = []
        combos = itertools.product(*self.grid.values()) if self.grid else [()]
        for g, combo in enumerate(combos):
            for sample in range(self.samples):
                values = dict(zip(self.grid, combo))
                if self.random:
                    # a generator per point: its draws do not depend on the other points
                    rng = np.random.default_rng(np.random.SeedSequence(
                        self.seed, spawn_key=(g, sample)))
                    for key, (dist, a, b) in self.random.items():
                        values[key] = _draw(rng, dist, a, b)
                noise = int(values.get("seed", self.seed)) + sample
                out.append(Point(len(out), values, sample, noise))
        return out


def _draw(rng, dist: str, a: float, b: float) -> float:
    if dist == "uniform":
        return float(rng.uniform(a, b))
    if dist == "normal":
        return float(rng.normal(a, b))
    return float(math.exp(rng.uniform(math.log(a), math.log(b))))


def is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _grid_values(key: str, values) -> list:
    """A grid list with one type: booleans, integers, numbers (ints made floats), text."""
    if not isinstance(values, list):
        raise refuse(f"grid key '{key}' is {values!r}, not a list", key,
                      "a list of values, e.g. [0.01, 0.02]")
    if not values:
        raise refuse(f"grid key '{key}' has no values", key, "a non-empty list")
    if all(isinstance(v, bool) for v in values):
        return list(values)
    if all(is_number(v) for v in values):
        if all(isinstance(v, int) for v in values):
            return list(values)
        return [float(v) for v in values]
    if all(isinstance(v, str) for v in values):
        return list(values)
    raise refuse(f"grid key '{key}' mixes or nests values: {values!r}", key,
                  "a list of numbers, of true/false or of strings")


def _distribution(key: str, spec) -> tuple[str, float, float]:
    expected = "one of " + "; ".join(f"{{ {d} = {w} }}" for d, w in DISTRIBUTIONS.items())
    if not isinstance(spec, Mapping) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        raise refuse(f"random key '{key}' = {spec!r}", key, expected)
    dist, args = next(iter(spec.items()))
    if not (isinstance(args, list) and len(args) == 2 and all(is_number(x) for x in args)
            and all(math.isfinite(x) for x in args)):
        raise refuse(f"random key '{key}': {dist} = {args!r}", key,
                      f"{dist} = {DISTRIBUTIONS[dist]}, two finite numbers")
    a, b = float(args[0]), float(args[1])
    ok = {"uniform": a < b, "normal": b > 0, "loguniform": 0 < a < b}[dist]
    if not ok:
        raise refuse(f"random key '{key}': {dist} = {args!r}", key,
                      f"{dist} = {DISTRIBUTIONS[dist]}")
    return dist, a, b


def _read(spec) -> dict:
    if isinstance(spec, (str, os.PathLike)):
        path = os.fspath(spec)
        try:
            with open(path, "rb") as fh:
                return tomllib.load(fh)
        except OSError as exc:
            raise refuse(f"cannot read {path}: {exc.strerror}", "SPEC",
                          "a readable TOML file") from None
        except tomllib.TOMLDecodeError as exc:
            raise refuse(f"{path} is not valid TOML: {exc}", "SPEC", "a TOML file") from None
    if isinstance(spec, Mapping):
        return copy.deepcopy(dict(spec))
    raise refuse(f"SPEC {spec!r}", "SPEC", "a path to a TOML file or the dict it reads to")


def load_spec(spec) -> SweepSpec:
    """Read and check a SPEC.

    Parameters
    ----------
    spec : str, os.PathLike, dict or SweepSpec
        A TOML file, the dict ``tomllib`` reads it to, or a checked SPEC (returned as is).

    Returns
    -------
    SweepSpec

    Raises
    ------
    ConfigurationError
        An unknown key (of the SPEC, or a swept key that is neither a setting of every
        model nor a parameter of the scenario), an empty grid, a bad distribution, an
        unknown scenario or model; the message names the key.

    Examples
    --------
    >>> s = load_spec({"scenario": "lqr-step", "models": ["linear"],
    ...                "grid": {"u0": [0.0, 0.05]}, "samples": 2})
    >>> s.models, len(s.points())
    (('full', 'linear'), 4)
    """
    if isinstance(spec, SweepSpec):
        return spec
    raw = _read(spec)
    from cosim.plants.registry import REGISTRY, is_file_plant
    from cosim.studies.compare import reference_for
    from cosim.studies.scenarios import SCENARIOS
    for k in raw:
        if k not in _TOP_KEYS:
            raise refuse(f"unknown SPEC key '{k}'", k, "one of: " + ", ".join(_TOP_KEYS))
    name = raw.get("scenario")
    if name not in SCENARIOS:
        raise refuse(f"unknown scenario {name!r}", "scenario",
                      "one of: " + ", ".join(SCENARIOS))
    scn = SCENARIOS[name]
    models = raw.get("models", list(scn.models))
    if isinstance(models, str):
        models = [models]
    if not isinstance(models, list) or not models or not all(isinstance(m, str) for m in models):
        raise refuse(f"models = {models!r}", "models", "a non-empty list of model names")
    reference = raw.get("reference")
    for m in models + ([reference] if reference is not None else []):
        if not isinstance(m, str) or (m not in REGISTRY and not is_file_plant(m)):
            raise refuse(f"unknown model {m!r}", "reference" if m is reference else "models",
                          "a path to an FMU or one of: " + ", ".join(REGISTRY))
    models = list(dict.fromkeys(models))
    reference = reference_for(scn, models, reference)
    if reference not in models:  # as compare-models: the reference runs first
        models.insert(0, reference)
    seed = raw.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise refuse(f"seed = {seed!r}", "seed", "a non-negative integer")
    samples = raw.get("samples", 1)
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
        raise refuse(f"samples = {samples!r}", "samples", "a positive integer")
    stop = raw.get("stop_time")
    if stop is not None and not (is_number(stop) and math.isfinite(stop) and stop > 0):
        raise refuse(f"stop_time = {stop!r}", "stop_time", "a positive time in s")
    grid_raw, random_raw = raw.get("grid", {}), raw.get("random", {})
    for table, value in (("grid", grid_raw), ("random", random_raw)):
        if not isinstance(value, Mapping):
            raise refuse(f"{table} = {value!r}", table, f"a [{table}] table")
    grid = {k: _grid_values(k, v) for k, v in grid_raw.items()}
    random = {k: _distribution(k, v) for k, v in random_raw.items()}
    if not grid and not random:
        raise refuse("the grid is empty and there is no [random] table", "grid",
                      "at least one swept key in [grid] or [random]")
    for k in grid:
        if k in random:
            raise refuse(f"key '{k}' is both in [grid] and in [random]", k, "one of them")
    if "seed" in random:
        raise refuse("key 'seed' is drawn at random", "seed",
                      "noise seeds as a [grid] list of integers")
    if "seed" in grid and not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                                  for v in grid["seed"]):
        raise refuse(f"grid key 'seed' = {grid['seed']!r}", "seed",
                      "a list of non-negative integers")
    physical = raw.get("physical", False)
    if not isinstance(physical, bool):
        raise refuse(f"physical = {physical!r}", "physical", "true or false")
    out = SweepSpec(name, tuple(models), reference, seed, samples, grid, random,
                    None if stop is None else float(stop), raw, physical)
    check_keys(out)
    return out


def key_kinds(spec: SweepSpec) -> dict:
    """Each swept key's kind and whether it redesigns the controller, as the scenario
    decides (written into summary.json)."""
    from cosim.studies.scenarios import SCENARIOS
    scn = SCENARIOS[spec.scenario]
    kinds = {}
    for k in spec.keys:
        if k == "seed":
            kinds[k] = {"kind": "noise seed", "redesigns_controller": False,
                        "note": "the run's noise seed is this plus the sample index"}
        elif k in _SERVO_FIELDS:
            kinds[k] = {"kind": "scenario", "redesigns_controller": False,
                        "note": f"plate servo ServoParams.{_SERVO_FIELDS[k]}; the controller "
                                "is designed without the servo"}
        elif k == "sensor.sigma":
            kinds[k] = {"kind": "scenario", "redesigns_controller": False,
                        "note": "camera noise standard deviation (m); the estimator is "
                                "designed without it"}
        elif k in TIMING_KEYS:
            kinds[k] = {"kind": "scenario", "redesigns_controller": False,
                        "note": f"the controller's timing ({TIMING_KEYS[k]}; cosim.Timing); "
                                "the controller is designed for exact sampling"}
        elif k == "delay":
            if scn.controller.get("kind") == "rentsch-4.5":
                kinds[k] = {"kind": "scenario", "redesigns_controller": True,
                            "note": "Rentsch §4.5: the controller is designed for the "
                                    "delay tau between image and angle (s)"}
            else:
                kinds[k] = {"kind": "scenario", "redesigns_controller": False,
                            "note": "actuation delay controller -> servo (s); the "
                                    "controller is not redesigned"}
        elif k in _BALL_KEYS and scn.family == "robot":
            kinds[k] = {"kind": "plant", "redesigns_controller": True,
                        "note": "the scenario designs its controller for the ball"}
        else:
            what = {"robot": "the controller is not redesigned",
                    "ker": "Ker's backstepping gains are fixed",
                    "open-loop": "open loop, no controller"}.get(scn.family, "")
            kinds[k] = {"kind": "plant", "redesigns_controller": False, "note": what}
    return kinds


def check_keys(spec: SweepSpec) -> None:
    """Refuse a scenario parameter the scenario lacks, and a plant key a model lacks
    (by building each model once at a probe point before anything runs)."""
    from cosim.studies.scenarios import SCENARIOS
    from cosim.studies.systems import build
    scn = SCENARIOS[spec.scenario]
    for k in spec.keys:
        if k in _SERVO_FIELDS and scn.family != "robot":
            raise refuse(f"scenario '{scn.name}' has no plate servo", k,
                          "a robot scenario (the plate driven by angles through the servo)")
        if k == "delay" and not (scn.controller.get("kind") == "rentsch-4.5"
                                 or scn.actuation_delay > 0):
            raise refuse(f"scenario '{scn.name}' has no actuation delay", k,
                          "a scenario with one (rentsch-async)")
        if k in TIMING_KEYS and scn.family == "open-loop":
            raise refuse(f"scenario '{scn.name}' is open loop: no controller to time", k,
                         "a closed-loop scenario")
        if k == "sensor.sigma" and not (scn.sensor and "sigma" in scn.sensor):
            raise refuse(f"scenario '{scn.name}' has no noisy camera", k,
                          "a scenario with a camera (rentsch-sync, rentsch-async, "
                          "rentsch-circle)")
    probe = {}
    for k, values in spec.grid.items():
        probe[k] = values[0]
    for k, (dist, a, b) in spec.random.items():
        probe[k] = {"uniform": 0.5 * (a + b), "normal": a,
                    "loguniform": math.sqrt(a * b)}[dist]
    scn_p, settings = point_setup(spec, probe)
    plant_keys = set(settings)
    for m in spec.models:
        try:
            build(scn_p, m, settings, seed=spec.seed)
        except ConfigurationError as exc:
            if exc.variable in plant_keys and "unknown" in exc.detail:
                raise refuse(f"unknown key '{exc.variable}': not a setting of model '{m}' "
                              "nor a parameter of the scenario", exc.variable,
                              "seed, " + ", ".join(SCENARIO_KEYS) + " or one of the "
                              f"model's settings: {exc.expected}") from None
            raise


def _setting_text(value) -> str:
    """A plant setting as ``--set`` would give it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def point_setup(spec: SweepSpec, values: dict):
    """(scenario with this point's parameters, plant settings) for ``values``."""
    from cosim.studies.scenarios import SCENARIOS
    scn = SCENARIOS[spec.scenario]
    changes: dict[str, Any] = {}
    if spec.stop_time is not None:
        changes["stop_time"] = spec.stop_time
    servo = {_SERVO_FIELDS[k]: float(v) for k, v in values.items() if k in _SERVO_FIELDS}
    if servo:
        changes["servo"] = {**scn.servo, **servo}
    if "delay" in values:
        if scn.controller.get("kind") == "rentsch-4.5":
            changes["controller"] = {**scn.controller, "tau": float(values["delay"])}
        else:
            changes["actuation_delay"] = float(values["delay"])
    if "sensor.sigma" in values:
        changes["sensor"] = {**scn.sensor, "sigma": float(values["sensor.sigma"])}
    timing = {TIMING_KEYS[k]: (float(v) if k == "timing.drop" else round(float(v), 3))
              for k, v in values.items() if k in TIMING_KEYS}
    if timing:
        changes["timing"] = {**(scn.timing or {}), **timing}
    settings = {k: _setting_text(v) for k, v in values.items()
                if k != "seed" and k not in SCENARIO_KEYS}
    return (dataclasses.replace(scn, **changes) if changes else scn), settings
