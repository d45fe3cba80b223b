"""``compare-models``: scenarios on several models, measured against a reference model and
against the physical ball.

This module plans the runs and assembles the rows; the runs are
:mod:`cosim.studies.cases`, every number of a row is :mod:`cosim.studies.deviation`,
the words are :mod:`cosim.studies.report` and the pictures :mod:`cosim.studies.figures`.

Per scenario: a rolling reference (the highest-ranked rolling plant present, see
:class:`cosim.plants.registry.PlantEntry`), the reference once more at twice its solver
steps (its own error bar), and, for plate and Ker scenarios, the physical ball (the
registered plant with unilateral contact of the scenario's input kind). Per model: the
headline ``max_dev_m`` over its window, ``resolved``, ``physical_max_dev_m``, the closed
loop's own figures. :func:`compare_models` returns them as a :class:`Comparison`; its
``write`` produces the files of the CLI.
"""

from __future__ import annotations

import dataclasses
import os
import time

from cosim.core.artifacts import Artifacts
from cosim.core.coupling import COUPLINGS
from cosim.core.errors import ConfigurationError, CosimError
from cosim.plants.registry import REGISTRY, physical_plant
from cosim.studies.coupling_error import (COUPLING_2H, COUPLING_H, H, coupling_runs,
                                          coupling_twin)
from cosim.studies import deviation as D
from cosim.studies.cache import Cached, default_dir as cache_dir
from cosim.studies.cases import (CachedFiles, FilesJob, ReplayJob, RunJob, job_cost,
                                 refined_settings)
from cosim.studies.claims import rentsch_41
from cosim.studies.engine import Engine, resolve_jobs
from cosim.studies.scenarios import SCENARIOS
from cosim.studies.systems import check_plant

__all__ = ["compare_models", "Comparison", "DEFAULT_SUITE", "DEFAULT_MODELS",
           "reference_for", "physical_for", "second_round", "scenario_block", "run_job",
           "FilesJob"]

DEFAULT_MODELS = ("full", "reduced", "linear", "linear-di")
DEFAULT_SUITE = ("lqr-step",) + tuple(
    f"{w}-{k}" for w in ("beam", "plate")
    for k in ("step", "step-u0.0", "pulse", "wave", "wave-10deg", "wave-u0.4", "sine")) + (
    "rentsch-lqr-sine", "rentsch-sync", "rentsch-async", "rentsch-circle", "ker-test1",
    "ker-test3")


def _kind(scn) -> str:
    """The input kind of the scenario's plants: kinematic, beam or force."""
    return REGISTRY[scn.default_plant].input_kind


def _rolling(name: str, kind: str) -> bool:
    e = REGISTRY.get(name)
    return e is not None and not e.contact and e.input_kind == kind


def reference_for(scn, models, reference: str | None = None) -> str:
    """The rolling reference of a scenario among ``models``.

    Default: the highest-ranked rolling plant of the scenario's input kind present
    (Exudyn's multibody plants rank first); where none ranks above the analytic models,
    the scenario kind's own analytic model (the full model, Ker's coupled plant, the
    nonlinear beam). A plant with unilateral contact given as ``reference`` stands for
    the physical ball of the scenario's kind (kept as it is where the kind has none)."""
    kind = _kind(scn)
    if reference is not None:
        entry = REGISTRY.get(reference)
        if entry is not None and entry.contact:
            return physical_plant(kind) or reference_for(scn, models)
        return reference
    present = [m for m in models if _rolling(m, kind)]
    best = max(present, key=lambda m: REGISTRY[m].rank, default=None)
    if best is None or REGISTRY[best].rank < 2:
        best = next(n for n, e in REGISTRY.items() if _rolling(n, kind) and e.rank == 2)
    return best


