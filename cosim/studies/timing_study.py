"""``timing SCENARIO``: how a design fares under the timing it will really get.

N seeded Monte Carlo runs of a scenario with a :class:`cosim.Timing` on one of its
sampled components (default its controller), here, on local workers or on a Dask
cluster (as sweeps run). Each run's figures of merit and its quadratic cost

    J = sum_n h (x_n' Q x_n + u_n' R u_n)

over the recorded ticks n, x_n the tracking error (u - u_ref, u_dot, v - v_ref, v_dot),
u_n the commands as they reach the servo or plant (alpha_cmd, beta_cmd; F1, F2 in
Ker's scenarios), with the controller's design weights: for Rentsch's LQR (§4.2,
eq 4.11) Q = q C'C on each axis (q on the position error) and R = r; for controllers
designed without weights q = 1, r = 0 (the integral square error), or ``weights=``.

Where the loop is linear -- the linear plant ``linear-di`` (Rentsch eq 3.71) without
the servo, the LQR state feedback, the true state measured, a reference of steps at
whole periods -- the expected cost is also computed exactly, by the jump-linear
analysis of :mod:`cosim.studies.timing_cost`, beside the runs' mean.

The outcome writes DIR/runs.csv (a row a run), DIR/summary.json (each metric's mean,
standard error and 5/50/95 % quantiles, ``cost_mean``, ``cost_se``, ``expected_cost``)
and DIR/timing.png (the distributions of the cost and the settling time, the exact
expectation marked).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from cosim.core.artifacts import Outcome
from cosim.core.errors import ConfigurationError
from cosim.core.ticks import to_ticks
from cosim.core.timing import Timing
from cosim.studies.scenarios import SCENARIOS, Scenario

__all__ = ["timing_study", "TimingJob", "run_cost", "design_weights", "linear_loop"]

#: the figures of merit summarised over the runs (where a run has them)
METRICS = ("cost", "settling_time_s", "max_error_after_2s_m", "rms_error_m",
           "final_error_m", "max_abs_angle_rad")


def design_weights(scn: Scenario) -> tuple[float, float, str]:
    """(q, r, where from) of the scenario's controller: the LQR's own (Rentsch eq
    4.11: Q = q C'C, R = r), else the integral square error (q = 1, r = 0)."""
    spec = scn.controller or {}
    if spec.get("kind") == "lqr":
        return float(spec.get("q", 10.0)), float(spec.get("r", 1.0)), "the LQR's design"
    return 1.0, 0.0, "the integral square error (the controller has no design weights)"


def run_cost(d: dict, family: str, q: float, r: float, h: float) -> float:
    """J = sum_n h (q |position error|^2 + r |commands|^2) of a record ``d``."""
    err = (np.asarray(d["u"]) - d["u_ref"]) ** 2 + (np.asarray(d["v"]) - d["v_ref"]) ** 2
    cmds = ("F1", "F2") if family == "ker" else ("alpha_cmd", "beta_cmd")
    effort = sum(np.asarray(d[c]) ** 2 for c in cmds)
    return float(h * (q * np.sum(err) + r * np.sum(effort)))


@dataclass(frozen=True)
class TimingJob:
    """One seeded run of the study (plain data: it runs on any worker)."""
    scenario: Scenario
    plant: str | None
    servo: bool
    component: str | None
    timing: dict
    seed: int
    weights: tuple

    def run(self) -> dict:
        from cosim.studies.run import run_scenario
        t0 = time.perf_counter()
        row = {"seed": self.seed}
        # refused input raises (the study is refused with it); a failed run is a row
        r = run_scenario(self.scenario, self.plant, seed=self.seed, servo=self.servo,
                         timing=self.timing, timed=self.component, raise_on_failure=False)
        row["status"] = r.status
        row["error"] = None if r.error is None else str(r.error)
        if len(r) and r.error is None:
            row["cost"] = run_cost(r.as_dict(), self.scenario.family, *self.weights, r.h)
            row.update({k: r.metrics.get(k) for k in METRICS if k != "cost"})
        row["wall_s"] = time.perf_counter() - t0
        return row


def _run(job: TimingJob) -> dict:
    return job.run()


def linear_loop(scn: Scenario, plant: str, servo: bool, component: str | None,
                timing: dict, settings: dict | None = None):
    """The loop's exact jump-linear form for :func:`cosim.studies.timing_cost.
    expected_cost` as keyword arguments, or a sentence saying why it is not linear."""
    why = []
    if scn.family != "robot":
        why.append("a force-driven or open-loop scenario")
    if plant != "linear-di":
        why.append(f"the plant {plant} (only linear-di is linear without the servo)")
    if servo:
        why.append("the servo (its acceleration limit); run with --no-servo")
    if (scn.controller or {}).get("kind") != "lqr":
        why.append("a controller that is not the LQR state feedback")
    if scn.sensor is not None:
        why.append("a camera between plant and controller")
    if component not in (None, "controller"):
        why.append(f"the timing on {component}, not the controller")
    if "trace" in timing:
        why.append("a trace (no distribution)")
    if scn.actuation_delay:
        why.append("an actuation delay")
    ref = scn.reference or {}
    if ref.get("kind") != "step":
        why.append(f"a {ref.get('kind')} reference (steps only)")
    if why:
        return "not computed: " + "; ".join(why)
    from cosim.controllers.design import plate_axis_plant
    from cosim.controllers.registry import controller_factory
    from cosim.models import Ball
    from cosim.models.ball import G
    from cosim.studies.scenarios import RENTSCH_BALL
    from cosim.studies.systems import plant_settings
    st = plant_settings(scn, plant, settings)
    if float(st.get("g", G)) != G:
        return "not computed: a gravity other than the design's"
    ball = Ball.from_settings(st, RENTSCH_BALL)
    h = 1e-3  # the base step systems.build runs a scenario at
    period = to_ticks("controller", "period", scn.controller_period, h, allow_zero=False)
    t0 = round(ref["t0"] / h)
    if t0 % period:
        return "not computed: a reference step off the controller's sample ticks"
    ctrl = controller_factory(scn.controller, (0.0, 0.0))(ball, scn.controller_period)
    # x = (u, u_dot, v, v_dot), commands (alpha, beta): u'' = c g beta, v'' = -c g alpha
    pu, pv = plate_axis_plant(ball, "u"), plate_axis_plant(ball, "v")
    A = np.zeros((4, 4))
    A[:2, :2], A[2:, 2:] = np.asarray(pu.A), np.asarray(pv.A)
    B = np.zeros((4, 2))
    B[:2, 1], B[2:, 0] = np.asarray(pu.B)[:, 0], np.asarray(pv.B)[:, 0]
    K = np.zeros((2, 4))
    K[0, 2:], K[1, :2] = ctrl.K_v, ctrl.K_u
    Gf = np.array([[0.0, ctrl.k0_v], [ctrl.k0_u, 0.0]])
    S = np.zeros((4, 2))
    S[0, 0], S[2, 1] = 1.0, 1.0
    x0 = [float(st.get(k, 0.0)) for k in ("u0", "u_dot0", "v0", "v_dot0")]
    reference = {"G": Gf, "S": S, "r0": [ref["u_from"] if t0 > 0 else ref["u_to"],
                                         ref["v_from"] if t0 > 0 else ref["v_to"]],
                 "steps": [(t0, [ref["u_to"], ref["v_to"]])] if t0 > 0 else []}
    return {"A": A, "B": B, "K": K, "h": h, "period": period, "x0": x0,
            "stop": scn.stop_time, "reference": reference}


def _stats(values) -> dict | None:
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], float)
    if not len(x):
        return None
    q = np.quantile(x, [0.05, 0.5, 0.95])
    return {"mean": float(x.mean()), "se": float(x.std(ddof=1) / math.sqrt(len(x)))
            if len(x) > 1 else None, "q05": float(q[0]), "q50": float(q[1]),
            "q95": float(q[2]), "n": int(len(x))}


