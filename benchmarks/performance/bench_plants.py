"""Real-time factor of the analytic plants at 1 ms, and the master's overhead.

For every plant: (a) a bare loop that calls the same ModelPlant's set_inputs/do_step/
get_outputs 1000 times a simulated second with nothing else, (b) the same plant in the
master, driven by a source and recorded every tick, (c) the lqr-step closed loop
(reference, 10 ms controller, servo, plant, recorder). Ratios are against (a) in the
same run. Run:  .venv/bin/python -m benchmarks.performance.bench_plants [--seconds 10]
Writes results/benchmarks/plants.json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

from cosim.blocks.sources import Signal
from cosim.core.master import Master
from cosim.core.observers import Recorder
from cosim.plants import registry
from cosim.plants.registry import REGISTRY
from cosim.studies.scenarios import SCENARIOS
from cosim.studies.systems import build
from benchmarks.performance import description

A, W = 0.05, 2 * math.pi * 0.5


def _inputs(kind):
    """Sines (with exact derivatives) for the inputs of a plant of ``kind``."""
    if kind == "force":
        return {"F1": lambda t: 0.02 * math.sin(W * t), "F2": lambda t: 0.02 * math.cos(W * t)}
    f = {"alpha": lambda t: A * math.sin(W * t), "alpha_dot": lambda t: A * W * math.cos(W * t),
         "alpha_ddot": lambda t: -A * W * W * math.sin(W * t)}
    if kind == "kinematic":
        f.update({"beta": lambda t: A * math.cos(W * t),
                  "beta_dot": lambda t: -A * W * math.sin(W * t),
                  "beta_ddot": lambda t: -A * W * W * math.cos(W * t)})
    return f


def bare(plant_name, seconds):
    entry = REGISTRY[plant_name]
    p = registry.plant(plant_name, {"plate.half_u": "inf", "plate.half_v": "inf"}
                   if entry.input_kind != "beam" else {"plate.half_u": "inf"})
    p.setup(1e-3)
    f = list(_inputs(entry.input_kind).values())
    n = round(seconds / 1e-3)
    t0 = time.perf_counter()
    for k in range(n):
        t = k * 1e-3
        p.set_inputs([g(t) for g in f])
        p.do_step(k, 1)
        p.get_outputs()
    return time.perf_counter() - t0


def component_in_master(plant, kind, seconds, input_period=None):
    """Wall seconds of ``plant`` (named "plant") in the master, driven by the sines of
    ``kind`` and recorded every tick. ``input_period``: the sines sampled at that
    period and held (as a controller's outputs), instead of new inputs every tick."""
    m = Master()
    m.add(Signal("input", _inputs(kind)), period=input_period)
    p = m.add(plant)
    for n in p.inputs:
        m.connect(f"input.{n}", f"plant.{n}")
    m.observe(Recorder([f"plant.{o}" for o in p.outputs]))
    return m.run(seconds, record=False).wall_s


def in_master(plant_name, seconds, input_period=None):
    entry = REGISTRY[plant_name]
    settings = {"plate.half_u": "inf"} if entry.input_kind == "beam" else \
        {"plate.half_u": "inf", "plate.half_v": "inf"}
    return component_in_master(registry.plant(plant_name, settings), entry.input_kind, seconds,
                               input_period)


def closed_loop(plant_name, seconds):
    master, _ = build(SCENARIOS["lqr-step"], plant_name)
    return master.run(seconds, record=False).wall_s


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--out", default="results/benchmarks", help="output folder")
    args = ap.parse_args(argv)
    rows = []
    for name, entry in REGISTRY.items():
        if entry.factory.__module__ != "cosim.plants.registry":
            continue  # analytic plants only; FMU and Exudyn plants have their own benchmarks
        tb = bare(name, args.seconds)
        tm = in_master(name, args.seconds)
        tc = closed_loop(name, args.seconds) if entry.input_kind == "kinematic" else None
        rows.append({"plant": name, "bare_s": tb, "master_s": tm, "closed_loop_s": tc,
                     "rtf_master": args.seconds / tm, "master_over_bare": tm / tb,
                     "closed_loop_over_bare": None if tc is None else tc / tb})
    print(f"{args.seconds:g} s simulated at h = 1 ms")
    print(f"{'plant':<14}{'bare [s]':>10}{'master [s]':>12}{'RTF':>8}{'master/bare':>13}"
          f"{'closed loop/bare':>18}")
    for r in rows:
        cl = "" if r["closed_loop_over_bare"] is None else f"{r['closed_loop_over_bare']:.2f}"
        print(f"{r['plant']:<14}{r['bare_s']:>10.3f}{r['master_s']:>12.3f}{r['rtf_master']:>8.1f}"
              f"{r['master_over_bare']:>13.2f}{cl:>18}")
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "plants.json"), "w") as fh:
        json.dump({"seconds": args.seconds, "rows": rows}, fh, indent=2)


if __name__ == "__main__":
    main()