def physical_for(scn, reference: str) -> str | None:
    """The physical ball of a scenario: the plant with unilateral contact of its input
    kind (None for the beam); the reference itself where it is such a plant."""
    entry = REGISTRY.get(reference)
    if entry is not None and entry.contact:
        return reference
    return physical_plant(_kind(scn))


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
        Scenario name -> ``{"reference", "headline", "description", "paper_claim",
        "status", "error", "reference_uncertainty_m", "coupling_uncertainty_m",
        "coupling_twin", "physical", "models": {model: row}}``. A row holds the
        headline ``max_dev_m`` with ``rms_dev_m`` and ``final_dev_m`` over
        ``window_s``, ``reference_uncertainty_m`` and ``coupling_uncertainty_m`` (over
        the same window: the reference's numerics and the 1 ms coupling's own error,
        :mod:`cosim.studies.deviation`) and ``resolved``, ``physical_max_dev_m`` over
        ``physical_window_s``, the closed loop's ``final_error_m``, ``max_abs_angle_rad``, ``t_end_s``, its tracking
        figures and, where a sensor closes the loop, ``sensor_split_at_s``; ``status``,
        ``status_at_s``, ``error`` and the contact figures of the model's own run.
        ``physical`` is what the physical ball does (:func:`deviation.physical_outcome`,
        with its ``plant``), None where the scenario has none.
    claims : list of dict
        Rentsch's §4.1 claims with numbers (when the suite has those experiments).
    runs : dict
        Scenario name -> model -> record (column name -> numpy array) of the closed loops.
    wall_s : float
        The comparison's wall time (the runs, on ``jobs`` workers).
    sim_s : float
        The runs' own wall times, summed: the cost with no overhead.
    files_s : float
        The per-scenario files' own wall times (a CSV and a PNG each, made by the
        workers with ``out_dir``), summed.
    jobs : int
    tol : float
        The tolerance (m) of the verdicts and of the figure.
    """

    def __init__(self, scenarios: dict, claims: list, runs: dict, wall_s: float, jobs: int,
                 tol: float = 1e-3, run_walls: dict | None = None, files_s: float = 0.0,
                 provenance: dict | None = None, cache: dict | None = None):
        self.scenarios, self.claims, self.runs = scenarios, claims, runs
        #: the cache of runs: its folder, how many runs were reused and made (or None)
        self.cache = cache
        # the seeds, the coupling and the FMU files of summary.json's provenance
        self.provenance = dict(provenance or {})
        self.wall_s, self.jobs, self.tol, self.files_s = wall_s, jobs, tol, files_s
        # "scenario/model" (and "scenario/fine/model", ...) -> that run's own wall time
        self.run_walls = dict(run_walls or {})

    @property
    def sim_s(self) -> float:
        """The runs' own wall times, summed over the workers."""
        return sum(self.run_walls.values())

    def verdict_counts(self) -> dict:
        """Per model, the cells of each verdict: see :func:`report.verdict_counts`."""
        from cosim.studies.report import verdict_counts
        return verdict_counts(self.scenarios, self.tol)

    def verdicts(self) -> dict[str, str]:
        """One sentence per model: within the tolerance, beyond it and not resolved,
        against the rolling reference and against the physical ball."""
        from cosim.studies.report import verdict_sentences
        return verdict_sentences(self.verdict_counts(), self.tol)

    def summary(self) -> dict:
        """What summary.json holds."""
        first = next(iter(self.scenarios))
        block = self.scenarios[first]
        return {"scenario": first, "reference": block["reference"], "models": block["models"],
                "scenarios": self.scenarios, "claims": self.claims, "wall_s": self.wall_s,
                "sim_s": self.sim_s, "files_s": self.files_s, "jobs": self.jobs,
                "tol_m": self.tol, "cache": self.cache,
                "verdicts": self.verdicts()}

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
              jobs: int | None = None, scenario_files: bool = True) -> None:
        """Write DIR/report.md, DIR/summary.json, DIR/trajectories/NAME.csv and (``plot``)
        DIR/summary.png and one PNG per scenario (``scenario_files=False``: those of the
        scenarios are already written, by :func:`compare_models`' ``out_dir``)."""
        from cosim.studies import figures
        from cosim.studies.report import format_report
        os.makedirs(os.path.join(out_dir, "trajectories"), exist_ok=True)
        summary = self.summary()
        Artifacts(out_dir).summary(summary, **self.provenance)
        plotted = [s for s, b in self.scenarios.items() if b["reference"] in self.runs[s]]
        if scenario_files:
            from cosim.studies.parallel import run_jobs
            run_jobs(run_job, [FilesJob(out_dir, s, self.runs[s], self.scenarios[s]["reference"],
                                        plot and s in plotted)
                               for s in self.runs if self.runs[s]],
                     1 if jobs is None else jobs, progress=False)
        if plot:
            figures.plot_summary(os.path.join(out_dir, "summary.png"), self.scenarios,
                                 self.tol)
        with open(os.path.join(out_dir, "report.md"), "w") as fh:
            fh.write(format_report(summary, plots=plot, plotted=plotted))


