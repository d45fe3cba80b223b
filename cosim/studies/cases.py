"""The runs a comparison is made of: one scenario on one model, and one model driven open
loop by another run's recorded plate motion; and a scenario's files, the other job a
worker does for a comparison.

Both return plain data (column name -> array and what became of the run), so they run on
any worker; :mod:`cosim.studies.deviation` measures them and
:mod:`cosim.studies.compare` plans them, as jobs: :class:`RunJob` and :class:`ReplayJob`
(frozen dataclasses that a worker runs with ``job.run()``).
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.core.errors import ConfigurationError, CosimError
from cosim.plants.registry import REGISTRY
from cosim.studies.cache import Cached, digest
from cosim.studies.run import run_scenario
from cosim.studies.scenarios import SCENARIOS

__all__ = ["run_case", "replay_case", "refined_settings", "CONTACT_KEYS", "Case", "RunJob",
           "ReplayJob", "FilesJob", "FilesDone", "CachedFiles", "job_cost"]

#: the contact figures of a run (cosim.studies.metrics.contact_metrics)
CONTACT_KEYS = ("min_normal_force_n", "max_friction_demand", "contact_lost_at_s", "slip_at_s")


@dataclass(frozen=True)
class Case:
    """What became of one job's run: its record and how it ended (plain data, so it
    travels back from any worker).

    Attributes
    ----------
    data : dict or None
        Column name -> array; None where the run was refused before its first tick.
    status : str
        ``ok``, ``failed``, ``off-plate``, ``ended``, or ``contact-lost`` / ``slip``
        where the model's contact assumption broke first.
    status_at_s : float or None
        When (None for ok).
    error : str or None
        The error's one line.
    wall_s : float
        The run's own wall time.
    ended, ended_at_s : str or None, float or None
        How the run itself ended (``ok``, ``off-plate``, ``failed``, ``ended``) and
        when (None for ok); a replay says nothing of it.
    contact : dict
        The contact figures (:data:`CONTACT_KEYS`).
    exit_code : int
        0, 1 for a failed run, 2 for refused input.
    cached : bool
        Read from compare-models' cache of runs (:mod:`cosim.studies.cache`).
    """
    data: dict | None
    status: str
    status_at_s: float | None = None
    error: str | None = None
    wall_s: float = 0.0
    ended: str | None = None
    ended_at_s: float | None = None
    contact: dict = field(default_factory=dict)
    exit_code: int = 0
    cached: bool = False

    @classmethod
    def failed(cls, error: str, wall_s: float, at: float | None = None,
               exit_code: int = 1, ended: str | None = "failed") -> "Case":
        """A run that has no record: refused, or its plant failed while built."""
        return cls(None, "failed", at, error, wall_s, ended, at, {}, exit_code)

    def has_rows(self, n: int = 0) -> bool:
        """Whether the record holds more than ``n`` rows."""
        return self.data is not None and len(self.data["time"]) > n

    def ran(self) -> bool:
        """Whether the run got past its first tick and did not fail (a run whose
        contact assumption broke, or whose ball left the plate, ran)."""
        return self.has_rows(1) and self.status != "failed"


def _scenario(scenario, stop_time: float | None):
    scn = SCENARIOS[scenario] if isinstance(scenario, str) else scenario
    if stop_time is not None and stop_time < scn.stop_time:
        scn = dataclasses.replace(scn, stop_time=stop_time)
    return scn


def run_case(scenario, model: str, settings=None, seed: int = 0,
             mapping: dict | None = None, stop_time: float | None = None,
             h: float = 1e-3, loops: str | None = None) -> Case:
    """One scenario (a name or a Scenario) on one model.

    Parameters
    ----------
    scenario : str or Scenario
    model : str
        A registered plant or an FMU path.
    settings : dict, optional
        Plant settings over the scenario's.
    seed : int
        Seeds the sensor noise.
    mapping : dict, optional
        ``{ours: theirs}`` names of an FMU model.
    stop_time : float, optional
        End the run earlier than the scenario does (a run needed only up to a time).
    h : float
        The base step (s; default 1 ms).
    loops : {None, "fixed-point", "newton"}, optional
        Solve algebraic loops (:class:`cosim.Master`).

    Returns
    -------
    Case
        A failed run keeps its rows.
    """
    t0 = time.perf_counter()
    try:
        r = run_scenario(_scenario(scenario, stop_time), model, seed=seed, settings=settings,
                         mapping=mapping, raise_on_failure=False, h=h, loops=loops)
    except CosimError as exc:  # refused before the first tick
        return Case.failed(str(exc), time.perf_counter() - t0, exit_code=exc.exit_code)
    err = r.error
    contact = {k: r.metrics.get(k) for k in CONTACT_KEYS if k in r.metrics}
    ended = "ok" if err is None else getattr(err, "status", "failed")
    return Case(data={k: np.asarray(v).copy() for k, v in r.as_dict().items()},
                error=None if err is None else str(err), status=r.status,
                status_at_s=(r.metrics.get("status_at_s")
                             if r.status in ("contact-lost", "slip", "ended")
                             else None if err is None else err.time),
                ended="ended" if "ended_at_s" in r.metrics else ended,
                ended_at_s=r.metrics.get("ended_at_s", None if err is None else err.time),
                contact=contact, wall_s=time.perf_counter() - t0,
                exit_code=0 if err is None else err.exit_code)


def replay_case(scenario, model: str, motion: dict, settings=None,
                mapping: dict | None = None, stop_time: float | None = None) -> Case:
    """``model`` driven open loop by the plate motion recorded in ``motion`` (another
    run's record: the servo's angles, rates and accelerations, or Ker's actuator
    forces), from the scenario's initial state: two plants on the same input, which a
    quantising sensor cannot make part.

    Returns
    -------
    Case
        ``data`` holds ``time``, ``u``, ``v``; ``status`` is ``ok``, ``off-plate`` or
        ``failed``.
    """
    from cosim.blocks.sources import Replay
    from cosim.core.master import Master
    from cosim.plants import registry
    from cosim.studies.systems import plant_settings
    t0 = time.perf_counter()
    scn = _scenario(scenario, None)
    m = Master(coupling=scn.coupling)
    p = m.add(registry.plant(model, plant_settings(scn, model, settings), mapping=mapping))
    missing = [s for s in p.inputs if s not in motion]
    if missing:
        raise ConfigurationError(model, f"the recorded motion has no '{missing[0]}'",
                                 variable=missing[0], expected="a record of the plant's "
                                 "inputs: " + ", ".join(p.inputs))
    m.add(Replay("motion", {s: motion[s] for s in p.inputs}))
    for s in p.inputs:
        m.connect(f"motion.{s}", f"plant.{s}")
    stop = float(motion["time"][-1])
    if stop_time is not None:
        stop = min(stop, stop_time)
    status, at, error = "ok", None, None
    try:
        r = m.run(stop, record=["plant.u", "plant.v"])
    except CosimError as exc:
        r, status, at, error = exc.result, getattr(exc, "status", "failed"), exc.time, str(exc)
    return Case({"time": np.asarray(r.time).copy(), "u": np.asarray(r["plant.u"]).copy(),
                 "v": np.asarray(r["plant.v"]).copy()}, status, at, error,
                time.perf_counter() - t0)


def refined_settings(model: str, settings: dict) -> dict | None:
    """The settings that run ``model`` at a finer numerical resolution (twice the solver
    steps per tick, by the knob its registry entry declares), or None where the model has
    no such knob (a user's FMU)."""
    entry = REGISTRY.get(model)
    if entry is None or entry.refine_key is None:
        return None
    key = entry.refine_key
    return {**settings, key: 2 * int(float(settings.get(key, 1)))}


@dataclass(frozen=True)
class RunJob:
    """A job of :func:`run_case`: ``scenario`` (a name or a Scenario) on ``model``."""
    scenario: Any
    model: str
    settings: dict | None = None
    seed: int = 0
    mapping: dict | None = None
    stop_time: float | None = None
    h: float = 1e-3
    loops: str | None = None

    def run(self) -> Case:
        return run_case(self.scenario, self.model, self.settings, self.seed, self.mapping,
                        self.stop_time, self.h, self.loops)


@dataclass(frozen=True)
class ReplayJob:
    """A job of :func:`replay_case`: ``model`` on the recorded ``motion``; a model
    refused at set-up is a failed case."""
    scenario: Any
    model: str
    motion: dict
    settings: dict | None = None
    mapping: dict | None = None
    stop_time: float | None = None

    def run(self) -> Case:
        try:
            return replay_case(self.scenario, self.model, self.motion, self.settings,
                               self.mapping, self.stop_time)
        except CosimError as exc:  # refused at set-up
            return Case.failed(str(exc), 0.0, exit_code=0, ended=None)


def _scenario_files(out_dir: str, scenario: str, runs: dict, reference: str,
                    plot: bool) -> "FilesDone":
    """DIR/trajectories/SCENARIO.csv and (``plot``) DIR/SCENARIO.png of one scenario."""
    from cosim.studies import figures
    from cosim.studies.report import write_trajectories
    t0 = time.perf_counter()
    os.makedirs(os.path.join(out_dir, "trajectories"), exist_ok=True)
    write_trajectories(os.path.join(out_dir, "trajectories", f"{scenario}.csv"), runs)
    if plot:
        figures.plot_scenario(os.path.join(out_dir, f"{scenario}.png"), scenario, runs,
                              reference)
    return FilesDone(time.perf_counter() - t0)


@dataclass(frozen=True)
class FilesDone:
    """A :class:`FilesJob` done: its own wall time; ``cached``: copied from the cache."""
    files_s: float
    cached: bool = False


@dataclass(frozen=True)
class FilesJob:
    """A job of :func:`_scenario_files`: a scenario's trajectories and figure."""
    out_dir: str
    scenario: str
    runs: dict
    reference: str
    plot: bool
    model: str = ""

    def run(self) -> FilesDone:
        return _scenario_files(self.out_dir, self.scenario, self.runs, self.reference,
                               self.plot)


@dataclass(frozen=True)
class CachedFiles(Cached):
    """A scenario's files job (:class:`cosim.studies.cases.FilesJob`) whose files are
    copied from ``path`` when they are there, else made and kept there: the same code
    and the same runs draw the same bytes."""

    @classmethod
    def of(cls, job, folder: str) -> "CachedFiles":
        key = digest((job.scenario, job.runs, job.reference, job.plot))
        return cls(job, os.path.join(folder, "files", key[:40]))

    def names(self) -> list[str]:
        """The files the job writes, relative to its folder."""
        s = self.job.scenario
        return [os.path.join("trajectories", f"{s}.csv")] + ([f"{s}.png"] if self.job.plot
                                                              else [])

    def there(self) -> bool:
        return all(os.path.isfile(os.path.join(self.path, n)) for n in self.names())

    def run(self):
        t0 = time.perf_counter()
        out = self.job.out_dir
        if self.there():
            os.makedirs(os.path.join(out, "trajectories"), exist_ok=True)
            for n in self.names():
                shutil.copyfile(os.path.join(self.path, n), os.path.join(out, n))
            return FilesDone(time.perf_counter() - t0, cached=True)
        done = self.job.run()
        parent = os.path.dirname(self.path)
        os.makedirs(parent, exist_ok=True)
        tmp = tempfile.mkdtemp(dir=parent, prefix=".part-")
        try:
            os.makedirs(os.path.join(tmp, "trajectories"))
            for n in self.names():
                shutil.copyfile(os.path.join(out, n), os.path.join(tmp, n))
            os.replace(tmp, self.path)
        except OSError:  # kept by another process meanwhile
            shutil.rmtree(tmp, ignore_errors=True)
        return done


def job_cost(job) -> float:
    """A rough price of a job, to start the longest first (two workers then finish
    together): simulated seconds, doubled for the multibody plants and refined runs."""
    if isinstance(job, CachedFiles):
        return 0.01 if job.there() else 0.5
    if isinstance(job, Cached):  # read in no time when it is there
        return 0.01 if os.path.isfile(job.path) else job_cost(job.job)
    if isinstance(job, FilesJob):
        return 0.5
    scn = SCENARIOS[job.scenario] if isinstance(job.scenario, str) else job.scenario
    stop = job.stop_time if job.stop_time is not None else scn.stop_time
    entry = REGISTRY.get(job.model)
    factor = 2.0 if entry is not None and entry.refine_key == "solver.substeps" else 1.0
    settings = job.settings or {}
    factor *= 2.0 if any(k in settings for k in ("substeps", "solver.substeps")) else 1.0
    return stop * factor * 1e-3 / getattr(job, "h", 1e-3)
