"""``compare-models``: one scenario on several plants, measured against a reference.

Per model: max and RMS distance of the ball position (u, v) from the reference model's
at the same ticks, the distance at the end, and the final tracking error |p(T) - r(T)|.
Writes DIR/summary.json, DIR/trajectories.csv and DIR/compare.png.
"""

from __future__ import annotations

import csv
import json
import os
import time

import numpy as np

from .errors import CosimError
from .scenarios import SCENARIOS, build

DEFAULT_MODELS = ("full", "reduced", "linear", "linear-di")


def run_scenario(scenario: str, plant: str, settings=None, seed: int = 0):
    scn = SCENARIOS[scenario]
    master, rec = build(scn, plant, settings, seed=seed)
    error = None
    try:
        master.run(scn.stop_time)
    except CosimError as exc:
        error = exc
    return rec, error


def compare_models(scenario: str = "lqr-step", models=DEFAULT_MODELS, reference: str = "full",
                   out_dir: str = "results/compare-models", settings=None, seed: int = 0,
                   progress: bool = True, plot: bool = True) -> dict:
    if scenario not in SCENARIOS:
        from .errors import ConfigurationError
        raise ConfigurationError("compare-models", f"unknown scenario '{scenario}'",
                                 variable="scenario", expected="one of: " + ", ".join(SCENARIOS))
    models = list(models)
    if reference not in models:
        models.insert(0, reference)
    t_start = time.perf_counter()
    runs = {}
    iterator = models
    if progress:
        from tqdm import tqdm
        iterator = tqdm(models, desc=f"compare-models {scenario}", unit="model")
    for name in iterator:
        rec, err = run_scenario(scenario, name, settings, seed)
        runs[name] = (rec, err)
    ref_rec, ref_err = runs[reference]
    if ref_err is not None:
        raise ref_err
    ref = np.column_stack([ref_rec.column("u"), ref_rec.column("v")])
    t = ref_rec.time
    results = {}
    for name, (rec, err) in runs.items():
        n = min(rec.rows, len(t))
        p = np.column_stack([rec.column("u"), rec.column("v")])[:n]
        dev = np.linalg.norm(p - ref[:n], axis=1)
        r_end = np.array([rec.column("u_ref")[n - 1], rec.column("v_ref")[n - 1]])
        results[name] = {
            "max_dev_m": float(dev.max()),
            "rms_dev_m": float(np.sqrt(np.mean(dev ** 2))),
            "final_dev_m": float(dev[-1]),
            "final_error_m": float(np.linalg.norm(p[-1] - r_end)),
            "max_abs_angle_rad": float(max(np.abs(rec.column("alpha")[:n]).max(),
                                           np.abs(rec.column("beta")[:n]).max())),
            "t_end_s": float(rec.time[n - 1]),
            "status": "ok" if err is None else "failed",
            "error": None if err is None else str(err),
        }
    summary = {"scenario": scenario, "description": SCENARIOS[scenario].description,
               "reference": reference, "models": results,
               "wall_s": time.perf_counter() - t_start}
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    _write_trajectories(os.path.join(out_dir, "trajectories.csv"), t, runs)
    if plot:
        _plot(os.path.join(out_dir, "compare.png"), scenario, runs, reference)
    return summary


def _write_trajectories(path, t, runs):
    names = list(runs)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "u_ref", "v_ref"] + [f"{m}.{c}" for m in names for c in ("u", "v")])
        first = runs[names[0]][0]
        for i in range(len(t)):
            row = [f"{t[i]:.6f}", first.column("u_ref")[i], first.column("v_ref")[i]]
            for m in names:
                rec = runs[m][0]
                row += ([rec.column("u")[i], rec.column("v")[i]] if i < rec.rows else ["", ""])
            w.writerow(row)


def _plot(path, scenario, runs, reference):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    ref = runs[reference][0]
    for i, (name, (rec, _err)) in enumerate(runs.items()):
        color = f"C{i}"
        axes[0].plot(rec.time, rec.column("u"), color=color, label=name)
        axes[1].plot(rec.time, rec.column("v"), color=color, label=name)
        n = min(rec.rows, ref.rows)
        dev = np.hypot(rec.column("u")[:n] - ref.column("u")[:n],
                       rec.column("v")[:n] - ref.column("v")[:n])
        if name != reference:
            axes[2].semilogy(rec.time[:n], np.maximum(dev, 1e-12), color=color, label=name)
    axes[0].plot(ref.time, ref.column("u_ref"), "k--", lw=0.8, label="reference")
    axes[1].plot(ref.time, ref.column("v_ref"), "k--", lw=0.8, label="reference")
    axes[0].set_ylabel("u [m]")
    axes[1].set_ylabel("v [m]")
    axes[2].set_ylabel(f"|p - p_{reference}| [m]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title(f"compare-models: {scenario}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def format_table(summary: dict) -> str:
    ref = summary["reference"]
    lines = [f"scenario {summary['scenario']}: deviation of the ball position from '{ref}'",
             f"{'model':<12} {'max dev [m]':>12} {'rms dev [m]':>12} {'end dev [m]':>12} "
             f"{'final err [m]':>13} {'status':>7}"]
    for name, r in summary["models"].items():
        lines.append(f"{name:<12} {r['max_dev_m']:>12.3e} {r['rms_dev_m']:>12.3e} "
                     f"{r['final_dev_m']:>12.3e} {r['final_error_m']:>13.3e} {r['status']:>7}")
    return "\n".join(lines)