# --- the jobs (run on workers) ----------------------------------------------------------

def run_job(job):
    """Runs on a worker: one job of a comparison (:class:`~cosim.studies.cases.RunJob`,
    :class:`~cosim.studies.cases.ReplayJob` or :class:`FilesJob`)."""
    return job.run()


def _keyed_job(job):
    return run_job(job[1])


def _plan(scenarios, models, reference, coupling, physical):
    """The scenarios as the comparison runs them (its coupling) and per scenario its
    reference, models and physical ball; anything unknown refused before a run."""
    from cosim.plants.registry import is_file_plant
    if isinstance(scenarios, str):
        scenarios = [scenarios]
    scenarios = list(scenarios or DEFAULT_SUITE)
    for s in scenarios:
        if s not in SCENARIOS:
            raise ConfigurationError("compare-models", f"unknown scenario '{s}'",
                                     variable="scenario", expected="one of: " + ", ".join(SCENARIOS))
    for m in list(models or ()) + ([reference] if reference else []):
        if m not in REGISTRY and not is_file_plant(m):
            raise ConfigurationError("compare-models", f"unknown model '{m}'",
                                     variable="models", expected="a path to an FMU or one "
                                     "of: " + ", ".join(REGISTRY))
    if coupling is not None and coupling not in COUPLINGS:
        raise ConfigurationError("compare-models", f"coupling {coupling!r} is unknown",
                                 variable="coupling", expected=" or ".join(COUPLINGS))
    # the scenarios as these runs run them (the coupling asked for)
    scns = {s: SCENARIOS[s] if coupling is None else dataclasses.replace(
        SCENARIOS[s], coupling=coupling) for s in scenarios}
    plan = {}
    for s in scenarios:
        scn = scns[s]
        ms = list(models) if models is not None else list(scn.models)
        ref = reference_for(scn, ms, reference)
        if ref not in ms:
            ms.insert(0, ref)
        for m in ms:  # refuse a model that cannot run the scenario before anything runs
            check_plant(scn, m)
        contact_ref = ref in REGISTRY and REGISTRY[ref].contact
        phys = physical_for(scn, ref) if physical or contact_ref else None
        plan[s] = (ref, ms, phys)
    return scns, plan


