"""``compare-models``: scenarios on several models, measured against a reference model.

Per scenario and model: max and RMS distance of the ball position (u, v) from the
reference model's at the same ticks, the distance at the end, the final tracking error
and the largest plate angle. Writes DIR/report.md (one table per scenario, Rentsch's
§4.1 claims with numbers, the plots), DIR/summary.json, DIR/<scenario>.png and
DIR/trajectories/NAME.csv (every scenario). Runs in parallel with ``jobs`` > 1; a
scenario is plain data, so each worker rebuilds it. :func:`compare_models` returns the
tables as a :class:`Comparison`; its ``write`` produces the files.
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
from cosim.studies.run import run_scenario
from cosim.studies.scenarios import SCENARIOS, check_plant

__all__ = ["compare_models", "Comparison", "DEFAULT_SUITE", "DEFAULT_MODELS", "run_case",
           "format_table", "format_claims", "format_report"]

DEFAULT_MODELS = ("full", "reduced", "linear", "linear-di")
DEFAULT_SUITE = ("lqr-step",) + tuple(
    f"{w}-{k}" for w in ("beam", "plate")
    for k in ("step", "step-u0.0", "pulse", "wave", "wave-10deg", "wave-u0.4", "sine")) + (
    "rentsch-lqr-sine", "rentsch-sync", "rentsch-async", "rentsch-circle", "ker-test1",
    "ker-test3")


def run_case(scenario, model: str, settings=None, seed: int = 0,
             mapping: dict | None = None) -> dict:
    """One scenario (a name or a Scenario) on one model.

    Returns a dict: ``data`` (column name -> array, None when refused before the first
    tick), ``error`` (text or None), ``status`` (``ok``, ``failed``, ``off-plate``, ...),
    ``status_at_s`` (when it happened, None for ok), ``wall_s`` and ``exit_code`` (0, 1
    for a failed run, 2 for refused input). A failed run keeps its rows.
    """
    t0 = time.perf_counter()
    try:
        r = run_scenario(scenario, model, seed=seed, settings=settings, mapping=mapping,
                         raise_on_failure=False)
    except CosimError as exc:  # refused before the first tick
        return {"data": None, "error": str(exc), "status": "failed", "status_at_s": None,
                "wall_s": time.perf_counter() - t0, "exit_code": exc.exit_code}
    err = r.error
    contact = {k: r.metrics.get(k) for k in CONTACT_KEYS if k in r.metrics}
    return {"data": {k: np.asarray(v).copy() for k, v in r.as_dict().items()},
            "error": None if err is None else str(err), "status": r.status,
            "status_at_s": (r.metrics.get("status_at_s") if r.status in ("contact-lost", "slip")
                            else None if err is None else err.time),
            "contact": contact,
            "wall_s": time.perf_counter() - t0, "exit_code": 0 if err is None else err.exit_code}


#: the contact figures of a run (cosim.studies.metrics.contact_metrics)
CONTACT_KEYS = ("min_normal_force_n", "max_friction_demand", "contact_lost_at_s", "slip_at_s")


def refined_settings(model: str, settings: dict) -> dict | None:
    """The settings that run ``model`` at a finer numerical resolution (twice the solver
    steps per tick), or None where the model has no such knob (a user's FMU)."""
    from cosim.plants.fmu_plants import is_fmu_plant
    entry = REGISTRY.get(model)
    if entry is None and is_fmu_plant(model):
        return None
    if model.startswith("exudyn"):
        key = "solver.substeps"
    else:
        key = "substeps"
    return {**settings, key: 2 * int(float(settings.get(key, 1)))}


def replay_case(scenario: str, model: str, ref: dict, settings=None,
                mapping: dict | None = None) -> dict:
    """``model`` driven open loop by the reference run's own plate motion (the servo's
    angles, rates and accelerations, or the actuator forces of Ker's scenarios): the two
    plants on the same input, which a quantising sensor cannot make part."""
    from cosim.blocks.sources import Replay
    from cosim.core.master import Master
    from cosim.plants import registry
    from cosim.studies.scenarios import _settings
    scn = SCENARIOS[scenario]
    m = Master()
    p = m.add(registry.plant(model, _settings(scn, model, settings), mapping=mapping))
    m.add(Replay("motion", {s: ref[s] for s in p.inputs}))
    for s in p.inputs:
        m.connect(f"motion.{s}", f"plant.{s}")
    stop = float(ref["time"][-1])
    try:
        r = m.run(stop, record=["plant.u", "plant.v"])
        status, at = "ok", None
    except CosimError as exc:
        r, status, at = exc.result, getattr(exc, "status", "failed"), exc.time
    n = min(len(r), len(ref["time"]))
    dev = np.hypot(r["plant.u"][:n] - ref["u"][:n], r["plant.v"][:n] - ref["v"][:n])
    return {"shared_motion_max_dev_m": float(dev.max()) if n else None,
            "shared_motion_t_end_s": float(ref["time"][n - 1]) if n else None,
            "shared_motion_status": status, "shared_motion_status_at_s": at}


def _job(args):
    scenario, model, settings, seed, mapping = args
    return run_case(scenario, model, settings, seed, mapping)


def _replay_job(args):
    scenario, model, ref, settings, mapping = args
    try:
        return replay_case(scenario, model, ref, settings, mapping)
    except CosimError as exc:
        return {"shared_motion_max_dev_m": None, "shared_motion_status": "failed",
                "shared_motion_error": str(exc)}


def _reference_for(scn, models, reference: str | None = None):
    """The reference of a scenario. Default: the highest-fidelity model present, Exudyn,
    else the full model (Ker's coupled model for force-driven scenarios, the nonlinear
    beam for the beam). ``exudyn-contact`` as the reference stands for the contact
    plants: ``exudyn-contact-ker`` in force-driven scenarios, the beam keeps its own."""
    if reference in CONTACT_REFERENCE.values():
        if scn.family == "open-loop" and scn.default_plant == "beam":
            return "beam"
        return CONTACT_REFERENCE[scn.family == "ker"]
    if reference is not None:
        return reference
    if scn.family == "open-loop" and scn.default_plant == "beam":
        return "beam"
    if scn.family == "ker":
        return "exudyn-ker" if "exudyn-ker" in models else "ker"
    return "exudyn" if "exudyn" in models else "full"


#: the physical ball (unilateral contact, friction): kinematic plate, force-driven plate
CONTACT_REFERENCE = {False: "exudyn-contact", True: "exudyn-contact-ker"}


class RefusedInput(ConfigurationError):
    """A run refused its input at set-up; carries that run's one-line message."""

    def __init__(self, message: str):
        CosimError.__init__(self, "compare-models", message)
        self.args = (message,)

    def __str__(self) -> str:
        return self.args[0]


class Comparison:
    """The model-fidelity report as data; :meth:`write` produces the files of the CLI.

    Attributes
    ----------
    scenarios : dict
        Scenario name -> ``{"reference", "description", "paper_claim", "status",
        "error", "models": {model: row}}``; a row holds ``max_dev_m``, ``rms_dev_m``,
        ``final_dev_m``, ``final_error_m``, ``max_abs_angle_rad``, ``t_end_s``,
        ``status``, ``error`` (and the tracking metrics of closed loops).
    claims : list of dict
        Rentsch's §4.1 claims with numbers (when the suite has those experiments).
    runs : dict
        Scenario name -> model -> record (column name -> numpy array).
    wall_s : float
    jobs : int
    """

    def __init__(self, scenarios: dict, claims: list, runs: dict, wall_s: float, jobs: int,
                 tol: float = 1e-3):
        self.scenarios, self.claims, self.runs = scenarios, claims, runs
        self.wall_s, self.jobs, self.tol = wall_s, jobs, tol

    def verdicts(self) -> dict[str, str]:
        """One sentence per model: in how many scenarios it stays within ``tol`` of the
        reference, and where it does not."""
        out = {}
        models = []
        for b in self.scenarios.values():
            models += [m for m in b["models"] if m not in models and m != b["reference"]]
        for m in models:
            within, beyond, failed, unresolved = [], [], [], 0
            for s, b in self.scenarios.items():
                r = b["models"].get(m)
                if r is None or m == b["reference"]:
                    continue
                # in camera loops the runs part at a flipped reading: judge the model on
                # the reference's own plate motion
                dev = r.get("shared_motion_max_dev_m", r.get("max_dev_m"))
                if dev is None:
                    failed.append(s)
                elif dev <= self.tol:
                    within.append(s)
                    unresolved += not r.get("resolved", True)
                else:
                    beyond.append((dev, s))
            n = len(within) + len(beyond) + len(failed)
            text = (f"{m} stays within {self.tol * 1e3:g} mm of the reference in "
                    f"{len(within)} of {n} scenarios")
            if unresolved:
                text += f" ({unresolved} of them below the reference's own error)"
            if beyond:
                worst = ", ".join(f"{s} ({d * 1e3:.3g} mm)" for d, s in sorted(beyond)[::-1])
                text += f"; it leaves that band in {worst}"
            if failed:
                text += f"; its run failed in {', '.join(failed)}"
            out[m] = text + "."
        return out

    def summary(self) -> dict:
        """What summary.json holds."""
        first = next(iter(self.scenarios))
        block = self.scenarios[first]
        return {"scenario": first, "reference": block["reference"], "models": block["models"],
                "scenarios": self.scenarios, "claims": self.claims, "wall_s": self.wall_s,
                "jobs": self.jobs, "tol_m": self.tol, "verdicts": self.verdicts()}

    def __getitem__(self, key):
        return self.summary()[key]

    def animate(self, scenario: str, path: str) -> int:
        """An animated GIF of the scenario's balls, every model overlaid on the plate."""
        from cosim.studies.animate import animate
        from cosim.studies.run import _edges
        if scenario not in self.runs or not self.runs[scenario]:
            raise ConfigurationError("compare-models", f"no runs of scenario '{scenario}' "
                                     "to animate", variable="animate",
                                     expected="one of: " + ", ".join(self.runs))
        ref = self.scenarios[scenario]["reference"]
        runs = dict(sorted(self.runs[scenario].items(), key=lambda kv: kv[0] != ref))
        return animate(path, runs, title=f"{scenario}: models against {ref}",
                       half_sizes=_edges(SCENARIOS[scenario], None))

    def write(self, out_dir: str = "results/compare-models", plot: bool = True,
              jobs: int | None = None) -> None:
        """Write DIR/report.md, DIR/summary.json, DIR/trajectories/NAME.csv and (``plot``)
        one PNG per scenario."""
        os.makedirs(os.path.join(out_dir, "trajectories"), exist_ok=True)
        summary = self.summary()
        with open(os.path.join(out_dir, "summary.json"), "w") as fh:
            json.dump(summary, fh, indent=2)
        for s, runs in self.runs.items():
            if runs:
                _write_trajectories(os.path.join(out_dir, "trajectories", f"{s}.csv"), runs)
        plotted = [s for s, b in self.scenarios.items() if b["reference"] in self.runs[s]]
        if plot:
            plot_summary(os.path.join(out_dir, "summary.png"), self.scenarios, self.tol)
        if plot:  # about a second a figure: the workers draw them too
            run_jobs(_plot_job, [(os.path.join(out_dir, f"{s}.png"), s, self.runs[s],
                                  self.scenarios[s]["reference"]) for s in plotted],
                     jobs or self.jobs, progress=False)
        with open(os.path.join(out_dir, "report.md"), "w") as fh:
            fh.write(format_report(summary, plots=plot, plotted=plotted))


def compare_models(scenarios=None, models=None, reference: str | None = None,
                   jobs: int = 1, *, settings=None, seed: int = 0, progress: bool = False,
                   mapping: dict | None = None, tol: float = 1e-3,
                   scheduler: str | None = None) -> Comparison:
    """Run scenarios on several models and measure each against a reference model.

    Parameters
    ----------
    scenarios : str or list of str, optional
        Scenario names (default: the built-in suite, ``DEFAULT_SUITE``).
    models : list of str, optional
        Plant names or FMU paths (default: each scenario's own list).
    reference : str, optional
        The model the others are measured against (default: Exudyn where the scenario
        lists it, else the full model; Ker's coupled model for force-driven scenarios,
        the nonlinear beam for the beam). It is added to the models if missing.
    jobs : int
        Worker processes (1: serial).
    settings : dict, optional
        Plant settings for every model (typed or text).
    seed : int
        Seeds the sensor noise (the same for every model).
    progress : bool
        A progress bar over the runs.
    mapping : dict, optional
        ``{ours: theirs}`` variable names for the FMU models.
    tol : float
        The tolerance (m) of the verdicts and of the summary heat map.
    scheduler : str, optional
        A Dask scheduler (``tcp://HOST:8786`` or its scheduler file): the runs go to its
        workers instead of ``jobs`` local processes.

    Returns
    -------
    Comparison
        The tables as data; ``.write(out_dir)`` writes what the CLI writes.

    Raises
    ------
    ConfigurationError
        for an unknown scenario or model, a model that cannot run a scenario, or a
        setting every run refuses. A run that fails is a row with ``status: failed``; a
        failed reference marks its scenario failed.

    Examples
    --------
    >>> import cosim
    >>> c = cosim.compare_models(["lqr-step"], models=["full", "linear"])
    >>> c.scenarios["lqr-step"]["models"]["linear"]["max_dev_m"] < 0.01
    True
    """
    from cosim.plants.fmu_plants import is_fmu_plant
    settings = dict(settings or {})
    if isinstance(scenarios, str):
        scenarios = [scenarios]
    scenarios = list(scenarios or DEFAULT_SUITE)
    for s in scenarios:
        if s not in SCENARIOS:
            raise ConfigurationError("compare-models", f"unknown scenario '{s}'",
                                     variable="scenario", expected="one of: " + ", ".join(SCENARIOS))
    for m in list(models or ()) + ([reference] if reference else []):
        if m not in REGISTRY and not is_fmu_plant(m):
            raise ConfigurationError("compare-models", f"unknown model '{m}'",
                                     variable="models", expected="a path to an FMU or one "
                                     "of: " + ", ".join(REGISTRY))
    plan = {}
    for s in scenarios:
        scn = SCENARIOS[s]
        ms = list(models) if models is not None else list(scn.models)
        ref = _reference_for(scn, ms, reference)
        if ref not in ms:
            ms.insert(0, ref)
        for m in ms:  # refuse a model that cannot run the scenario before anything runs
            check_plant(scn, m)
        plan[s] = (ref, ms)
    tasks = [(s, m, settings, seed, mapping if is_fmu_plant(m) else None)
             for s, (_, ms) in plan.items() for m in ms]
    # the reference once more at twice the solver steps: its own numerical error bar.
    # Where a quantising sensor closes the loop on a kinematic plate the two runs would
    # part at the first flipped reading, so there the refined reference replays the
    # reference's own plate motion instead (below).
    fine = {s: refined_settings(ref, settings) for s, (ref, _) in plan.items()}
    replayed = {s for s in plan if SCENARIOS[s].sensor is not None
                and SCENARIOS[s].family == "robot"}
    fine_tasks = [(s, ref, fine[s], seed, None) for s, (ref, _) in plan.items()
                  if fine[s] is not None and s not in replayed]
    t_start = time.perf_counter()
    outputs = run_jobs(_job, tasks + fine_tasks, jobs, "compare-models", progress,
                       scheduler=scheduler)
    fine_out = {task[0]: out for task, out in zip(fine_tasks, outputs[len(tasks):])}
    outputs = outputs[:len(tasks)]
    refused = [o["error"] for o in outputs if o["exit_code"] == 2]
    if refused:  # bad input (a setting, a mapping), not a model's failure: nothing is written
        raise RefusedInput(refused[0])
    runs: dict[str, dict] = {s: {} for s in scenarios}
    cases: dict[tuple, dict] = {}
    for (s, m, _, _, _), out in zip(tasks, outputs):
        if out["data"] is not None:
            runs[s][m] = out["data"]
        cases[(s, m)] = out
    report = {}
    for s, (ref, ms) in plan.items():
        scn = SCENARIOS[s]
        rc = cases[(s, ref)]
        block = {"reference": ref, "description": scn.description,
                 "paper_claim": scn.paper_claim, "status": "ok", "error": None,
                 "reference_uncertainty_m": None, "models": {}}
        if rc["data"] is None or len(rc["data"]["time"]) < 2 or rc["status"] == "failed":
            block["status"] = "failed"
            block["error"] = f"reference '{ref}' failed: {rc['error']}"
        elif s in fine_out and fine_out[s]["data"] is not None:
            block["reference_uncertainty_m"] = _richardson(
                ref, _uncertainty(rc["data"], fine_out[s]["data"]))
        for m in ms:
            case = cases[(s, m)]
            if m in runs[s] and block["status"] == "ok" and len(runs[s][m]["time"]):
                # against the physical ball (unilateral contact) the whole run counts:
                # how far each glued model's fiction is from what happens
                row = _deviation(runs[s][m], runs[s][ref], case, scn.family != "open-loop",
                                 None if ref in CONTACT_REFERENCE.values() else rc)
                unc = block["reference_uncertainty_m"]
                row["resolved"] = m == ref or unc is None or row["max_dev_m"] > RESOLUTION * unc
            else:
                row = {"status": "failed", "status_at_s": case["status_at_s"],
                       "error": case["error"] or block["error"]}
            block["models"][m] = row
        report[s] = block
    # loops whose quantising sensor makes the runs part: the models on the reference's
    # own recorded motion as well
    replays = [(s, m, runs[s][ref], settings, mapping if is_fmu_plant(m) else None)
               for s, (ref, ms) in plan.items()
               if report[s]["status"] == "ok" and s in replayed
               and all(k in runs[s][ref] for k in _motion_columns(runs[s][ref]))
               for m in ms if m != ref and "max_dev_m" in report[s]["models"][m]]
    n_models = len(replays)
    replays += [(s, ref, runs[s][ref], fine[s], None) for s, (ref, _) in plan.items()
                if s in replayed and report[s]["status"] == "ok" and fine[s] is not None]
    for i, ((s, m, _, _, _), out) in enumerate(zip(replays, run_jobs(
            _replay_job, replays, jobs, progress=False, scheduler=scheduler))):
        if i < n_models:
            report[s]["models"][m].update(out)
        else:  # the refined reference on the reference's motion
            unc = None if out["shared_motion_max_dev_m"] is None else _richardson(
                report[s]["reference"], out["shared_motion_max_dev_m"])
            report[s]["reference_uncertainty_m"] = unc
            for m, row in report[s]["models"].items():
                if m != report[s]["reference"] and "max_dev_m" in row and unc is not None:
                    row["resolved"] = row.get("shared_motion_max_dev_m",
                                              row["max_dev_m"]) > RESOLUTION * unc
    claims = []
    ok_runs = {s: r for s, r in runs.items() if report[s]["status"] == "ok"}
    if all(f"beam-{k}" in ok_runs for k in ("step", "step-u0.0", "wave")):
        claims += rentsch_41(ok_runs, "beam", "beam", "beam-linear")
    if all(f"plate-{k}" in ok_runs for k in ("step", "step-u0.0", "wave")):
        claims += rentsch_41(ok_runs, "plate", "full", "linear")
        claims += rentsch_41(ok_runs, "plate", "reduced", "linear-di")
    return Comparison(report, claims, runs, time.perf_counter() - t_start, jobs, tol)


#: a deviation counts as a finding only above this many times the reference's own error
RESOLUTION = 2.0


def _richardson(model: str, difference: float) -> float:
    """The reference's error from its difference to the run at twice the solver steps:
    difference / (1 - 2^-p), p = 2 for Exudyn's generalized-alpha, 4 for RK4."""
    p = 2 if model.startswith("exudyn") else 4
    return difference / (1.0 - 2.0 ** -p)


def _motion_columns(ref: dict) -> tuple[str, ...]:
    if "F1" in ref:
        return ("F1", "F2")
    return ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")


def _uncertainty(ref: dict, fine: dict) -> float:
    """The reference's own numerical error, estimated as the largest distance between
    the reference and the same run at twice the solver steps, up to the first tick at
    which a quantising sensor reads differently in the two (after it the runs part for
    reasons that are not numerical error)."""
    n = min(len(ref["time"]), len(fine["time"]), _split(ref, fine) or len(ref["time"]))
    return float(np.hypot(ref["u"][:n] - fine["u"][:n], ref["v"][:n] - fine["v"][:n]).max())


def _split(run: dict, ref: dict) -> int | None:
    """The first tick at which the two runs' sensor readings differ (None: never, or no
    sensor)."""
    if "u_meas" not in run or "u_meas" not in ref:
        return None
    n = min(len(run["time"]), len(ref["time"]))
    differ = np.flatnonzero((run["u_meas"][:n] != ref["u_meas"][:n])
                            | (run["v_meas"][:n] != ref["v_meas"][:n]))
    return int(differ[0]) if len(differ) else None


def _assumption_ends(case: dict | None) -> float | None:
    """When a run's contact assumption broke (contact lost or slip), None if it held."""
    if not case or case.get("status") not in ("contact-lost", "slip"):
        return None
    return case.get("status_at_s")


def _deviation(run, ref, case: dict, closed_loop: bool, ref_case: dict | None = None) -> dict:
    """One row of the report: ``run`` against ``ref`` (column name -> array). Where the
    reference's contact assumption breaks (contact lost, slip), the deviation is taken up
    to that time and what follows is reported apart (``max_dev_outside_m``): the models'
    fiction. Each model's own contact figures and status stay in the row."""
    n = min(len(run["time"]), len(ref["time"]))
    p = np.column_stack([run["u"][:n], run["v"][:n]])
    q = np.column_stack([ref["u"][:n], ref["v"][:n]])
    full_dev = np.linalg.norm(p - q, axis=1)
    # the reference's physics decides when the glued models leave their assumption; a
    # simpler model that only claims so by its own (cruder) motion is still compared
    ends = [x for x in (_assumption_ends(ref_case),) if x is not None]
    k = n if not ends else max(1, min(n, int(np.searchsorted(run["time"][:n], min(ends)))))
    dev = full_dev[:k]
    r_end = np.array([run["u_ref"][n - 1], run["v_ref"][n - 1]])
    angles = ("theta_x", "theta_y") if "theta_x" in run else ("alpha", "beta")
    out = {
        "max_dev_m": float(dev.max()),
        "rms_dev_m": float(np.sqrt(np.mean(dev ** 2))),
        "final_dev_m": float(dev[-1]),
        "final_error_m": float(np.linalg.norm(p[-1] - r_end)),
        "max_abs_angle_rad": float(max(np.abs(run[a][:n]).max() for a in angles)),
        "t_end_s": float(run["time"][n - 1]),
        "status": case["status"],
        "status_at_s": case["status_at_s"],
        "error": case["error"],
        **case.get("contact", {}),
    }
    if k < n:
        out["assumption_holds_until_s"] = float(run["time"][k])
        out["max_dev_outside_m"] = float(full_dev[k:].max())
    split = _split(run, ref)
    if "u_meas" in run:
        out["sensor_split_at_s"] = None if split is None else float(run["time"][split])
        out["max_dev_before_split_m"] = (float(full_dev[:split].max()) if split
                                         else out["max_dev_m"])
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


def status_words(row: dict) -> str:
    """What became of a run, in words: "ok", "left the plate at t = 0.42 s", ..."""
    st, at = row.get("status", "ok"), row.get("status_at_s")
    when = "" if at is None else f" at t = {at:.3f} s"
    return {"ok": "ok", "off-plate": f"left the plate{when}",
            "contact-lost": f"contact lost{when}", "slip": f"slipped{when}"}.get(
                st, f"failed{when}")


def plot_summary(path: str, scenarios: dict, tol: float) -> None:
    """Scenarios x models: log10 of the max deviation from the reference as a heat map;
    cells above ``tol`` outlined, unresolved ones (below the reference's own error)
    hatched, failed runs crossed."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle
    names = list(scenarios)
    models = []
    for b in scenarios.values():
        models += [m for m in b["models"] if m not in models and m != b["reference"]]
    data = np.full((len(names), max(1, len(models))), np.nan)
    for i, s in enumerate(names):
        for j, m in enumerate(models):
            r = scenarios[s]["models"].get(m, {})
            if "max_dev_m" in r and m != scenarios[s]["reference"]:
                data[i, j] = np.log10(max(r["max_dev_m"], 1e-12))
    fig, ax = plt.subplots(figsize=(1.6 + 1.1 * len(models), 1.2 + 0.38 * len(names)))
    im = ax.imshow(data, cmap="viridis", aspect="auto", vmin=-9, vmax=0)
    for i, s in enumerate(names):
        for j, m in enumerate(models):
            r = scenarios[s]["models"].get(m)
            if r is None or m == scenarios[s]["reference"]:
                continue
            if "max_dev_m" not in r:
                ax.text(j, i, "x", ha="center", va="center", color="red")
                continue
            if r["max_dev_m"] > tol:
                ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red", lw=2))
            if not r.get("resolved", True):
                ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="//",
                                       ec="white", lw=0))
            ax.text(j, i, f"{r['max_dev_m']:.0e}", ha="center", va="center", fontsize=7,
                    color="white" if data[i, j] < -4 else "black")
    ax.set_xticks(range(len(models)), models, rotation=30, ha="right")
    ax.set_yticks(range(len(names)), [f"{s} ({scenarios[s]['reference']})" for s in names])
    cb = fig.colorbar(im, ax=ax)
    cb.set_label("log10 max deviation from the reference [m]")
    cb.ax.axhline(np.log10(tol), color="red", lw=2)
    ax.set_title(f"max deviation from the reference; red: above {tol * 1e3:g} mm, "
                 "hatched: below the reference's own error", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def format_table(block: dict, scenario: str) -> str:
    ref = block["reference"]
    unc = block.get("reference_uncertainty_m")
    lines = [f"scenario {scenario}: deviation of the ball position from '{ref}'"
             + ("" if unc is None else f" (its own error about {unc:.1e} m)"),
             f"{'model':<16} {'max dev [m]':>12} {'rms dev [m]':>12} {'end dev [m]':>12} "
             f"{'final err [m]':>13} {'max angle':>10}  status"]
    for name, r in block["models"].items():
        if "max_dev_m" not in r:
            lines.append(f"{name:<16} failed: {r['error']}")
            continue
        if r.get("shared_motion_max_dev_m") is not None:
            extra = (f"; readings part at {r['sensor_split_at_s']} s, on the shared plate "
                     f"motion {r['shared_motion_max_dev_m']:.3e} m")
        else:
            extra = ""
        lines.append(f"{name:<16} {r['max_dev_m']:>12.3e} {r['rms_dev_m']:>12.3e} "
                     f"{r['final_dev_m']:>12.3e} {r['final_error_m']:>13.3e} "
                     f"{r['max_abs_angle_rad']:>10.4f}  {status_words(r)}"
                     + ("" if r.get("resolved", True) else " (not resolved)") + extra)
    return "\n".join(lines)


def format_claims(claims) -> str:
    lines = []
    for c in claims:
        nums = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                         for k, v in c["numbers"].items())
        word = {True: "agrees", False: "DISAGREES", None: "not checkable"}[c["holds"]]
        lines.append(f"[{word}] {c['claim']}: {nums}")
    return "\n".join(lines)


def format_report(summary: dict, plots: bool = True, plotted=None) -> str:
    out = ["# Model fidelity report", ""]
    if plots:
        out += ["![summary](summary.png)", ""]
    out += [f"- {v}" for v in summary.get("verdicts", {}).values()]
    out += ["", f"Wall time {summary['wall_s']:.1f} s with {summary['jobs']} job(s). "
            "Deviations are distances of the ball position (u, v) from the reference model "
            "at the same ticks (1 ms), while both balls are on the plate. The reference's "
            "own error is estimated by the same run at twice the solver steps (Richardson: "
            "their difference / (1 - 2^-p), p = 2 for Exudyn, 4 for RK4; in camera loops on "
            "the reference's own plate motion); a deviation below twice that is marked *not "
            "resolved*. Where a quantising sensor closes the loop, the runs part at the first "
            "differing reading; there the models are also compared on the reference's recorded "
            "plate motion (*shared motion*).", ""]
    for s, block in summary["scenarios"].items():
        out += [f"## {s}", "", block["description"] + ".", "",
                f"Reference: `{block['reference']}`"
                + ("" if block.get("reference_uncertainty_m") is None else
                   f" (its own error about {block['reference_uncertainty_m']:.1e} m)")
                + f". Paper: {block['paper_claim']}.", ""]
        if block.get("status", "ok") != "ok":
            out += [f"**The scenario failed**: {block['error']}", ""]
        out += [
                "| model | max dev [m] | rms dev [m] | end dev [m] | final error [m] | "
                "max angle [rad] | settling [s] | rms tracking error [m] | status |",
                "|---|---|---|---|---|---|---|---|---|"]
        for m, r in block["models"].items():
            if "max_dev_m" not in r:
                out.append(f"| {m} | - | - | - | - | - | - | - | failed: {r['error']} |")
                continue
            settle = r.get("settling_time_s", "-")
            settle = "never" if settle is None else (
                f"{settle:.2f}" if isinstance(settle, float) else settle)
            track = f"{r['rms_error_m']:.3e}" if "rms_error_m" in r else "-"
            dev = f"{r['max_dev_m']:.3e}" + ("" if r.get("resolved", True)
                                             else " (not resolved)")
            out.append(f"| {m} | {dev} | {r['rms_dev_m']:.3e} | "
                       f"{r['final_dev_m']:.3e} | {r['final_error_m']:.3e} | "
                       f"{r['max_abs_angle_rad']:.4f} | {settle} | {track} | "
                       f"{status_words(r)} |")
        split_rows = [(m, r) for m, r in block["models"].items()
                      if "sensor_split_at_s" in r and m != block["reference"]]
        if split_rows:
            out += ["", "The sensor quantises, so the closed loops part at the first differing "
                    "reading; on the reference's recorded plate motion (open loop):", "",
                    "| model | readings part at [s] | max dev before [m] | max dev on the "
                    "shared motion [m] | shared motion |", "|---|---|---|---|---|"]
            for m, r in split_rows:
                at = "never" if r["sensor_split_at_s"] is None else f"{r['sensor_split_at_s']:.3f}"
                sm = r.get("shared_motion_max_dev_m")
                smw = status_words({"status": r.get("shared_motion_status", "ok"),
                                    "status_at_s": r.get("shared_motion_status_at_s")})
                out.append(f"| {m} | {at} | {r['max_dev_before_split_m']:.3e} | "
                           f"{'-' if sm is None else f'{sm:.3e}'} | {smw} |")
        if plots and (plotted is None or s in plotted):
            out += ["", f"![{s}]({s}.png)"]
        out.append("")
    if summary["claims"]:
        out += ["## Rentsch §4.1 claims", ""]
        for c in summary["claims"]:
            nums = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                             for k, v in c["numbers"].items())
            word = {True: "agrees", False: "disagrees",
                    None: "not checkable (the ball left the plate before)"}[c["holds"]]
            out.append(f"- **{word}**: {c['claim']} "
                       f"({nums})")
        out.append("")
    return "\n".join(out)
