"""``simulate``: open-loop replay of an input file through one plant.

The inputs go straight to the plant (no servo): the input table's values for tick k
(cosim.studies.inputs) are the plant's inputs over its step from t_k. Writes
DIR/trajectory.csv (every tick) and DIR/summary.json; on a failure during the run, what
was recorded so far is written before the error is re-raised.
"""

from __future__ import annotations

import os

from cosim.core.artifacts import Outcome, fmu_files
from cosim.core.component import Component
from cosim.core.errors import CosimError
from cosim.studies.inputs import InputTable
from cosim.core.master import Master, run_ticks
from cosim.core.observers import Recorder
from cosim.core.progress import TickProgress
from cosim.plants import registry

__all__ = ["simulate", "default_start"]


class _Replay(Component):
    """A plant with its input table attached.

    At tick k the table's row for t_k becomes the plant's inputs, then the plant steps
    from t_k: the order of a table component connected to the plant port by port (both
    sampled at t_k, docs/semantics.md). One call per tick instead of one connection per
    input and tick, which cost the master more than an FMU's own step.
    """

    feedthrough = False

    def __init__(self, plant: Component, table: InputTable):
        self.plant, self.table = plant, table
        self.name = plant.name
        self.inputs = ()
        self.outputs = tuple(plant.outputs)

    def setup(self, h: float) -> None:
        # the master sets the start time of the components it has: this one's two too
        self.table.t0 = self.plant.t0 = self.t0
        self.table.setup(h)
        self.plant.setup(h)
        # bound once: these run every tick
        self._row, self._set, self._step = self.table.row, self.plant.set_inputs, \
            self.plant.do_step
        self.get_outputs = self.plant.get_outputs

    def set_inputs(self, values) -> None:
        pass

    def do_step(self, tick: int, n: int) -> None:
        self._set(self._row(tick))
        self._step(tick, n)

    def get_outputs(self):
        return self.plant.get_outputs()

    def terminate(self) -> None:
        self.plant.terminate()


def simulate(plant: str, input_path: str, stop_time: float, out_dir: str | None = None,
             settings: dict | None = None, h: float = 1e-3, seed: int = 0,
             record_every: int = 1, real_time: float | None = None,
             start_time: float | None = None) -> Outcome:
    """Replay ``input_path`` into ``plant`` from ``start_time`` to ``stop_time``.

    Parameters
    ----------
    plant : str
        A registered plant name (``python -m cosim plants``) or an FMU path.
    input_path : str
        The CSV input file (cosim.studies.inputs).
    stop_time : float
        End time in s, a multiple of ``h``.
    out_dir : str, optional
        Write trajectory.csv and summary.json there (also :meth:`Outcome.write`).
    settings : dict, optional
        ``--set`` style plant settings.
    h : float, optional
        Base step in s (default 1e-3).
    seed : int, optional
        Random seed of the master (default 0).
    record_every : int, optional
        Record every N-th tick (default 1: every tick). Long records stream to disk,
        so memory stays bounded either way.
    real_time : float, optional
        Pace the run to the wall clock at this factor (``Master.run``).
    start_time : float, optional
        The run's start time in s (``Master.run(start_time=...)``); default: a user's
        FMU's ``DefaultExperiment`` startTime, else 0. The ticks count from it, the
        input file must start there or before, ``stop_time - start_time`` is a multiple
        of ``h``.

    Returns
    -------
    Outcome
        The summary (summary.json's); ``outcome.data`` the record (a Result);
        ``outcome.write(dir)`` writes trajectory.csv and summary.json.

    Raises
    ------
    ConfigurationError
        A bad plant, setting, stop time or input file, before any step (nothing written).
    SimulationError
        A failure during the run, after the record so far is written (``exc.outcome``).
    """
    settings = dict(settings or {})
    entry = registry.entry_for(plant)
    # a registered plant's inputs are known without building it; a user's FMU names its
    # own, read from its model description (the component reads it, nothing is loaded)
    probe = registry.plant(plant, settings) if entry is None else None
    inputs = entry.inputs if entry is not None else probe.inputs
    # refused here, before anything is written, as Master.run would refuse it
    t0, _ = run_ticks(stop_time, start_time if start_time is not None
                      else default_start(probe), h, allow_zero=False)
    table = InputTable(input_path, inputs, stop_time, h=h, start_time=t0)
    plant_c = registry.plant(plant, settings, initial_inputs=table.values_at_zero)
    master = Master(h=h, seed=seed)
    master.add(_Replay(plant_c, table))
    rec = Recorder([f"{plant_c.name}.{o}" for o in plant_c.outputs],
                   names=list(plant_c.outputs), decimation=record_every)
    master.observe(rec)
    summary = {"plant": plant, "input": os.path.basename(input_path), "start_time_s": t0,
               "stop_time_s": stop_time, "h_s": h, "seed": seed, "settings": settings}
    error = None
    bar = TickProgress(f"simulate {plant}")
    try:
        result = master.run(stop_time, record=False, progress=bar, real_time=real_time,
                            start_time=t0)
    except CosimError as exc:
        error = exc
        result = exc.result
    finally:
        bar.close()
    summary.update(_summary_of(rec, result, error))
    if "real_time" in getattr(result, "metrics", {}):
        summary["real_time"] = result.metrics["real_time"]
    record = rec.result()
    outcome = Outcome(summary, [lambda art: art.csv("trajectory.csv", record)], seeds=[seed],
                      coupling=master.coupling.name, fmus=fmu_files([plant_c]), data=record)
    return outcome.finish(out_dir, error)


def default_start(component) -> float:
    """The start time of a user's FMU's ``DefaultExperiment`` (0 where it states none,
    or for any other component)."""
    md = getattr(getattr(component, "file", None), "md", None)
    start = getattr(getattr(md, "defaultExperiment", None), "startTime", None)
    return float(start) if start not in (None, "") else 0.0


def _summary_of(rec: Recorder, result, error) -> dict:
    last = {n: float(rec.data[rec.rows - 1, j]) for j, n in enumerate(rec.names)} if rec.rows else {}
    status = getattr(result, "status", "ok") if error is None else "failed"
    out_end = {}
    if error is None and status == "ended":  # a component ended the run itself: normal
        out_end = {"status_at_s": result.metrics.get("status_at_s"),
                   "end_message": result.metrics.get("end_message")}
    return {
        "status": status, **out_end,
        "error": None if error is None else str(error),
        "t_end_s": result.t_end,
        "rows": rec.rows,
        "wall_s": result.wall_s,
        "real_time_factor": result.t_end / result.wall_s if result.wall_s > 0 else None,
        "final": last,
    }
