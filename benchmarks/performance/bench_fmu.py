"""Per-step cost of the FMU plants at 1 ms, against a bare fmpy loop.

For each FMU (FMI 2.0 and 3.0 Co-Simulation; Model Exchange once, for the record):
(a) a bare fmpy loop over the same FMU: setReal/setFloat64 of all inputs, doStep,
    getReal/getFloat64 of all outputs, with the inputs computed from the same functions;
(b) the FMU component alone: set_inputs / do_step / get_outputs;
(c) the FMU component in the master, driven by a source and recorded every tick;
(d) the Python form of the plant in the master (4 RK4 sub-steps per tick, the FMUs'
    default 0.25 ms), for comparison.
Ratios are against (a) in the same run; the target is (c)/(a) <= ~2.
Run:  .venv/bin/python -m benchmarks.performance.bench_fmu [--seconds 10]
Writes results/benchmarks/fmu.json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import time

from benchmarks.performance.bench_plants import _inputs
from benchmarks.performance.bench_plants import component_in_master as in_master
from cosim.plants import registry
from cosim.plants.fmu_plants import make_fmu_plant
from benchmarks.performance import description

H = 1e-3
UNBOUNDED = {"plate.half_u": "inf", "plate.half_v": "inf"}


def bare_fmpy(path, kind, seconds):
    """The reference: fmpy's public calls, one set, one step, one get per tick."""
    import fmpy
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave
    md = fmpy.read_model_description(str(path))
    fmi3 = md.fmiVersion.startswith("3")
    unzip = fmpy.extract(str(path))
    cls = FMU3Slave if fmi3 else FMU2Slave
    s = cls(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="bare")
    s.instantiate()
    var = {v.name: v for v in md.modelVariables}
    set_, get = (s.setFloat64, s.getFloat64) if fmi3 else (s.setReal, s.getReal)
    if fmi3:
        s.enterInitializationMode(startTime=0.0)
    else:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
    set_([var["plate.half_u"].valueReference, var["plate.half_v"].valueReference],
         [math.inf, math.inf])
    s.exitInitializationMode()
    fs = _inputs(kind)
    vr_in = [var[n].valueReference for n in fs]
    f = list(fs.values())
    vr_out = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    n = round(seconds / H)
    t0 = time.perf_counter()
    for k in range(n):
        t = k * H
        set_(vr_in, [g(t) for g in f])
        s.doStep(t, H)
        get(vr_out)
    wall = time.perf_counter() - t0
    s.terminate()
    s.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
    return wall


def component_alone(plant, kind, seconds):
    """The FMU plant ``plant`` (a name, or a component already made) stepped alone, no
    master: set inputs, step, get outputs once per tick."""
    c = make_fmu_plant(plant, UNBOUNDED) if isinstance(plant, str) else plant
    c.setup(H)
    f = list(_inputs(kind).values())
    n = round(seconds / H)
    t0 = time.perf_counter()
    for k in range(n):
        c.set_inputs([g(k * H) for g in f])
        c.do_step(k, 1)
        c.get_outputs()
    wall = time.perf_counter() - t0
    c.terminate()
    return wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--out", default="results/benchmarks", help="output folder")
    args = ap.parse_args(argv)
    T = args.seconds
    rows = []
    for model, kind in (("reduced", "kinematic"), ("ker", "force")):
        for pre in ("fmu", "fmu3"):
            plant = f"{pre}:{model}"
            c = make_fmu_plant(plant, UNBOUNDED)
            ta = bare_fmpy(c.path, kind, T)
            tb = component_alone(plant, kind, T)
            tc = in_master(make_fmu_plant(plant, UNBOUNDED), kind, T)
            td = in_master(registry.plant(model, {**UNBOUNDED, "substeps": 4}), kind, T)
            rows.append({"plant": plant, "bare_fmpy_s": ta, "component_s": tb, "master_s": tc,
                         "python_master_s": td, "us_per_step_bare": ta / T * 1e3,
                         "us_per_step_master": tc / T * 1e3, "component_over_bare": tb / ta,
                         "master_over_bare": tc / ta, "rtf_master": T / tc})
    me_T = min(T, 2.0)
    tme = in_master(make_fmu_plant("fmu3-me:reduced", UNBOUNDED), "kinematic", me_T)
    print(f"{T:g} s simulated at h = 1 ms (Model Exchange: {me_T:g} s)")
    print(f"{'plant':<14}{'bare fmpy':>11}{'component':>11}{'master':>9}{'python':>9}"
          f"{'us/step':>9}{'comp/bare':>11}{'master/bare':>13}")
    for r in rows:
        print(f"{r['plant']:<14}{r['bare_fmpy_s']:>10.3f}s{r['component_s']:>10.3f}s"
              f"{r['master_s']:>8.3f}s{r['python_master_s']:>8.3f}s"
              f"{r['us_per_step_master']:>9.1f}{r['component_over_bare']:>11.2f}"
              f"{r['master_over_bare']:>13.2f}")
    print(f"fmu3-me:reduced in the master (scipy DOP853, rtol 1e-10): {tme:.3f} s for "
          f"{me_T:g} s ({tme / me_T * 1e3:.0f} us/step)")
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "fmu.json"), "w") as fh:
        json.dump({"seconds": T, "rows": rows,
                   "model_exchange": {"plant": "fmu3-me:reduced", "seconds": me_T,
                                      "master_s": tme}}, fh, indent=2)


if __name__ == "__main__":
    main()
