"""``sweep``: one scenario on several models over a grid and random draws of parameters.

A SPEC (a TOML file, or the dict it reads to) names a scenario, the models and the
parameters to vary::

    scenario = "rentsch-lqr-sine"
    models = ["full", "linear"]      # the reference as in compare-models unless reference = "..."
    seed = 7                         # seeds the random draws and the noise
    samples = 3                      # random draws per grid point
    stop_time = 2.0                  # optional: a shorter run than the scenario's (s)
    physical = true                  # optional: also the physical ball (default false)
    [grid]                           # lists: Cartesian product
    "ball.hollow" = [true, false]
    "u0" = [0.0, 0.05]
    [random]                         # uniform, loguniform = [lo, hi]; normal = [mean, std]
    "ball.r" = { uniform = [0.015, 0.03] }

Keys are the plant's ``--set`` keys, ``seed`` (the noise seed, swept) and the scenario's
parameters ``servo.omega`` (rad/s), ``servo.zeta``, ``servo.accel_limit`` (rad/s^2),
``delay`` (s, the actuation delay where the scenario has one) and ``sensor.sigma`` (m).

A point is its parameter values and its sample index. Its noise seed is its ``seed``
(swept, else the SPEC's) plus the sample index, so sample 0 of a point is what
``python -m cosim run`` / ``compare-models --seed SEED`` give with the same settings, and
every grid point of one sample shares its noise (common random numbers). The random
draws of a point come from a generator seeded by the SPEC's seed, the grid point's index
and the sample index: the same SPEC gives the same points and the same numbers, wherever
they run. Each point runs the scenario on every model and measures it against the
reference model as compare-models does (:mod:`cosim.studies.deviation`).

A run that fails (a refused parameter value, a failed step, the ball off the plate, a
crashed plant process, a lost worker) is a row with ``status = "failed"`` and its
``error``; the sweep goes on. Plants with compiled code (FMUs, Exudyn) run in an
isolated child process (:func:`cosim.studies.engine.isolated`), so that a crash takes
one run down, after one retry, not the worker.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import itertools
import math
import os
import time
import tomllib
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from cosim.core.artifacts import commit, file_sha256, versions, write_json
from cosim.core.errors import ConfigurationError, CosimError
from cosim.plants.fmu_plants import fmu_paths
from cosim.studies.engine import Engine, PlantCrash, isolated, resolve_jobs
from cosim.studies.scenarios import SERVO_KEYS as _SERVO_FIELDS

__all__ = ["sweep", "SweepResult", "SweepSpec", "Point", "load_spec", "SCENARIO_KEYS",
           "METRICS", "DISTRIBUTIONS"]

#: scenario parameters a SPEC may sweep (besides the plant's settings and ``seed``)
SCENARIO_KEYS = ("servo.omega", "servo.zeta", "servo.accel_limit", "delay", "sensor.sigma")
DISTRIBUTIONS = {"uniform": "[lo, hi], lo < hi", "normal": "[mean, std], std > 0",
                 "loguniform": "[lo, hi], 0 < lo < hi"}
_TOP_KEYS = ("scenario", "models", "reference", "seed", "samples", "stop_time", "grid",
             "random", "physical")
#: the metric columns, as compare-models names them; those a compare row lacks stay empty
METRICS = ("max_dev_m", "window_start_s", "window_end_s", "rms_dev_m", "final_dev_m",
           "physical_max_dev_m", "physical_window_start_s", "physical_window_end_s",
           "final_error_m", "max_abs_angle_rad",
           "t_end_s", "settling_time_s", "max_error_after_2s_m", "rms_error_m",
           "reference_uncertainty_m", "min_normal_force_n", "max_friction_demand",
           "contact_lost_at_s", "slip_at_s")
_TAIL = ("wall_s", "status", "status_at_s", "error")
_BALL_KEYS = ("ball.m", "ball.r", "ball.hollow", "ball.J")


def _refuse(message: str, variable: str, expected: str):
    return ConfigurationError("sweep", message, variable=variable, expected=expected)


# --- the SPEC ---------------------------------------------------------------------------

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


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _grid_values(key: str, values) -> list:
    """A grid list with one type: booleans, integers, numbers (ints made floats), text."""
    if not isinstance(values, list):
        raise _refuse(f"grid key '{key}' is {values!r}, not a list", key,
                      "a list of values, e.g. [0.01, 0.02]")
    if not values:
        raise _refuse(f"grid key '{key}' has no values", key, "a non-empty list")
    if all(isinstance(v, bool) for v in values):
        return list(values)
    if all(_is_number(v) for v in values):
        if all(isinstance(v, int) for v in values):
            return list(values)
        return [float(v) for v in values]
    if all(isinstance(v, str) for v in values):
        return list(values)
    raise _refuse(f"grid key '{key}' mixes or nests values: {values!r}", key,
                  "a list of numbers, of true/false or of strings")


def _distribution(key: str, spec) -> tuple[str, float, float]:
    expected = "one of " + "; ".join(f"{{ {d} = {w} }}" for d, w in DISTRIBUTIONS.items())
    if not isinstance(spec, Mapping) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        raise _refuse(f"random key '{key}' = {spec!r}", key, expected)
    dist, args = next(iter(spec.items()))
    if not (isinstance(args, list) and len(args) == 2 and all(_is_number(x) for x in args)
            and all(math.isfinite(x) for x in args)):
        raise _refuse(f"random key '{key}': {dist} = {args!r}", key,
                      f"{dist} = {DISTRIBUTIONS[dist]}, two finite numbers")
    a, b = float(args[0]), float(args[1])
    ok = {"uniform": a < b, "normal": b > 0, "loguniform": 0 < a < b}[dist]
    if not ok:
        raise _refuse(f"random key '{key}': {dist} = {args!r}", key,
                      f"{dist} = {DISTRIBUTIONS[dist]}")
    return dist, a, b


def _read(spec) -> dict:
    if isinstance(spec, (str, os.PathLike)):
        path = os.fspath(spec)
        try:
            with open(path, "rb") as fh:
                return tomllib.load(fh)
        except OSError as exc:
            raise _refuse(f"cannot read {path}: {exc.strerror}", "SPEC",
                          "a readable TOML file") from None
        except tomllib.TOMLDecodeError as exc:
            raise _refuse(f"{path} is not valid TOML: {exc}", "SPEC", "a TOML file") from None
    if isinstance(spec, Mapping):
        return copy.deepcopy(dict(spec))
    raise _refuse(f"SPEC {spec!r}", "SPEC", "a path to a TOML file or the dict it reads to")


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
            raise _refuse(f"unknown SPEC key '{k}'", k, "one of: " + ", ".join(_TOP_KEYS))
    name = raw.get("scenario")
    if name not in SCENARIOS:
        raise _refuse(f"unknown scenario {name!r}", "scenario",
                      "one of: " + ", ".join(SCENARIOS))
    scn = SCENARIOS[name]
    models = raw.get("models", list(scn.models))
    if isinstance(models, str):
        models = [models]
    if not isinstance(models, list) or not models or not all(isinstance(m, str) for m in models):
        raise _refuse(f"models = {models!r}", "models", "a non-empty list of model names")
    reference = raw.get("reference")
    for m in models + ([reference] if reference is not None else []):
        if not isinstance(m, str) or (m not in REGISTRY and not is_file_plant(m)):
            raise _refuse(f"unknown model {m!r}", "reference" if m is reference else "models",
                          "a path to an FMU or one of: " + ", ".join(REGISTRY))
    models = list(dict.fromkeys(models))
    reference = reference_for(scn, models, reference)
    if reference not in models:  # as compare-models: the reference runs first
        models.insert(0, reference)
    seed = raw.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise _refuse(f"seed = {seed!r}", "seed", "a non-negative integer")
    samples = raw.get("samples", 1)
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
        raise _refuse(f"samples = {samples!r}", "samples", "a positive integer")
    stop = raw.get("stop_time")
    if stop is not None and not (_is_number(stop) and math.isfinite(stop) and stop > 0):
        raise _refuse(f"stop_time = {stop!r}", "stop_time", "a positive time in s")
    grid_raw, random_raw = raw.get("grid", {}), raw.get("random", {})
    for table, value in (("grid", grid_raw), ("random", random_raw)):
        if not isinstance(value, Mapping):
            raise _refuse(f"{table} = {value!r}", table, f"a [{table}] table")
    grid = {k: _grid_values(k, v) for k, v in grid_raw.items()}
    random = {k: _distribution(k, v) for k, v in random_raw.items()}
    if not grid and not random:
        raise _refuse("the grid is empty and there is no [random] table", "grid",
                      "at least one swept key in [grid] or [random]")
    for k in grid:
        if k in random:
            raise _refuse(f"key '{k}' is both in [grid] and in [random]", k, "one of them")
    if "seed" in random:
        raise _refuse("key 'seed' is drawn at random", "seed",
                      "noise seeds as a [grid] list of integers")
    if "seed" in grid and not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                                  for v in grid["seed"]):
        raise _refuse(f"grid key 'seed' = {grid['seed']!r}", "seed",
                      "a list of non-negative integers")
    physical = raw.get("physical", False)
    if not isinstance(physical, bool):
        raise _refuse(f"physical = {physical!r}", "physical", "true or false")
    out = SweepSpec(name, tuple(models), reference, seed, samples, grid, random,
                    None if stop is None else float(stop), raw, physical)
    _check_keys(out)
    return out


def _key_kinds(spec: SweepSpec) -> dict:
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


def _check_keys(spec: SweepSpec) -> None:
    """Refuse a scenario parameter the scenario lacks, and a plant key a model lacks
    (by building each model once at a probe point before anything runs)."""
    from cosim.studies.scenarios import SCENARIOS, build
    scn = SCENARIOS[spec.scenario]
    for k in spec.keys:
        if k in _SERVO_FIELDS and scn.family != "robot":
            raise _refuse(f"scenario '{scn.name}' has no plate servo", k,
                          "a robot scenario (the plate driven by angles through the servo)")
        if k == "delay" and not (scn.controller.get("kind") == "rentsch-4.5"
                                 or scn.actuation_delay > 0):
            raise _refuse(f"scenario '{scn.name}' has no actuation delay", k,
                          "a scenario with one (rentsch-async)")
        if k == "sensor.sigma" and not (scn.sensor and "sigma" in scn.sensor):
            raise _refuse(f"scenario '{scn.name}' has no noisy camera", k,
                          "a scenario with a camera (rentsch-sync, rentsch-async, "
                          "rentsch-circle)")
    probe = {}
    for k, values in spec.grid.items():
        probe[k] = values[0]
    for k, (dist, a, b) in spec.random.items():
        probe[k] = {"uniform": 0.5 * (a + b), "normal": a,
                    "loguniform": math.sqrt(a * b)}[dist]
    scn_p, settings = _point_setup(spec, probe)
    plant_keys = set(settings)
    for m in spec.models:
        try:
            build(scn_p, m, settings, seed=spec.seed)
        except ConfigurationError as exc:
            if exc.variable in plant_keys and "unknown" in exc.detail:
                raise _refuse(f"unknown key '{exc.variable}': not a setting of model '{m}' "
                              "nor a parameter of the scenario", exc.variable,
                              "seed, " + ", ".join(SCENARIO_KEYS) + " or one of the "
                              f"model's settings: {exc.expected}") from None
            raise


def _setting_text(value) -> str:
    """A plant setting as ``--set`` would give it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def _point_setup(spec: SweepSpec, values: dict):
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
    settings = {k: _setting_text(v) for k, v in values.items()
                if k != "seed" and k not in SCENARIO_KEYS}
    return (dataclasses.replace(scn, **changes) if changes else scn), settings


