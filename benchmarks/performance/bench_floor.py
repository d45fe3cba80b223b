"""The floor under a tick: the project's plant FMUs stepped by a bare C loop.

For each plant FMU (FMI 2.0 Co-Simulation, built from models/fmu), a small C program --
written and compiled here with the system C compiler against fmpy's FMI headers, the
FMU's shared library opened with ``dlopen`` -- sets the inputs (the same sines as
``bench_plants``, computed in C), calls ``fmi2DoStep`` and gets every output, once per
tick of 1 ms: what a tick costs with no Python at all (the FMU's own RK4 at 4 sub-steps,
its input extrapolation, its variable access). Beside it, in the same run:

(a) the bare fmpy loop over the same FMU (``bench_fmu.bare_fmpy``),
(b) the FMU plant in the master, recorded (``bench_plants.component_in_master``),
(c) the plant's Python form in the master (``full``, ``reduced``, ...), 4 sub-steps.

Each figure is the median of ``--repeat`` runs, taken in turn; the ratios are against
the C loop. Run:  .venv/bin/python -m benchmarks.performance.bench_floor [--seconds 10]
Writes results/benchmarks/floor.json.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import tempfile

from benchmarks.performance.bench_fmu import bare_fmpy
from benchmarks.performance.bench_plants import component_in_master, in_master
from cosim.plants import registry
from cosim.plants.fmu_plants import make_fmu_plant
from benchmarks.performance import description

H = 1e-3
PLANTS = ("full", "reduced", "linear", "beam", "ker", "ker-full")

DRIVER = r"""
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                   fmi2String m, ...) { (void)e; (void)n; (void)s; (void)c; (void)m; }

#define SYM(T, name) T *name = (T *)dlsym(lib, #name); if (!name) return fail(#name)
static int fail(const char *what) { fprintf(stderr, "missing %s\n", what); return 2; }

/* argv: library guid steps kind n_in vr_in... n_out vr_out... n_half vr_half...
 * kind 0: kinematic (6 inputs), 1: beam (3), 2: force (2) */
int main(int argc, char **argv) {
    void *lib = dlopen(argv[1], RTLD_NOW);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    SYM(fmi2InstantiateTYPE, fmi2Instantiate);
    SYM(fmi2SetupExperimentTYPE, fmi2SetupExperiment);
    SYM(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode);
    SYM(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode);
    SYM(fmi2SetRealTYPE, fmi2SetReal);
    SYM(fmi2GetRealTYPE, fmi2GetReal);
    SYM(fmi2DoStepTYPE, fmi2DoStep);
    SYM(fmi2FreeInstanceTYPE, fmi2FreeInstance);
    long steps = atol(argv[3]);
    int kind = atoi(argv[4]), a = 5;
    int n_in = atoi(argv[a++]); fmi2ValueReference vin[8];
    for (int i = 0; i < n_in; i++) vin[i] = (fmi2ValueReference)atol(argv[a++]);
    int n_out = atoi(argv[a++]); fmi2ValueReference vout[32];
    for (int i = 0; i < n_out; i++) vout[i] = (fmi2ValueReference)atol(argv[a++]);
    int n_half = atoi(argv[a++]); fmi2ValueReference vhalf[2]; fmi2Real inf[2];
    for (int i = 0; i < n_half; i++) { vhalf[i] = (fmi2ValueReference)atol(argv[a++]); inf[i] = INFINITY; }
    (void)argc;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("floor", fmi2CoSimulation, argv[2], "", &cb,
                                      fmi2False, fmi2False);
    if (!c) return fail("an instance");
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(c);
    if (n_half) fmi2SetReal(c, vhalf, (size_t)n_half, inf);
    if (fmi2ExitInitializationMode(c) > fmi2Warning) return fail("initialisation");
    const double A = 0.05, W = 2.0, h = 1e-3;
    double w[8], y[32], sink = 0.0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 0; k < steps; k++) {
        double t = k * h;
        if (kind == 2) {
            w[0] = 0.02 * sin(W * t); w[1] = 0.02 * cos(W * t);
        } else {
            w[0] = A * sin(W * t); w[1] = A * W * cos(W * t); w[2] = -A * W * W * sin(W * t);
            w[3] = A * cos(W * t); w[4] = -A * W * sin(W * t); w[5] = -A * W * W * cos(W * t);
        }
        fmi2SetReal(c, vin, (size_t)n_in, w);
        if (fmi2DoStep(c, t, h, fmi2True) > fmi2Warning) return fail("a step");
        fmi2GetReal(c, vout, (size_t)n_out, y);
        sink += y[0];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double s = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
    printf("%.9f %.17g\n", s, sink);
    fmi2FreeInstance(c);
    return 0;
}
"""


def compile_driver(folder: str) -> str:
    """The C loop, compiled in ``folder`` against fmpy's FMI 2 headers."""
    from cosim.models.fmu.build import compiler, fmi_header_dir
    src = os.path.join(folder, "floor.c")
    exe = os.path.join(folder, "floor")
    with open(src, "w") as fh:
        fh.write(DRIVER)
    subprocess.run([compiler(), "-O2", "-std=c99", "-D_POSIX_C_SOURCE=199309L", "-I",
                    str(fmi_header_dir()), src, "-o", exe, "-ldl", "-lm"], check=True)
    return exe


