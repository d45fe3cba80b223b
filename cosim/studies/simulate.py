"""``simulate``: open-loop replay of an input file through one plant.

The inputs go straight to the plant (no servo). Writes DIR/trajectory.csv (every tick)
and DIR/summary.json; on a failure during the run, what was recorded so far is written
before the error is re-raised.
"""

from __future__ import annotations

import json
import os

from cosim.core.errors import CosimError
from cosim.studies.inputs import InputTable
from cosim.core.master import Master, to_ticks
from cosim.core.observers import Recorder
from cosim.studies.parallel import TickProgress
from cosim.plants.registry import make_plant


def simulate(plant: str, input_path: str, stop_time: float, out_dir: str,
             settings: dict | None = None, h: float = 1e-3, seed: int = 0) -> dict:
    settings = dict(settings or {})
    to_ticks("master", "stop time", stop_time, h, allow_zero=False)
    probe = make_plant(plant, settings)
    table = InputTable(input_path, probe.inputs, stop_time, h=h)
    plant_c = make_plant(plant, settings, initial_inputs=table.values_at_zero)
    master = Master(h=h, seed=seed)
    master.add(table)
    master.add(plant_c)
    for name in plant_c.inputs:
        master.connect(f"input.{name}", f"plant.{name}")
    rec = Recorder([f"plant.{o}" for o in plant_c.outputs], names=list(plant_c.outputs))
    master.observe(rec)
    summary = {"plant": plant, "input": os.path.basename(input_path), "stop_time_s": stop_time,
               "h_s": h, "seed": seed, "settings": settings}
    error = None
    bar = TickProgress(f"simulate {plant}")
    try:
        result = master.run(stop_time, progress=bar)
    except CosimError as exc:
        error = exc
        result = exc.result
    finally:
        bar.close()
    summary.update(_summary_of(rec, result, error))
    write_outputs(out_dir, rec, summary)
    if error is not None:
        raise error
    return summary


def _summary_of(rec: Recorder, result, error) -> dict:
    last = {n: float(rec.data[rec.rows - 1, j]) for j, n in enumerate(rec.names)} if rec.rows else {}
    return {
        "status": "ok" if error is None else "failed",
        "error": None if error is None else str(error),
        "t_end_s": result.time,
        "rows": rec.rows,
        "wall_s": result.wall_s,
        "real_time_factor": result.time / result.wall_s if result.wall_s > 0 else None,
        "final": last,
    }


def write_outputs(out_dir: str, rec: Recorder, summary: dict) -> None:
    os.makedirs(out_dir, exist_ok=True)
    rec.write_csv(os.path.join(out_dir, "trajectory.csv"))
    with open(os.path.join(out_dir, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2)