# --- the job of one point (runs on a worker) --------------------------------------------

def _one_line(exc: BaseException) -> str:
    text = str(exc) if isinstance(exc, CosimError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())


def _run_model(scn, model: str, settings: dict, seed: int) -> dict:
    """One run of ``scn`` (with this point's parameters) on ``model``, as compare-models
    runs it (:func:`cosim.studies.cases.run_case`); every failure is data."""
    from cosim.studies.cases import run_case
    t0 = time.perf_counter()
    try:
        case = run_case(scn, model, settings, seed)
    except Exception as exc:  # a plant's own bug while it is built
        return _failed_case(_one_line(exc), getattr(exc, "time", None), t0)
    data, at = case["data"], case["status_at_s"]
    if case["error"] is not None and at is None and data is not None and len(data["time"]):
        at = float(data["time"][-1])
    return {**case, "status_at_s": at,
            "error": None if case["error"] is None else " ".join(case["error"].split())}


def _failed_case(error: str, at, t0: float) -> dict:
    return {"data": None, "error": error, "status": "failed", "status_at_s": at,
            "ended": "failed", "ended_at_s": at, "contact": {},
            "wall_s": time.perf_counter() - t0, "exit_code": 1}


def _guarded(model: str, fn, *args) -> dict:
    """``fn(*args)``, in an isolated child for a plant with compiled code."""
    if not _needs_isolation(model):
        return fn(*args)
    t0 = time.perf_counter()
    try:
        return isolated(fn, *args)
    except PlantCrash as exc:
        return _failed_case(f"model '{model}': {_one_line(exc)}", None, t0)