def compare_models(scenarios=None, models=None, reference: str | None = None,
                   jobs: int = 1, *, settings=None, seed: int = 0, progress: bool = False,
                   mapping: dict | None = None, tol: float = 1e-3,
                   scheduler: str | None = None, physical: bool = True,
                   out_dir: str | None = None, plot: bool = True,
                   coupling: str | None = None, coupling_error: bool = True,
                   loops: str | None = None, cache: bool | str = False) -> Comparison:
    """Run scenarios on several models and measure each against a reference model and
    against the physical ball.

    Parameters
    ----------
    scenarios : str or list of str, optional
        Scenario names (default: the built-in suite, ``DEFAULT_SUITE``).
    models : list of str, optional
        Plant names or FMU paths (default: each scenario's own list).
    reference : str, optional
        The rolling model the others are measured against (default: Exudyn where the
        scenario lists it, else the full model; Ker's coupled model for force-driven
        scenarios, the nonlinear beam for the beam). It is added to the models if
        missing. A plant with unilateral contact (``exudyn-contact``) makes the physical
        ball the reference; then no second physical run is made.
    jobs : int
        Worker processes (1: this process, 0: every core).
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
    physical : bool
        Also run the physical ball (unilateral contact) in every plate and Ker
        scenario and measure each model against it (default True).
    out_dir : str, optional
        Also write the files of :meth:`Comparison.write` there; the per-scenario
        figures and trajectories are then made by the workers while the second round
        of runs goes on.
    plot : bool
        With ``out_dir``: draw the figures (default True).
    coupling : {"feedthrough", "jacobi", "implicit", "strong"}, optional
        Every run's coupling (docs/semantics.md, "Couplings"; default the scenarios'
        own, ``feedthrough``).
    coupling_error : bool
        Measure the coupling's own error (``coupling_uncertainty_m``: the scenario on
        the reference's analytic twin at h and 2h; default True).
    loops : {None, "fixed-point", "newton"}, optional
        Solve the algebraic loops a model's FMU with feedthrough closes (every run of
        the models; :class:`cosim.Master`).
    cache : bool or str
        Reuse the runs a comparison made before with the same code, scenario, settings,
        seed, FMUs and coupling (:mod:`cosim.studies.cache`): True for its default
        folder, a folder's path, False (the default here; the command line's default is
        True) to run everything; the numbers are the same either way.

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
    >>> c = cosim.compare_models(["lqr-step"], models=["full", "linear"], physical=False)
    >>> c.scenarios["lqr-step"]["models"]["linear"]["max_dev_m"] < 0.01
    True
    """
    from cosim.plants.fmu_plants import fmu_paths, is_fmu_plant
    settings = dict(settings or {})
    scns, plan = _plan(scenarios, models, reference, coupling, physical)

    def fmu_map(m):
        return mapping if is_fmu_plant(m) else None

    runs_a = {}  # (scenario, model) -> task: the closed loops and the physical balls
    for s, (ref, ms, phys) in plan.items():
        for m in ms + ([phys] if phys is not None and phys not in ms else []):
            runs_a[(s, m)] = RunJob(scns[s], m, settings, seed, fmu_map(m), loops=loops)
        if coupling_error:  # the coupling's own error: the twin at h and at 2h
            twin = coupling_twin(scns[s])
            if twin not in ms:
                runs_a[(s, COUPLING_H)] = RunJob(scns[s], twin, settings, seed)
            runs_a[(s, COUPLING_2H)] = RunJob(scns[s], twin, settings, seed, h=2 * H)
    folder = (cache_dir() if cache is True else os.fspath(cache)) if cache else None

    def cached(job):  # a run (or a scenario's files) from the cache, where it is there
        if folder is None:
            return job
        return (CachedFiles if isinstance(job, FilesJob) else Cached).of(job, folder)
    runs_a = {k: cached(j) for k, j in runs_a.items()}
    t_start = time.perf_counter()
    workers = resolve_jobs(jobs)
    out_a, out_b = {}, {}
    waiting = {s: {m for (s2, m) in runs_a if s2 == s} for s in plan}

    def more(job, value):
        key = job[0]
        if key not in runs_a:  # a second-round job
            return []
        if value.exit_code == 2 and key[1] not in (COUPLING_H, COUPLING_2H):
            raise RefusedInput(value.error)  # bad input (a setting, a mapping): no more
        s, m = key
        waiting[s].discard(m)
        if waiting[s]:
            return []
        ref, ms, phys = plan[s]
        return [(k, cached(j)) for k, j in second_round(
            scns[s], ref, ms, phys, out_a, settings, seed, fmu_map,
            files=out_dir and (out_dir, plot)).items()]

    # the engine's jobs are (key, task); the keys of runs_a are the first round's; the
    # local workers stop while the rows and files are made
    with Engine(scheduler, min(workers, len(runs_a)), close_later=True) as engine:
        for (key, _), value in engine.stream(_keyed_job, list(runs_a.items()), more,
                                             cost=lambda job: job_cost(job[1]),
                                             desc="compare-models", progress=progress):
            (out_a if key in runs_a else out_b)[key] = value
    wall = time.perf_counter() - t_start
    try:  # the workers' close (close_later) ends before this returns
        report, closed = {}, {}
        for s, (ref, ms, phys) in plan.items():
            report[s], closed[s] = scenario_block(scns[s], ref, ms, phys, out_a, out_b)
        claims = []
        ok_runs = {s: r for s, r in closed.items() if report[s]["status"] == "ok"}
        if all(f"beam-{k}" in ok_runs for k in ("step", "step-u0.0", "wave")):
            claims += rentsch_41(ok_runs, "beam", "beam", "beam-linear")
        if all(f"plate-{k}" in ok_runs for k in ("step", "step-u0.0", "wave")):
            claims += rentsch_41(ok_runs, "plate", "full", "linear")
            claims += rentsch_41(ok_runs, "plate", "reduced", "linear-di")
        c = Comparison(report, claims, closed, wall, workers if scheduler is None else 0,
                       tol, provenance={"seeds": [seed], "coupling": coupling or ", ".join(
                           sorted({scn.coupling for scn in scns.values()})),
                                        "fmus": fmu_paths({m for _, ms, _ in plan.values()
                                                           for m in ms})},
                       run_walls={"/".join(k).rstrip("/"): o.wall_s
                                       for k, o in (*out_a.items(), *out_b.items())
                                       if k[1:2] != ("files",)},
                       files_s=sum(o.files_s for k, o in out_b.items()
                                   if k[1:2] == ("files",)),
                       cache=_cache_info(folder, out_a, out_b))
        if out_dir is not None:
            c.write(out_dir, plot=plot, scenario_files=False)
    finally:
        engine.join()
    return c


