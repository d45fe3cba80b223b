"""``run NAME``: one named scenario, its figures of merit next to the paper's claim.

Its outcome writes DIR/trajectory.csv (time, u, v, u_ref, v_ref, the controller outputs as they
reach the servo after any delay, the plate angles), DIR/summary.json (the metrics of
cosim.studies.metrics, the paper's claim, the plant) and DIR/run.png (x-y path and time plots).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from cosim.core.artifacts import Outcome
from cosim.core.errors import ConfigurationError, CosimError
from cosim.studies.metrics import (MU_DEFAULT, assumption_break, contact_metrics,
                                   tracking_metrics)
from cosim.core.progress import TickProgress
from cosim.core.result import Result
from cosim.core.timing import Timing
from cosim.plants.fmu_plants import fmu_paths
from cosim.studies.scenarios import SCENARIOS, Scenario
from cosim.studies.systems import ANGLE_LIMIT, build

__all__ = ["run_scenario", "run_named", "scenario_metrics", "amplitude_ratio"]


def amplitude_ratio(t, y, ref, freq_hz: float, after: float) -> float:
    """|Y|/|R| at ``freq_hz`` by a least-squares sine fit over t >= after."""
    sel = t >= after
    w = 2 * math.pi * freq_hz
    basis = np.column_stack([np.sin(w * t[sel]), np.cos(w * t[sel]), np.ones(sel.sum())])
    cy = np.linalg.lstsq(basis, y[sel], rcond=None)[0]
    cr = np.linalg.lstsq(basis, ref[sel], rcond=None)[0]
    return float(np.hypot(*cy[:2]) / np.hypot(*cr[:2]))


def scenario_metrics(scn, d: dict, mu: float = MU_DEFAULT) -> dict:
    """The scenario's figures of merit from its record ``d`` (column name -> array), and
    where the plant reports its contact forces, where the contact assumption breaks."""
    if scn.family == "ker":
        from cosim.controllers.backstepping import THETA_LIMITS
        metrics = tracking_metrics(d["time"], d["u"], d["v"], d["u_ref"], d["v_ref"],
                                   angles=(d["theta_x"], d["theta_y"]))
        metrics["saturated"] = bool(any(np.abs(d[a]).max() >= lim - 1e-4 for a, lim in
                                        zip(("theta_x", "theta_y"), THETA_LIMITS)))
    else:
        metrics = tracking_metrics(d["time"], d["u"], d["v"], d["u_ref"], d["v_ref"],
                                   angles=(d["alpha"], d["beta"]), angle_limit=ANGLE_LIMIT)
    if scn.reference.get("kind") == "sine" and len(d["time"]) > 10:
        axis = scn.reference.get("axis", "v")
        metrics["amplitude_ratio"] = amplitude_ratio(d["time"], d[axis], d[f"{axis}_ref"],
                                                     scn.reference["freq_hz"],
                                                     after=scn.stop_time / 2)
    if "F_n" in d and "F_t" in d:
        metrics.update(contact_metrics(d["time"], d["F_n"], d["F_t"], mu,
                                       d.get("slip_speed")))
    return metrics


def run_scenario(name, plant: str | None = None, seed: int = 0, servo: bool = True,
                 controller=None, settings: dict | None = None, progress=False,
                 raise_on_failure: bool = True, mapping: dict | None = None,
                 coupling: str | None = None, real_time: float | None = None,
                 stop_time: float | None = None, manipulations=None,
                 live: dict | None = None, timing: dict | None = None,
                 timed: str | None = None, loops: str | None = None,
                 h: float = 1e-3) -> Result:
    """Run the named scenario and return its record with the figures of merit.

    Parameters
    ----------
    name : str or Scenario
        A scenario of ``cosim.SCENARIOS`` (``python -m cosim scenarios`` lists them), or
        a Scenario itself (e.g. one with other parameters, ``dataclasses.replace``).
    plant : str, optional
        A registered plant or an FMU path (default: the scenario's own).
    seed : int
        Seeds the sensor noise.
    servo : bool
        False drives the plant with the controller's angle directly (the ideal
        actuator of Rentsch §4.2; only for plants without angle derivatives).
    controller : callable, optional
        ``factory(ball, period) -> component`` replacing the scenario's controller: its
        inputs among ``u``, ``v``, ``u_dot``, ``v_dot``, ``u_ref``, ``v_ref`` (the
        scenario's sensor where it has one; ``theta_x``, ``theta_y`` in Ker's
        scenarios), its outputs ``alpha_cmd``, ``beta_cmd`` (``F1``, ``F2`` in Ker's).
    settings : dict, optional
        Plant settings (typed or text), over the scenario's ball and initial state.
    progress : bool or callable
        As :meth:`cosim.Master.run`.
    mapping : dict, optional
        ``{ours: theirs}`` variable names of an FMU plant.
    raise_on_failure : bool
        True (default) raises a failed run's error (with ``exc.result``); False returns
        the result with ``status`` and ``error`` set.
    coupling : {"feedthrough", "jacobi", "implicit", "strong"}, optional
        The master's coupling (docs/semantics.md, "Couplings"; default the scenario's
        own, ``feedthrough``); the seeds' loops are designed for ``feedthrough``, under
        ``jacobi`` every component adds a step.
    real_time : float, optional
        Pace the run to the wall clock at this factor (``Master.run``).
    stop_time : float, optional
        Shortens or lengthens the scenario (default: its own stop time).
    manipulations : list of (tick, input, value), optional
        Set-point changes during the run (``Master.run``); a run's own are
        ``result.manipulations``, so a run steered live replays to the same bits.
    live : dict, optional
        Serve the run in the browser while it goes (:func:`cosim.live.attach`): keys
        ``host``, ``port``, ``on_url`` (called with the page's address). The page's stop
        ends the run normally (``status "stopped"``).
    timing : dict, optional
        :class:`cosim.Timing` keyword arguments (``cosim.studies.timings``: presets and
        the text forms) for the controller, over the scenario's own timing; its latency
        replaces the delay of the controller's design.
    timed : str, optional
        The component ``timing`` is for (default the controller); another sampled
        component of the system (``camera``, ``touch``, ``reference``) takes it instead.
    loops : {None, "fixed-point", "newton"}, optional
        Solve an algebraic loop (a plant FMU with feedthrough behind the controller)
        instead of refusing it (:class:`cosim.Master`).
    h : float
        The base step (s; default the project's 1 ms); every period and delay of the
        scenario stays what it is in seconds (the coupling's own error is measured so).

    Returns
    -------
    Result
        Columns ``u``, ``v``, ``u_dot``, ``v_dot``, ``u_ref``, ``v_ref``, the commands and
        the plate angles; ``metrics`` holds settling time, errors, angle use.

    Raises
    ------
    ConfigurationError
        for an unknown scenario, a plant that cannot run it, a controller whose ports
        do not fit.
    SimulationError
        when the run fails (``exc.result`` holds the rows so far).

    Examples
    --------
    >>> import cosim
    >>> r = cosim.run_scenario("lqr-step", plant="linear")
    >>> round(r.metrics["settling_time_s"], 1) < 5.0
    True
    """
    if isinstance(name, Scenario):
        scn = name
    elif name in SCENARIOS:
        scn = SCENARIOS[name]
    else:
        raise ConfigurationError("scenario", f"unknown scenario '{name}'", variable="scenario",
                                 expected="one of: " + ", ".join(SCENARIOS))
    if timing and timed in (None, "controller"):
        scn = dataclasses.replace(scn, timing={**(scn.timing or {}), **timing})
    if coupling is not None:  # the system is built for its coupling (the servo's twin)
        scn = dataclasses.replace(scn, coupling=coupling)
    master, rec = build(scn, plant, settings, h=h, seed=seed, servo=servo,
                        controller=controller,
                        mapping=mapping)
    if timing and timed not in (None, "controller"):
        master.retime(timed, Timing(**timing))
    if loops is not None:
        master.loops = loops
    session = None
    if live is not None:
        from cosim.live import attach
        half = _edges(scn, settings)
        session = attach(master, dict(zip(rec.names, rec.signals)),
                         reference=master.components.get("reference"),
                         host=live.get("host", "127.0.0.1"), port=live.get("port", 0),
                         # a plate without edges is drawn 0.25 m about its centre
                         meta={"half_u": half[0] if math.isfinite(half[0]) else 0.25,
                               "half_v": half[1] if math.isfinite(half[1]) else 0.25,
                               "title": f"{scn.name} on {plant or scn.default_plant}"})
        if live.get("on_url") is not None:
            live["on_url"](session.url)
    error = None
    try:
        run = master.run(scn.stop_time if stop_time is None else stop_time, record=False,
                         progress=progress, real_time=real_time,
                         manipulations=manipulations)
    except CosimError as exc:
        error, run = exc, exc.result
    finally:
        if session is not None:
            session.close()
    result = rec.result(run.status, error, run.wall_s)
    result.h, result._t_end, result.events = master.h, run.t_end, run.events
    result.manipulations = list(run.manipulations)
    pace = run.metrics.get("real_time")
    if len(result):
        mu = float((settings or {}).get("contact.mu", MU_DEFAULT))
        result.metrics = scenario_metrics(scn, result.as_dict(), mu)
        if run.status in ("ended", "stopped"):  # the run ended itself: when, and why
            result.metrics.update({k: run.metrics[k] for k in
                                   ("status_at_s", "ended_by", "end_message")})
            result.metrics["ended_at_s"] = run.metrics["status_at_s"]
        if pace is not None:
            result.metrics["real_time"] = pace
        broke = assumption_break(result.metrics)
        # a run the user stopped says so (its slip or lift-off stays in the metrics)
        if broke is not None and run.status != "stopped" and (
                error is None or error.time is None or broke[1] < error.time):
            # the first thing that happened: the run went on in the model's fiction (and
            # may have failed later, in the error), say where its assumption stopped
            result.status = broke[0]
            result.metrics["status_at_s"] = broke[1]
    if error is not None:
        error.result = result
        if raise_on_failure:
            raise error
    return result


def run_named(name: str, out_dir: str | None = None, plant: str | None = None,
              seed: int = 0, servo: bool = True, settings: dict | None = None,
              plot: bool = True, animate: bool = False, coupling: str | None = None,
              real_time: float | None = None, stop_time: float | None = None,
              manipulations=None, live: dict | None = None,
              timing: dict | None = None, loops: str | None = None) -> Outcome:
    """``run NAME``: run the scenario; its :class:`~cosim.core.artifacts.Outcome` (the
    summary) writes trajectory.csv, summary.json, run.png (``plot``) and
    animation.gif (``animate``), into ``out_dir`` at once where it is given."""
    bar = TickProgress(name)
    error = None
    try:
        result = run_scenario(name, plant, seed=seed, servo=servo, settings=settings,
                              progress=bar, coupling=coupling, real_time=real_time,
                              stop_time=stop_time, manipulations=manipulations, live=live,
                              timing=timing, loops=loops)
    except CosimError as exc:
        if exc.result is None or isinstance(exc, ConfigurationError) and not len(exc.result):
            raise  # refused before the first tick: nothing to write
        error, result = exc, exc.result
    finally:
        bar.close()
    scn = SCENARIOS[name]
    coupling = coupling or scn.coupling
    summary = {"scenario": name, "description": scn.description,
               "plant": plant or scn.default_plant, "seed": seed, "servo": servo,
               "coupling": coupling, "timing": {**(scn.timing or {}), **(timing or {})} or None,
               "manipulations": [list(m) for m in result.manipulations],
               "status": result.status, "error": None if error is None else str(error),
               **result.metrics, "paper_claim": scn.paper_claim}
    files = [lambda art: art.csv("trajectory.csv", result)]
    if plot:
        files.append(lambda art: art.figure("run.png", lambda p: _plot(p, summary,
                                                                         result.as_dict())))
    if animate:
        from cosim.studies.animate import animate as _animate
        files.append(lambda art: art.figure("animation.gif", lambda p: _animate(
            p, {summary["plant"]: result.as_dict()}, title=f"{name} on {summary['plant']}",
            half_sizes=_edges(scn, settings))))
    outcome = Outcome(summary, files, seeds=[seed], coupling=coupling, data=result,
                      fmus=fmu_paths([summary["plant"]]))
    return outcome.finish(out_dir, error)


def _edges(scn, settings) -> tuple[float, float]:
    s = {**scn.plate, **(settings or {})}
    return (float(s.get("plate.half_u", np.inf)), float(s.get("plate.half_v", np.inf)))


def _plot(path, summary, d):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(11, 6))
    ax = fig.add_subplot(1, 2, 1)
    ax.plot(d["u_ref"], d["v_ref"], "k--", lw=0.8, label="reference")
    ax.plot(d["u"], d["v"], label="ball")
    ax.set_xlabel("u [m]")
    ax.set_ylabel("v [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{summary['scenario']} on {summary['plant']}")
    angles = ("theta_x", "theta_y") if "theta_x" in d else ("alpha", "beta")
    for i, (key, label) in enumerate((("u", "u [m]"), ("v", "v [m]"), ("angle", "angle [rad]"))):
        a = fig.add_subplot(3, 2, 2 * i + 2)
        if key == "angle":
            for n in angles:
                a.plot(d["time"], d[n], label=n)
        else:
            a.plot(d["time"], d[f"{key}_ref"], "k--", lw=0.8, label=f"{key}_ref")
            a.plot(d["time"], d[key], label=key)
        a.set_ylabel(label)
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    a.set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