def _needs_isolation(model: str) -> bool:
    """Plants with compiled code can crash the process: FMUs and the Exudyn plants."""
    from cosim.plants.fmu_plants import is_fmu_plant
    return is_fmu_plant(model) or model.startswith("exudyn")


def _cell_value(v):
    if v is None or isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, float, np.integer, np.floating)):
        return float(v)
    return str(v)


def _point_job(task) -> list[dict]:
    """Runs on a worker: every model of one point (and the physical ball, where the SPEC
    asks for it), then each measured against the reference as compare-models measures it
    (:func:`cosim.studies.compare.second_round` and ``scenario_block``, without the
    reference's error bar). Returns one dict per model (metrics, wall_s, status,
    status_at_s, error)."""
    from cosim.studies.compare import physical_for, run_job, scenario_block, second_round
    scn, models, reference, settings, seed, physical = task
    phys = physical_for(scn, reference) if physical else None
    out_a = {}
    for m in list(models) + ([phys] if phys is not None and phys not in models else []):
        out_a[(scn.name, m)] = _guarded(m, _run_model, scn, m, settings, seed)
    jobs = second_round(scn, reference, list(models), phys, out_a, settings, seed,
                        refine=False)
    out_b = {k: _guarded(job[1][1], run_job, job) for k, job in jobs.items()}
    try:
        block, _ = scenario_block(scn, reference, list(models), phys, out_a, out_b)
    except Exception as exc:
        block = {"status": "failed", "error": f"metrics: {_one_line(exc)}", "models": {}}
    ref = out_a[(scn.name, reference)]
    out = []
    for m in models:
        case = out_a[(scn.name, m)]
        r = block["models"].get(m, {})
        row = dict.fromkeys(METRICS)
        row.update({k: _cell_value(v) for k, v in r.items() if k in METRICS})
        for name, key in (("window", "window_s"), ("physical_window", "physical_window_s")):
            if r.get(key) is not None:
                row[f"{name}_start_s"], row[f"{name}_end_s"] = map(float, r[key])
        row["reference_uncertainty_m"] = None  # sweeps make no refined reference run
        error, at, status = case["error"], case["status_at_s"], case["status"]
        if m != reference and ref["status"] == "failed" and ref["error"]:
            error, at = f"reference '{reference}' failed: {ref['error']}", ref["status_at_s"]
            status = "failed"
        elif block["status"] != "ok" and not error:
            error = block["error"]
        elif r.get("error") and not error:  # e.g. its run on the reference's motion
            error, status = r["error"], r.get("status", status)
        row.update({"wall_s": case["wall_s"], "status": status,
                    "status_at_s": at if error is not None or status != "ok" else None,
                    "error": error})
        out.append(row)
    return out