def _cache_info(folder, out_a: dict, out_b: dict) -> dict | None:
    """The cache's folder and how many of the runs it gave (None without a cache)."""
    if folder is None:
        return None
    done = [o for k, o in (*out_a.items(), *out_b.items()) if k[1:2] != ("files",)]
    files = [o for k, o in out_b.items() if k[1:2] == ("files",)]
    return {"dir": folder, "runs": len(done),
            "reused": sum(bool(getattr(o, "cached", False)) for o in done),
            "files": len(files), "files_reused": sum(o.cached for o in files)}


def second_round(scn, ref: str, ms: list, phys: str | None, out_a: dict, settings: dict,
                 seed: int, fmu_map=lambda m: None, refine: bool = True,
                 files: tuple | None = None) -> dict:
    """The runs that need the first round's records of scenario ``scn``: (``refine``)
    the reference at twice its solver steps over the reference's window; in
    shared-motion scenarios each model on the reference's (and the physical ball's)
    recorded plate motion; with ``files`` = (out_dir, plot) the scenario's files.

    ``out_a`` maps (scenario name, model) to :func:`run_case`'s result for ``ms`` and
    ``phys``; returns key -> job for :func:`run_job`, keys (name, kind, model)."""
    s, rc = scn.name, out_a[(scn.name, ref)]
    jobs_b = {}
    if files:  # the scenario's files need only the first round
        closed = {m: {k: out_a[(s, m)].data[k] for k in _DRAWN}
                  for m in ms if out_a[(s, m)].has_rows()}
        if closed:
            jobs_b[(s, "files", "")] = FilesJob(files[0], s, closed, ref,
                                                files[1] and _ran(rc))
    if not _ran(rc):
        return jobs_b
    contact_ref = ref in REGISTRY and REGISTRY[ref].contact
    ref_end = None if contact_ref else D.assumption_end(rc)
    upto = None if ref_end is None else ref_end + 0.002
    fine = refined_settings(ref, settings) if refine else None
    shared = scn.headline == "shared motion"
    ref_motion = _motion(rc.data, scn)
    if fine is not None:
        jobs_b[(s, "fine", ref)] = (ReplayJob(scn, ref, ref_motion, fine, None, upto)
                                    if shared else RunJob(scn, ref, fine, seed, None, upto))
    if shared:
        for m in ms:
            if m != ref and _ran(out_a[(s, m)]):
                jobs_b[(s, "shared", m)] = ReplayJob(scn, m, ref_motion, settings,
                                                     fmu_map(m), upto)
        pc = out_a.get((s, phys)) if phys is not None else None
        if pc is not None and _ran(pc) and phys != ref:
            phys_motion = _motion(pc.data, scn)
            for m in ms:
                if m != phys and _ran(out_a[(s, m)]):
                    jobs_b[(s, "physical", m)] = ReplayJob(scn, m, phys_motion, settings,
                                                           fmu_map(m), None)
    return jobs_b


#: the columns the scenario files draw and write (the jobs carry no more than that)
_DRAWN = ("time", "u", "v", "u_ref", "v_ref")


