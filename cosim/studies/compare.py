"""``compare-models``: scenarios on several models, measured against a reference model.

Per scenario and model: max and RMS distance of the ball position (u, v) from the
reference model's at the same ticks, the distance at the end, the final tracking error
and the largest plate angle. Writes DIR/report.md (one table per scenario, Rentsch's
§4.1 claims with numbers, the plots), DIR/summary.json, DIR/<scenario>.png and
DIR/trajectories.csv (of the first scenario). Runs in parallel with ``jobs`` > 1; a
scenario is plain data, so each worker rebuilds it.
"""

from __future__ import annotations

import csv
import json
import os
import time

import numpy as np

from cosim.studies.claims import rentsch_41
from cosim.core.errors import ConfigurationError, CosimError
from cosim.studies.metrics import tracking_metrics
from cosim.studies.parallel import run_jobs
from cosim.plants.registry import REGISTRY
from cosim.studies.scenarios import SCENARIOS, build

DEFAULT_MODELS = ("full", "reduced", "linear", "linear-di")
DEFAULT_SUITE = ("lqr-step",) + tuple(
    f"{w}-{k}" for w in ("beam", "plate")
    for k in ("step", "step-u0.0", "pulse", "wave", "wave-10deg", "wave-u0.4", "sine")) + (
    "rentsch-lqr-sine", "rentsch-sync", "rentsch-async", "rentsch-circle", "ker-test1",
    "ker-test3")


def run_scenario(scenario: str, plant: str, settings=None, seed: int = 0):
    scn = SCENARIOS[scenario]
    master, rec = build(scn, plant, settings, seed=seed)
    error = None
    try:
        master.run(scn.stop_time)
    except CosimError as exc:
        error = exc
    return rec, error


def _job(args):
    scenario, plant, settings, seed = args
    t0 = time.perf_counter()
    rec, err = run_scenario(scenario, plant, settings, seed)
    return {k: np.asarray(v).copy() for k, v in rec.as_dict().items()}, \
        (None if err is None else str(err)), time.perf_counter() - t0


def _reference_for(scn, models):
    """The highest-fidelity model present: Exudyn, else the full model (Ker's coupled
    model for force-driven scenarios, the nonlinear beam for the beam)."""
    if scn.family == "open-loop" and scn.default_plant == "beam":
        return "beam"
    if scn.family == "ker":
        return "exudyn-ker" if "exudyn-ker" in models else "ker"
    return "exudyn" if "exudyn" in models else "full"