# --- the result -------------------------------------------------------------------------

def _cell(v) -> str:
    """A CSV cell that reads back to the same value (floats by repr)."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return " ".join(str(v).split()) if isinstance(v, str) else str(v)


def _columns(spec: SweepSpec) -> tuple[str, ...]:
    return spec.keys + ("sample", "noise_seed", "model") + METRICS + _TAIL


@dataclass
class SweepResult:
    """The rows of a sweep, one per point and model, and its summary.

    Attributes
    ----------
    rows : list of dict
        Keyed by :attr:`columns`: the swept keys, ``sample``, ``noise_seed``, ``model``,
        the metrics (:data:`METRICS`; None where a run has none), ``wall_s`` (the run's
        own seconds), ``status`` (ok, failed, off-plate, contact-lost, slip), ``status_at_s``, ``error``.
    columns : tuple of str
    summary : dict
        What summary.json holds: the SPEC, provenance, the engine, counts and per-model
        statistics.
    """
    rows: list
    columns: tuple
    summary: dict

    def column(self, name: str) -> list:
        """The values of column ``name``, row by row."""
        if name not in self.columns:
            raise ConfigurationError("sweep", f"no column '{name}'", variable=name,
                                     expected="one of: " + ", ".join(self.columns))
        return [r[name] for r in self.rows]

    def write(self, out_dir: str, plot: bool = True) -> list[str]:
        """Write DIR/results.csv, DIR/results.parquet, DIR/summary.json and, with
        ``plot``, DIR/<key>.png (each metric against each swept key, one colour a model)
        and, for two swept keys, DIR/map_<model>.png (max_dev_m with the tolerance
        contour). Returns the paths written."""
        os.makedirs(out_dir, exist_ok=True)
        paths = [_write_csv(os.path.join(out_dir, "results.csv"), self.columns, self.rows),
                 _write_parquet(os.path.join(out_dir, "results.parquet"), self.columns,
                                self.rows, self.summary["column_types"])]
        if plot:
            paths += _plots(out_dir, self)
        path = os.path.join(out_dir, "summary.json")
        write_json(path, {**self.summary, "files": [os.path.basename(p) for p in
                                                   paths + [path]]})
        return paths + [path]


def _write_csv(path, columns, rows) -> str:
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        w.writerows([_cell(r[c]) for c in columns] for r in rows)
    os.replace(tmp, path)  # a reader never sees half a file
    return path


def _write_parquet(path, columns, rows, types) -> str:
    import pyarrow as pa
    import pyarrow.parquet as pq
    pa_type = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(),
               "str": pa.string()}
    schema = pa.schema([(c, pa_type[types[c]]) for c in columns])
    table = pa.Table.from_pylist([{c: r[c] for c in columns} for r in rows], schema=schema)
    pq.write_table(table, path)
    return path


def _column_types(spec: SweepSpec) -> dict:
    types = {}
    for k, values in spec.grid.items():
        v = values[0]
        types[k] = ("bool" if isinstance(v, bool) else "int" if isinstance(v, int)
                    else "float" if isinstance(v, float) else "str")
    types.update({k: "float" for k in spec.random})
    types.update({"sample": "int", "noise_seed": "int", "model": "str", "status": "str",
                  "error": "str", "wall_s": "float", "status_at_s": "float"})
    types.update({m: "float" for m in METRICS})
    return types


# --- the sweep --------------------------------------------------------------------------

def _point_key(keys, values: dict, sample) -> tuple:
    return tuple(_cell(values[k]) for k in keys) + (str(sample),)


def _read_done(path: str, spec: SweepSpec, points: list[Point]) -> dict:
    """--resume: the rows of results.csv by point index, for the points of this SPEC
    whose every model has its row (a point cut off half-way runs again)."""
    columns = _columns(spec)
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            return {}
        if tuple(header) != columns:
            raise _refuse(f"{path} has the columns of another SPEC", "--resume",
                          "the results.csv this SPEC wrote, or a run without --resume")
        found: dict[tuple, dict] = {}
        nk = len(spec.keys)
        for cells in reader:
            if len(cells) != len(columns):  # a line cut off by an interrupted write
                continue
            rec = dict(zip(columns, cells))
            found.setdefault(tuple(cells[:nk]) + (rec["sample"],), {})[rec["model"]] = rec
    done = {}
    for p in points:
        recs = found.get(_point_key(spec.keys, p.values, p.sample))
        if recs is None or any(m not in recs for m in spec.models):
            continue
        rows = []
        for m in spec.models:
            rec = recs[m]
            row = {**p.values, "sample": p.sample, "noise_seed": p.noise_seed, "model": m}
            for c in METRICS + ("wall_s", "status_at_s"):
                row[c] = float(rec[c]) if rec[c] != "" else None
            row["status"] = rec["status"]
            row["error"] = rec["error"] or None
            rows.append(row)
        done[p.index] = rows
    return done


def _statistics(spec: SweepSpec, rows: list, tol: float) -> dict:
    per = {}
    for m in spec.models:
        mine = [r for r in rows if r["model"] == m]
        ok = [r for r in mine if r["error"] is None]  # slid or lifted off: still measured
        block = {"runs": len(mine), "failed": len(mine) - len(ok),
                 "run_wall_s_mean": float(np.mean([r["wall_s"] for r in mine
                                                   if r["wall_s"] is not None]))
                 if mine else None}
        for metric in METRICS:
            vals = [r[metric] for r in ok if isinstance(r[metric], float)
                    and math.isfinite(r[metric])]
            if vals:
                block[metric] = {"min": min(vals), "median": float(np.median(vals)),
                                 "max": max(vals)}
        devs = [r["max_dev_m"] for r in ok if r["max_dev_m"] is not None]
        if m != spec.reference and devs:
            block["fraction_within_tol"] = float(np.mean([d <= tol for d in devs]))
        per[m] = block
    return per


def sweep(spec, out_dir: str | None = None, *, scheduler: str | None = None, jobs: int = 1,
          resume: bool = False, tol: float = 1e-3, progress: bool = True,
          plot: bool = True) -> SweepResult:
    """Run a parameter sweep of one scenario on several models.

    Parameters
    ----------
    spec : str, os.PathLike, dict or SweepSpec
        The SPEC (see the module doc): a TOML file or the dict it reads to.
    out_dir : str or None
        Where to write results.csv (row by row as points finish, so that ``resume``
        can pick up an interrupted sweep), results.parquet, summary.json and the plots.
        None: write nothing (call :meth:`SweepResult.write` later).
    scheduler : str or None
        Address of a Dask scheduler (``tcp://HOST:8786``) or its scheduler file: every
        run goes to its workers. None: this machine, with ``jobs`` workers.
    jobs : int
        Local worker processes (default 1: this process, no Dask; 0: every core).
    resume : bool
        Skip the points whose rows ``out_dir``/results.csv already holds.
    tol : float
        Tolerance in m for ``fraction_within_tol`` and the contour of the maps.
    progress : bool
        Show a progress bar with the rate and the time left.
    plot : bool
        Write the plots (with ``out_dir``).

    Returns
    -------
    SweepResult
        One row per point and model, in point order (the reference model included).

    Raises
    ------
    ConfigurationError
        A refused SPEC (naming the key), ``resume`` without ``out_dir`` or with the
        results of another SPEC, an unreachable scheduler. Failed runs are rows, not
        errors.

    Examples
    --------
    >>> res = sweep({"scenario": "lqr-step", "models": ["linear"], "stop_time": 1.0,
    ...              "grid": {"u0": [0.0, 0.05]}}, progress=False)   # doctest: +SKIP
    >>> [(r["u0"], r["model"], r["status"]) for r in res.rows]      # doctest: +SKIP
    [(0.0, 'full', 'ok'), (0.0, 'linear', 'ok'), (0.05, 'full', 'ok'), (0.05, 'linear', 'ok')]
    """
    spec = load_spec(spec)
    if not (_is_number(tol) and tol > 0):
        raise _refuse(f"tol={tol!r}", "tol", "a positive distance in m")
    if resume and out_dir is None:
        raise _refuse("resume needs the folder of the earlier results", "resume",
                      "an out_dir holding results.csv")
    t_start = time.perf_counter()
    points = spec.points()
    columns = _columns(spec)
    csv_path = None if out_dir is None else os.path.join(out_dir, "results.csv")
    done = {}
    if resume and os.path.isfile(csv_path):
        done = _read_done(csv_path, spec, points)
    todo = [p for p in points if p.index not in done]
    tasks = []
    for p in todo:
        scn, settings = _point_setup(spec, p.values)
        tasks.append((scn, spec.models, spec.reference, settings, p.noise_seed,
                      spec.physical))
    fmus = {m: {"path": path, "sha256": file_sha256(path)}
            for m, path in fmu_paths(spec.models).items()}
    by_point = dict(done)
    # the engine first: a scheduler that does not answer leaves earlier results alone
    # no more local workers than points: each one costs its start and imports; they
    # stop while the summary and the files are made (close_later)
    with Engine(scheduler, min(resolve_jobs(jobs), max(1, len(tasks))),
                close_later=True) as engine:
        writer = fh = None
        if out_dir is not None:
            os.makedirs(out_dir, exist_ok=True)
            # the file afresh with the rows kept, then each point appended as it finishes
            _write_csv(csv_path, columns, [r for i in sorted(done) for r in done[i]])
            fh = open(csv_path, "a", newline="")
            writer = csv.writer(fh)
        try:
            for i, outcome, error in engine.imap(_point_job, tasks, progress=progress,
                                                 desc=f"sweep {spec.scenario}", unit="point"):
                p = todo[i]
                if error is not None:  # the job itself was lost (its worker died twice, ...)
                    outcome = [{**dict.fromkeys(METRICS), "wall_s": None, "status": "failed",
                                "status_at_s": None, "error": f"point lost: {_one_line(error)}"}
                               for _ in spec.models]
                rows = [{**p.values, "sample": p.sample, "noise_seed": p.noise_seed,
                         "model": m, **res} for m, res in zip(spec.models, outcome)]
                by_point[p.index] = rows
                if writer is not None:
                    writer.writerows([_cell(r[c]) for c in columns] for r in rows)
                    fh.flush()
        finally:
            if fh is not None:
                fh.close()
        info = engine.info()
    try:  # the workers' close (close_later) ends before this returns
        rows = [r for i in sorted(by_point) for r in by_point[i]]
        # a slip or a lift-off is no failure
        failed = [r for r in rows if r["error"] is not None]
        summary = {
            "spec": spec.source, "scenario": spec.scenario, "models": list(spec.models),
            "reference": spec.reference, "seed": spec.seed, "samples": spec.samples,
            "stop_time_s": spec.stop_time, "keys": _key_kinds(spec),
            "noise_seed": "the point's seed (swept, else the SPEC's) plus its sample index",
            "points": len(points), "rows": len(rows), "resumed_points": len(done),
            "status": {"ok": len(rows) - len(failed), "failed": len(failed)},
            "first_errors": [{"model": r["model"], "sample": r["sample"], "error": r["error"],
                              **{k: r[k] for k in spec.keys}} for r in failed[:5]],
            "tolerance_m": tol, "per_model": _statistics(spec, rows, tol),
            "engine": info, "versions": versions(), **commit(), "fmus": fmus,
            "wall_s": time.perf_counter() - t_start, "columns": list(columns),
            "column_types": _column_types(spec),
        }
        result = SweepResult(rows, columns, summary)
        if out_dir is not None:
            result.write(out_dir, plot=plot)
    finally:
        engine.join()
    return result


# --- plots ------------------------------------------------------------------------------

def _safe_name(text: str) -> str:
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in text)


def _axis_values(rows, key):
    """Numbers to plot ``key`` at, and tick labels where the values are not numbers."""
    vals = [r[key] for r in rows]
    if all(isinstance(v, bool) for v in vals):
        return [float(v) for v in vals], {0.0: "false", 1.0: "true"}
    if all(_is_number(v) for v in vals):
        return [float(v) for v in vals], None
    names = sorted({str(v) for v in vals})
    return [float(names.index(str(v))) for v in vals], {float(i): n for i, n in
                                                       enumerate(names)}


def _plots(out_dir: str, res: SweepResult) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    s = res.summary
    keys = list(s["keys"])
    models, reference = s["models"], s["reference"]
    # t_end_s is the stop time but where a run failed: the failures are in the CSV
    metrics = [m for m in METRICS if m != "t_end_s"
               and any(isinstance(r[m], float) for r in res.rows)]
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], marker="o", ls="", color=f"C{j}", label=m)
               for j, m in enumerate(models)]
    paths = []
    for key in keys:
        n = len(metrics)
        ncol = min(3, n) or 1
        nrow = max(1, math.ceil(n / ncol))
        fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False,
                                 constrained_layout=True)
        for ax, metric in zip(axes.flat, metrics):
            positive = True
            for j, m in enumerate(models):
                if m == reference and metric.endswith("_dev_m"):
                    continue  # zero by definition
                pts = [r for r in res.rows if r["model"] == m and isinstance(r[metric], float)]
                if not pts:
                    continue
                x, ticks = _axis_values(pts, key)
                y = [r[metric] for r in pts]
                positive &= all(v > 0 for v in y)
                ax.plot(x, y, "o", ms=3, alpha=0.6, color=f"C{j}", label=m)
                if key in s["spec"].get("grid", {}):  # the mean over samples at each value
                    xs = sorted(set(x))
                    ax.plot(xs, [np.mean([b for a, b in zip(x, y) if a == xv]) for xv in xs],
                            "-", color=f"C{j}", lw=1)
                if ticks:
                    ax.set_xticks(list(ticks), list(ticks.values()))
            if positive and ax.lines:
                ax.set_yscale("log")
            ax.set_xlabel(key)
            ax.set_ylabel(metric)
            ax.grid(True, alpha=0.3)
        for ax in list(axes.flat)[n:]:
            ax.set_visible(False)
        fig.legend(handles=handles, loc="outside lower center", ncols=len(models), fontsize=8)
        fig.suptitle(f"sweep {s['scenario']}: metrics against {key} (reference {reference})",
                     fontsize=10)
        path = os.path.join(out_dir, f"{_safe_name(key)}.png")
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    if len(keys) == 2 and "max_dev_m" in metrics:
        for m in models:
            if m != reference:
                p = _map(out_dir, res, keys, m, plt)
                if p:
                    paths.append(p)
    return paths


def _map(out_dir, res, keys, model, plt) -> str | None:
    """max_dev_m of ``model`` over the two swept keys (the largest over the samples),
    log scale, with the contour where it reaches the tolerance."""
    kx, ky = keys
    s = res.summary
    tol = s["tolerance_m"]
    rows = [r for r in res.rows if r["model"] == model]
    if not all(_is_number(r[k]) or isinstance(r[k], bool) for r in rows for k in keys):
        return None
    worst: dict[tuple, float] = {}
    for r in rows:
        d = r["max_dev_m"]
        z = math.log10(max(d, 1e-12)) if isinstance(d, float) and math.isfinite(d) else math.nan
        xy = (float(r[kx]), float(r[ky]))
        worst[xy] = z if xy not in worst or math.isnan(worst[xy]) else max(worst[xy], z)
    fig, ax = plt.subplots(figsize=(6, 4.8), constrained_layout=True)
    level = math.log10(tol)
    grid = s["spec"].get("grid", {})
    if kx in grid and ky in grid:
        X = sorted({xy[0] for xy in worst})
        Y = sorted({xy[1] for xy in worst})
        Z = np.array([[worst.get((x, y), math.nan) for x in X] for y in Y])
        im = ax.pcolormesh(X, Y, Z, shading="nearest", cmap="viridis")
        finite = Z[np.isfinite(Z)]
        if len(X) > 1 and len(Y) > 1 and finite.size and finite.min() < level < finite.max():
            ax.contour(X, Y, Z, levels=[level], colors="r", linewidths=1.5)
    else:
        xs, ys, zs = (np.array(v) for v in zip(*[(x, y, z) for (x, y), z in worst.items()
                                                 if math.isfinite(z)])) \
            if any(math.isfinite(z) for z in worst.values()) else ([], [], [])
        im = ax.scatter(xs, ys, c=zs, cmap="viridis", s=18)
        if len(zs) >= 3 and zs.min() < level < zs.max():
            try:
                ax.tricontour(xs, ys, zs, levels=[level], colors="r", linewidths=1.5)
            except (ValueError, RuntimeError):  # points on a line: no triangulation
                pass
    fig.colorbar(im, ax=ax, label="log10 max deviation [m] (largest over samples)")
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    ax.set_title(f"{model} vs {s['reference']} ({s['scenario']}): red line = "
                 f"{tol * 1e3:g} mm", fontsize=9)
    path = os.path.join(out_dir, f"map_{_safe_name(model)}.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