def _motion(data: dict, scn) -> dict:
    """The columns of a record that drive a plant of the scenario's input kind."""
    return {k: data[k] for k in ("time",) + REGISTRY[scn.default_plant].inputs if k in data}


def _ran(case) -> bool:
    return case is not None and case.ran()


def scenario_block(scn, ref: str, ms: list, phys: str | None, out_a: dict,
                   out_b: dict) -> tuple[dict, dict]:
    """The report's block of scenario ``scn`` (its rows, see :class:`Comparison`) and its
    closed-loop records, from the first round's runs ``out_a`` and the second round's
    ``out_b`` (:func:`second_round`)."""
    s = scn.name
    rc = out_a[(s, ref)]
    entry = REGISTRY.get(ref)
    contact_ref = entry is not None and entry.contact
    shared = scn.headline == "shared motion"
    block = {"reference": ref, "headline": scn.headline, "description": scn.description,
             "paper_claim": scn.paper_claim, "status": "ok", "error": None,
             "reference_uncertainty_m": None, "coupling_uncertainty_m": None,
             "coupling_twin": None, "physical": None, "models": {}}
    runs = {m: out_a[(s, m)].data for m in ms if out_a[(s, m)].has_rows()}
    if not _ran(rc):
        block["status"] = "failed"
        block["error"] = f"reference '{ref}' failed: {rc.error}"
    ref_data = rc.data
    ref_end = None if contact_ref else D.assumption_end(rc)
    fine = out_b.get((s, "fine", ref))
    fine_ok = fine is not None and fine.has_rows()
    twin_runs = coupling_runs(scn, out_a)
    order = entry.order if entry is not None else 4
    pc = out_a.get((s, phys)) if phys is not None else None
    if pc is not None and _ran(pc):
        block["physical"] = {"plant": phys, **D.physical_outcome(pc)}
    elif pc is not None:
        block["physical"] = {"plant": phys, "outcome": None, "error": pc.error}
    for m in ms:
        case = out_a[(s, m)]
        row = {"status": case.status, "status_at_s": case.status_at_s,
               "error": case.error or (block["error"] if m != ref else None)}
        if block["status"] != "ok" or m not in runs:
            row["status"] = "failed"
            block["models"][m] = row
            continue
        run = runs[m]
        if shared and m != ref:
            rep = out_b.get((s, "shared", m))
            if rep is None or not rep.has_rows():
                row.update({"status": "failed", "error": (rep.error if rep else None)
                            or "no run on the reference's plate motion"})
                block["models"][m] = row
                continue
            head = rep.data
            row["shared_motion_status"] = rep.status
            row["shared_motion_status_at_s"] = rep.status_at_s
        else:
            head = run  # the reference on its own plate motion is its closed loop
        row.update(D.headline(head, ref_data, ref_end))
        row.update(D.closed_loop_figures(run, ref_data, scn.family != "open-loop"))
        if fine_ok:
            row["reference_uncertainty_m"] = D.uncertainty(ref_data, fine.data,
                                                           row["window_s"], order)
        else:
            row["reference_uncertainty_m"] = None
        row["coupling_uncertainty_m"] = (None if twin_runs is None else
                                         D.coupling_uncertainty(*twin_runs, row["window_s"]))
        row["resolved"] = (None if m == ref else
                           D.is_resolved(row["max_dev_m"], row["reference_uncertainty_m"],
                                         row["coupling_uncertainty_m"]))
        if block["physical"] is not None and block["physical"]["outcome"] is not None:
            phys_data = pc.data
            if shared and phys != ref:
                rep = out_b.get((s, "physical", m))
                mine = None if rep is None else rep.data
            else:
                mine = run
            if m == phys:
                mine = phys_data
            if mine is not None and len(mine["time"]):
                row.update(D.physical(mine, phys_data))
        row.update(case.contact)
        block["models"][m] = row
    ref_row = block["models"].get(ref, {})
    block["reference_uncertainty_m"] = ref_row.get("reference_uncertainty_m")
    block["coupling_uncertainty_m"] = ref_row.get("coupling_uncertainty_m")
    block["coupling_twin"] = coupling_twin(scn) if twin_runs is not None else None
    block["window_s"] = ref_row.get("window_s")
    return block, runs