def compare_models(scenarios=None, models=None, reference: str | None = None,
                   out_dir: str = "results/compare-models", settings=None, seed: int = 0,
                   progress: bool = True, plot: bool = True, jobs: int = 1,
                   maps: dict | None = None, scheduler: str | None = None) -> dict:
    """Run ``scenarios`` (default: the built-in suite) on ``models`` (default: each
    scenario's own list) and compare with ``reference``. A model may be a path to a
    user's FMU; ``maps`` (settings ``map:OURS`` -> THEIRS) then renames its variables."""
    from cosim.fmi.component import is_fmu_plant
    settings = dict(settings or {})

    def settings_for(model):
        return {**settings, **(maps or {})} if is_fmu_plant(model) else settings
    if isinstance(scenarios, str):
        scenarios = [scenarios]
    scenarios = list(scenarios or DEFAULT_SUITE)
    for s in scenarios:
        if s not in SCENARIOS:
            raise ConfigurationError("compare-models", f"unknown scenario '{s}'",
                                     variable="scenario", expected="one of: " + ", ".join(SCENARIOS))
    if models is not None:
        for m in models:
            if m not in REGISTRY and not is_fmu_plant(m):
                raise ConfigurationError("compare-models", f"unknown model '{m}'",
                                         variable="models", expected="a path to an FMU or one "
                                         "of: " + ", ".join(REGISTRY))
    plan = {}
    for s in scenarios:
        scn = SCENARIOS[s]
        ms = list(models) if models is not None else list(scn.models)
        ref = reference or _reference_for(scn, ms)
        if ref not in ms:
            ms.insert(0, ref)
        for m in ms:  # refuse a model that cannot run the scenario before anything runs
            build(scn, m, settings_for(m), seed=seed)
        plan[s] = (ref, ms)
    tasks = [(s, m, settings_for(m), seed) for s, (_, ms) in plan.items() for m in ms]
    t_start = time.perf_counter()
    outputs = run_jobs(_job, tasks, jobs, "compare-models", progress, scheduler=scheduler)
    runs: dict[str, dict] = {s: {} for s in scenarios}
    errors: dict[tuple, str | None] = {}
    for (s, m, _, _), (data, err, wall) in zip(tasks, outputs):
        runs[s][m] = data
        errors[(s, m)] = err
    report = {}
    for s, (ref, ms) in plan.items():
        if errors[(s, ref)] is not None:
            raise SimulationFailed(s, ref, errors[(s, ref)])
        report[s] = {"reference": ref, "description": SCENARIOS[s].description,
                     "paper_claim": SCENARIOS[s].paper_claim,
                     "models": {m: _deviation(runs[s][m], runs[s][ref], errors[(s, m)],
                                              SCENARIOS[s].family != "open-loop")
                                for m in ms}}
    claims = []
    if all(f"beam-{k}" in runs for k in ("step", "step-u0.0", "wave")):
        claims += rentsch_41(runs, "beam", "beam", "beam-linear")
    if all(f"plate-{k}" in runs for k in ("step", "step-u0.0", "wave")):
        claims += rentsch_41(runs, "plate", "full", "linear")
        claims += rentsch_41(runs, "plate", "reduced", "linear-di")
    first = scenarios[0]
    summary = {"scenario": first, "reference": report[first]["reference"],
               "models": report[first]["models"], "scenarios": report, "claims": claims,
               "wall_s": time.perf_counter() - t_start, "jobs": jobs}
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
    _write_trajectories(os.path.join(out_dir, "trajectories.csv"), runs[first])
    if plot:  # about a second a figure: the workers draw them too
        run_jobs(_plot_job, [(os.path.join(out_dir, f"{s}.png"), s, runs[s],
                              report[s]["reference"]) for s in scenarios], jobs,
                 progress=False)
    with open(os.path.join(out_dir, "report.md"), "w") as fh:
        fh.write(format_report(summary, plots=plot))
    return summary


class SimulationFailed(CosimError, RuntimeError):
    def __init__(self, scenario, model, message):
        super().__init__(model, f"reference run of scenario '{scenario}' failed: {message}")


def _deviation(run, ref, err, closed_loop: bool) -> dict:
    n = min(len(run["time"]), len(ref["time"]))
    p = np.column_stack([run["u"][:n], run["v"][:n]])
    q = np.column_stack([ref["u"][:n], ref["v"][:n]])
    dev = np.linalg.norm(p - q, axis=1)
    r_end = np.array([run["u_ref"][n - 1], run["v_ref"][n - 1]])
    angles = ("theta_x", "theta_y") if "theta_x" in run else ("alpha", "beta")
    out = {
        "max_dev_m": float(dev.max()),
        "rms_dev_m": float(np.sqrt(np.mean(dev ** 2))),
        "final_dev_m": float(dev[-1]),
        "final_error_m": float(np.linalg.norm(p[-1] - r_end)),
        "max_abs_angle_rad": float(max(np.abs(run[a][:n]).max() for a in angles)),
        "t_end_s": float(run["time"][n - 1]),
        "status": "ok" if err is None else "failed",
        "error": err,
    }
    if closed_loop:  # the scenario's figures of merit on this model
        m = tracking_metrics(run["time"][:n], run["u"][:n], run["v"][:n], run["u_ref"][:n],
                             run["v_ref"][:n])
        out.update({k: m[k] for k in ("settling_time_s", "max_error_after_2s_m",
                                      "rms_error_m")})
    return out


def _write_trajectories(path, runs):
    names = list(runs)
    first = runs[names[0]]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "u_ref", "v_ref"] + [f"{m}.{c}" for m in names for c in ("u", "v")])
        for i in range(len(first["time"])):
            row = [f"{first['time'][i]:.6f}", first["u_ref"][i], first["v_ref"][i]]
            for m in names:
                r = runs[m]
                row += [r["u"][i], r["v"][i]] if i < len(r["time"]) else ["", ""]
            w.writerow(row)


