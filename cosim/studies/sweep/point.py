"""The job of one sweep point, on a worker: every model run as compare-models runs it,
each measured against the reference; a plant with compiled code in an isolated child."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from cosim.core.errors import CosimError
from cosim.studies.cases import Case, run_case
from cosim.studies.engine import PlantCrash, isolated

__all__ = ["METRICS", "TAIL", "point_job", "run_model", "one_line"]

#: the metric columns, as compare-models names them; those a compare row lacks stay empty
METRICS = ("max_dev_m", "window_start_s", "window_end_s", "rms_dev_m", "final_dev_m",
           "physical_max_dev_m", "physical_window_start_s", "physical_window_end_s",
           "final_error_m", "max_abs_angle_rad",
           "t_end_s", "settling_time_s", "max_error_after_2s_m", "rms_error_m",
           "reference_uncertainty_m", "min_normal_force_n", "max_friction_demand",
           "contact_lost_at_s", "slip_at_s")
TAIL = ("wall_s", "status", "status_at_s", "error")


def one_line(exc: BaseException) -> str:
    text = str(exc) if isinstance(exc, CosimError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split())


def run_model(scn, model: str, settings: dict, seed: int) -> Case:
    """One run of ``scn`` (with this point's parameters) on ``model``, as compare-models
    runs it (:func:`cosim.studies.cases.run_case`); every failure is data."""
    t0 = time.perf_counter()
    try:
        case = run_case(scn, model, settings, seed)
    except Exception as exc:  # a plant's own bug while it is built
        return _failed_case(one_line(exc), getattr(exc, "time", None), t0)
    at = case.status_at_s
    if case.error is not None and at is None and case.has_rows():
        at = float(case.data["time"][-1])
    return dataclasses.replace(case, status_at_s=at, error=None if case.error is None
                               else " ".join(case.error.split()))


def _failed_case(error: str, at, t0: float) -> Case:
    return Case.failed(error, time.perf_counter() - t0, at)


def _guarded(model: str, fn, *args) -> dict:
    """``fn(*args)``, in an isolated child for a plant with compiled code."""
    if not _needs_isolation(model):
        return fn(*args)
    t0 = time.perf_counter()
    try:
        return isolated(fn, *args)
    except PlantCrash as exc:
        return _failed_case(f"model '{model}': {one_line(exc)}", None, t0)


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


def point_job(task) -> list[dict]:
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
        out_a[(scn.name, m)] = _guarded(m, run_model, scn, m, settings, seed)
    jobs = second_round(scn, reference, list(models), phys, out_a, settings, seed,
                        refine=False)
    out_b = {k: _guarded(job.model, run_job, job) for k, job in jobs.items()}
    try:
        block, _ = scenario_block(scn, reference, list(models), phys, out_a, out_b)
    except Exception as exc:
        block = {"status": "failed", "error": f"metrics: {one_line(exc)}", "models": {}}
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
        error, at, status = case.error, case.status_at_s, case.status
        if m != reference and ref.status == "failed" and ref.error:
            error, at = f"reference '{reference}' failed: {ref.error}", ref.status_at_s
            status = "failed"
        elif block["status"] != "ok" and not error:
            error = block["error"]
        elif r.get("error") and not error:  # e.g. its run on the reference's motion
            error, status = r["error"], r.get("status", status)
        row.update({"wall_s": case.wall_s, "status": status,
                    "status_at_s": at if error is not None or status != "ok" else None,
                    "error": error})
        out.append(row)
    return out
