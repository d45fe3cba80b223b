"""Per-step cost of running an FMU in a child process, as a ratio to running it in-process.

The same FMU plant (the project's reduced model, FMI 2.0 and 3.0 Co-Simulation, and Ker's
force-driven plant) in the master at 1 ms, driven by a source and recorded every tick:
(a) in-process, (b) isolated (``isolate=True``: a child process, one pipe round trip per
step). Also the component alone (set_inputs / do_step / get_outputs, no master) both
ways, and a bare pipe echo between two processes (the transport's floor). The runs
alternate (a, b, a, b, ...) and the best of ``--repeat`` is kept, because on a shared
machine the slowest runs measure the neighbours. The target is (b)/(a) <= 2.
Run:  .venv/bin/python -m benchmarks.performance.bench_isolation [--seconds 5]
Writes results/benchmarks/isolation.json.
"""

from __future__ import annotations

import argparse
import json
import os
import struct
import subprocess
import sys
import time

from benchmarks.performance.bench_fmu import component_alone as alone
from benchmarks.performance.bench_plants import component_in_master as in_master
from cosim.plants.fmu_plants import ISOLATE, make_fmu_plant
from benchmarks.performance import description

H = 1e-3
UNBOUNDED = {"plate.half_u": "inf", "plate.half_v": "inf"}

_ECHO = ("import os, sys\nr, w = int(sys.argv[1]), int(sys.argv[2])\n"
         "while True:\n    b = os.read(r, 4096)\n    if not b: break\n    os.write(w, b)\n")


def pipe_echo(n: int) -> float:
    """Seconds per round trip of a step-sized message to a child that echoes it."""
    from cosim.fmi.isolated import _pin_master, _unpin_master
    r1, w1 = os.pipe()
    r2, w2 = os.pipe()
    cpu = _pin_master()  # as the isolated component does
    pre = f"import os; os.sched_setaffinity(0, {{{cpu}}})\n" if cpu >= 0 else ""
    p = subprocess.Popen([sys.executable, "-c", pre + _ECHO, str(r1), str(w2)],
                         pass_fds=(r1, w2))
    os.close(r1)
    os.close(w2)
    msg = struct.pack("<Icqq6d", 69, b"D", 0, 1, *([0.1] * 6))
    t0 = time.perf_counter()
    for _ in range(n):
        os.write(w1, msg)
        os.read(r2, 4096)
    dt = (time.perf_counter() - t0) / n
    os.close(w1)
    p.wait()
    os.close(r2)
    _unpin_master()
    return dt


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each, best kept")
    ap.add_argument("--out", default="results/benchmarks", help="output folder")
    args = ap.parse_args(argv)
    T, n = args.seconds, round(args.seconds / H)
    rows = []
    for plant, kind in (("fmu:reduced", "kinematic"), ("fmu3:reduced", "kinematic"),
                        ("fmu:ker", "force")):
        best = {"master_in": 1e9, "master_iso": 1e9, "alone_in": 1e9, "alone_iso": 1e9}
        for _ in range(args.repeat):
            for iso in (False, True):
                s = {**UNBOUNDED, ISOLATE: "true" if iso else "false"}
                key = "iso" if iso else "in"
                best["master_" + key] = min(best["master_" + key],
                                            in_master(make_fmu_plant(plant, s), kind, T))
                best["alone_" + key] = min(best["alone_" + key],
                                           alone(make_fmu_plant(plant, s), kind, T))
        rows.append({"plant": plant, **{k + "_s": v for k, v in best.items()},
                     "us_per_step_in": best["master_in"] / n * 1e6,
                     "us_per_step_isolated": best["master_iso"] / n * 1e6,
                     "ratio_master": best["master_iso"] / best["master_in"],
                     "ratio_alone": best["alone_iso"] / best["alone_in"]})
    echo = min(pipe_echo(n) for _ in range(args.repeat))
    print(f"{T:g} s simulated at h = 1 ms, best of {args.repeat}; bare pipe round trip "
          f"{echo * 1e6:.1f} us")
    print(f"{'plant':<14}{'in-process':>12}{'isolated':>10}{'ratio':>7}"
          f"{'alone in':>10}{'alone iso':>11}{'ratio':>7}   (us per step)")
    for r in rows:
        print(f"{r['plant']:<14}{r['us_per_step_in']:>12.1f}{r['us_per_step_isolated']:>10.1f}"
              f"{r['ratio_master']:>7.2f}{r['alone_in_s'] / n * 1e6:>10.1f}"
              f"{r['alone_iso_s'] / n * 1e6:>11.1f}{r['ratio_alone']:>7.2f}")
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "isolation.json"), "w") as fh:
        json.dump({"seconds": T, "repeat": args.repeat, "pipe_round_trip_s": echo,
                   "rows": rows}, fh, indent=2)


if __name__ == "__main__":
    main()