def _plot_job(args):
    _plot(*args)


def _plot(path, scenario, runs, reference):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    ref = runs[reference]
    # a plot needs no more than a few thousand points a line; the data files keep all
    k = max(1, len(ref["time"]) // 4000)
    for i, (name, r) in enumerate(runs.items()):
        color = f"C{i}"
        axes[0].plot(r["time"][::k], r["u"][::k], color=color, label=name)
        axes[1].plot(r["time"][::k], r["v"][::k], color=color, label=name)
        n = min(len(r["time"]), len(ref["time"]))
        dev = np.hypot(r["u"][:n] - ref["u"][:n], r["v"][:n] - ref["v"][:n])
        if name != reference:
            axes[2].semilogy(r["time"][:n:k], np.maximum(dev[::k], 1e-12), color=color,
                             label=name)
    if np.any(ref["u_ref"]) or np.any(ref["v_ref"]):
        axes[0].plot(ref["time"][::k], ref["u_ref"][::k], "k--", lw=0.8, label="reference")
        axes[1].plot(ref["time"][::k], ref["v_ref"][::k], "k--", lw=0.8, label="reference")
    axes[0].set_ylabel("u [m]")
    axes[1].set_ylabel("v [m]")
    axes[2].set_ylabel(f"|p - p_{reference}| [m]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    axes[0].set_title(f"compare-models: {scenario}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def format_table(block: dict, scenario: str) -> str:
    ref = block["reference"]
    lines = [f"scenario {scenario}: deviation of the ball position from '{ref}'",
             f"{'model':<16} {'max dev [m]':>12} {'rms dev [m]':>12} {'end dev [m]':>12} "
             f"{'final err [m]':>13} {'max angle':>10} {'status':>7}"]
    for name, r in block["models"].items():
        lines.append(f"{name:<16} {r['max_dev_m']:>12.3e} {r['rms_dev_m']:>12.3e} "
                     f"{r['final_dev_m']:>12.3e} {r['final_error_m']:>13.3e} "
                     f"{r['max_abs_angle_rad']:>10.4f} {r['status']:>7}")
    return "\n".join(lines)


def format_claims(claims) -> str:
    lines = []
    for c in claims:
        nums = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                         for k, v in c["numbers"].items())
        lines.append(f"[{'agrees' if c['holds'] else 'DISAGREES'}] {c['claim']}: {nums}")
    return "\n".join(lines)


def format_report(summary: dict, plots: bool = True) -> str:
    out = ["# Model fidelity report", "",
           f"Wall time {summary['wall_s']:.1f} s with {summary['jobs']} job(s). Deviations "
           "are distances of the ball position (u, v) from the reference model at the same "
           "ticks (1 ms).", ""]
    for s, block in summary["scenarios"].items():
        out += [f"## {s}", "", block["description"] + ".", "",
                f"Reference: `{block['reference']}`. Paper: {block['paper_claim']}.", "",
                "| model | max dev [m] | rms dev [m] | end dev [m] | final error [m] | "
                "max angle [rad] | settling [s] | rms tracking error [m] | status |",
                "|---|---|---|---|---|---|---|---|---|"]
        for m, r in block["models"].items():
            settle = r.get("settling_time_s", "-")
            settle = "never" if settle is None else (
                f"{settle:.2f}" if isinstance(settle, float) else settle)
            track = f"{r['rms_error_m']:.3e}" if "rms_error_m" in r else "-"
            out.append(f"| {m} | {r['max_dev_m']:.3e} | {r['rms_dev_m']:.3e} | "
                       f"{r['final_dev_m']:.3e} | {r['final_error_m']:.3e} | "
                       f"{r['max_abs_angle_rad']:.4f} | {settle} | {track} | {r['status']} |")
        if plots:
            out += ["", f"![{s}]({s}.png)"]
        out.append("")
    if summary["claims"]:
        out += ["## Rentsch §4.1 claims", ""]
        for c in summary["claims"]:
            nums = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                             for k, v in c["numbers"].items())
            out.append(f"- **{'agrees' if c['holds'] else 'disagrees'}**: {c['claim']} "
                       f"({nums})")
        out.append("")
    return "\n".join(out)