def timing_study(scenario, plant: str | None = None, servo: bool = True,
                 component: str | None = None, timing: dict | None = None,
                 runs: int = 100, seed: int = 0, jobs: int = 1,
                 scheduler: str | None = None, weights: tuple | None = None,
                 progress: bool = True, plot: bool = True,
                 out_dir: str | None = None) -> Outcome:
    """Run the timing study (see the module's docstring).

    Parameters
    ----------
    scenario : str or Scenario
        A closed-loop scenario.
    plant : str, optional
        The plant (default the scenario's own).
    servo : bool
        False: the controller's angle straight to the plant (``linear-di``).
    component : str, optional
        The sampled component the timing is for (default the controller).
    timing : dict
        :class:`cosim.Timing` keyword arguments (``cosim.studies.timings.parse_timing``
        turns the command line's text and presets into them).
    runs : int
        Monte Carlo runs, seeds ``seed`` .. ``seed + runs - 1``.
    jobs, scheduler
        Where the runs go (:func:`cosim.studies.parallel.run_jobs`): ``jobs`` local
        processes (0: one a core, 1: this process) or a Dask scheduler's workers.
    weights : (q, r), optional
        The cost's weights (default, and where one is None: :func:`design_weights`).
    progress, plot : bool
        A progress bar; write timing.png.
    out_dir : str, optional
        Write runs.csv, summary.json and timing.png there.

    Returns
    -------
    Outcome
        The summary; ``.data`` the runs' rows.

    Examples
    --------
    >>> import cosim
    >>> s = cosim.timing_study("lqr-step", plant="linear-di", servo=False,
    ...                        timing={"latency": 0.005}, runs=2, progress=False)
    >>> abs(s["expected_cost"] / s["cost"]["mean"] - 1) < 1e-9  # a fixed timing
    True
    """
    from cosim.studies.parallel import run_jobs
    scn = SCENARIOS.get(scenario) if isinstance(scenario, str) else scenario
    if scn is None:
        raise ConfigurationError("scenario", f"unknown scenario '{scenario}'",
                                 variable="scenario", expected="one of: " + ", ".join(SCENARIOS))
    if scn.family == "open-loop":
        raise ConfigurationError("scenario", f"scenario '{scn.name}' is open loop",
                                 variable="scenario", expected="a closed-loop scenario")
    if int(runs) != runs or runs < 1:
        raise ConfigurationError("timing", f"runs={runs!r}", variable="runs",
                                 expected="a positive whole number of runs")
    timing = dict(timing or {})
    Timing(**timing)  # refused here, in one line, rather than in every run
    plant = plant or scn.default_plant
    q, r, wfrom = design_weights(scn)
    if weights is not None:  # either may be None: the design's
        q, r = (q if weights[0] is None else float(weights[0]),
                r if weights[1] is None else float(weights[1]))
        wfrom = "given"
    jobs_ = [TimingJob(scn, plant, servo, component, timing, seed + i, (q, r))
             for i in range(int(runs))]
    t0 = time.perf_counter()
    rows = run_jobs(_run, jobs_, workers=jobs, desc=f"timing {scn.name}",
                    progress=progress, scheduler=scheduler)
    wall = time.perf_counter() - t0
    ok = [row for row in rows if row["status"] == "ok" and "cost" in row]
    summary = {"scenario": scn.name, "plant": plant, "servo": servo,
               "component": component or "controller", "timing": timing,
               "runs": len(rows), "seeds": [seed, seed + int(runs) - 1],
               "ok": len(ok), "failed": len(rows) - len(ok),
               "weights": {"q": q, "r": r, "from": wfrom},
               **{m: _stats(row.get(m) for row in ok) for m in METRICS}}
    summary["cost_mean"] = summary["cost"]["mean"] if summary["cost"] else None
    summary["cost_se"] = summary["cost"]["se"] if summary["cost"] else None
    loop = linear_loop(scn, plant, servo, component, timing)
    if isinstance(loop, str):
        summary["expected_cost"], summary["expected_cost_note"] = None, loop
    else:
        from cosim.studies.timing_cost import expected_cost
        Q = np.diag([q, 0.0, q, 0.0])
        R = np.diag([r, r])
        try:
            summary["expected_cost"] = expected_cost(timing=Timing(**timing), Q=Q, R=R,
                                                     **loop)
            summary["expected_cost_note"] = ("exact: the jump-linear analysis of the loop "
                                             "(cosim.studies.timing_cost)")
        except ConfigurationError as exc:  # a timing the analysis does not cover
            summary["expected_cost"] = None
            summary["expected_cost_note"] = f"not computed: {exc.detail}"
        if summary["cost_se"] and summary["expected_cost"] is not None:
            summary["expected_cost_in_se"] = ((summary["cost_mean"] - summary["expected_cost"])
                                              / summary["cost_se"])
    summary["wall_s"] = wall
    columns = ["seed", "status", *METRICS, "error", "wall_s"]
    files = [lambda art: art.table("runs.csv", [{c: row.get(c) for c in columns}
                                                for row in rows], columns)]
    if plot and ok:
        files.append(lambda art: art.figure("timing.png", lambda p: _plot(p, summary, ok)))
    return Outcome(summary, files, seeds=[seed, seed + int(runs) - 1], coupling=scn.coupling,
                   data=rows).finish(out_dir)


def _plot(path, summary, rows) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, label in ((axes[0], "cost", "cost J"),
                           (axes[1], "settling_time_s", "settling time [s]")):
        x = [row[key] for row in rows if row.get(key) is not None]
        if x:
            ax.hist(x, bins=min(40, max(5, len(x) // 5)), color="0.6")
        st = summary.get(key)
        if st:
            ax.axvline(st["mean"], color="C0", label=f"mean {st['mean']:.4g}")
        if key == "cost" and summary.get("expected_cost") is not None:
            ax.axvline(summary["expected_cost"], color="C3", ls="--",
                       label=f"exact E[J] {summary['expected_cost']:.4g}")
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        if ax.get_legend_handles_labels()[0]:
            ax.legend()
    fig.suptitle(f"{summary['scenario']} on {summary['plant']}: {summary['runs']} runs, "
                 f"timing of {summary['component']} {summary['timing']}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