def c_loop(exe: str, plant: str, seconds: float) -> float:
    """Wall seconds of ``seconds`` of ticks of the FMU of ``plant`` in the C loop."""
    import fmpy
    path = str(make_fmu_plant(f"fmu:{plant}", {}).path)
    md = fmpy.read_model_description(path)
    unzip = fmpy.extract(path)
    try:
        ident = md.coSimulation.modelIdentifier
        lib = os.path.join(unzip, "binaries", fmpy.platform, ident + fmpy.sharedLibraryExtension)
        var = {v.name: v for v in md.modelVariables}
        kind = registry.REGISTRY[plant].input_kind
        ins = [v.valueReference for v in md.modelVariables if v.causality == "input"]
        outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
        halves = [var[n].valueReference for n in ("plate.half_u", "plate.half_v") if n in var]
        args = [exe, lib, md.guid, str(round(seconds / H)),
                str({"kinematic": 0, "beam": 1, "force": 2}[kind]),
                str(len(ins)), *map(str, ins), str(len(outs)), *map(str, outs),
                str(len(halves)), *map(str, halves)]
        r = subprocess.run(args, capture_output=True, text=True, check=True)
        return float(r.stdout.split()[0])
    finally:
        shutil.rmtree(unzip, ignore_errors=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each, the median counts")
    ap.add_argument("--out", default="results/benchmarks", help="output folder")
    args = ap.parse_args(argv)
    T, n = args.seconds, round(args.seconds / H)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        exe = compile_driver(tmp)
        for plant in PLANTS:
            kind = registry.REGISTRY[plant].input_kind
            runs = {"c": [], "fmpy": [], "master": [], "python": []}
            for _ in range(max(1, args.repeat)):
                runs["c"].append(c_loop(exe, plant, T))
                fmu = make_fmu_plant(f"fmu:{plant}", {})
                if kind != "beam":  # the bare fmpy loop drives the plate's two axes
                    runs["fmpy"].append(bare_fmpy(str(fmu.path), kind, T))
                half = {"plate.half_u": "inf"} if kind == "beam" else \
                    {"plate.half_u": "inf", "plate.half_v": "inf"}
                runs["master"].append(component_in_master(
                    make_fmu_plant(f"fmu:{plant}", half), kind, T))
                runs["python"].append(in_master(plant, T))
            med = {k: statistics.median(v) if v else None for k, v in runs.items()}
            us = {k: None if v is None else 1e6 * v / n for k, v in med.items()}
            rows.append({"plant": plant, "c_loop_us": us["c"], "bare_fmpy_us": us["fmpy"],
                         "fmu_in_master_us": us["master"], "python_in_master_us": us["python"],
                         "runs": {k: v for k, v in runs.items()}})
    print(f"{T:g} s at 1 ms, median of {args.repeat}; microseconds a tick "
          "(x: over the C loop)")
    print(f"{'plant':<10}{'C loop':>9}{'bare fmpy':>16}{'FMU in master':>18}"
          f"{'Python in master':>20}")

    def cell(v, base):
        return f"{'-':>8}{'':8}" if v is None else f"{v:8.2f}{f' ({v / base:.0f}x)':>8}"

    for r in rows:
        c = r["c_loop_us"]
        print(f"{r['plant']:<10}{c:9.2f}{cell(r['bare_fmpy_us'], c):>16}"
              f"{cell(r['fmu_in_master_us'], c):>18}{cell(r['python_in_master_us'], c):>20}")
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "floor.json"), "w") as fh:
        json.dump({"seconds": T, "repeat": args.repeat, "rows": rows}, fh, indent=2)


if __name__ == "__main__":
    main()
