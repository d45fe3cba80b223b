"""Per-step cost of running an FMU in a child process, as a ratio to running it in-process.

The same FMU plant (the project's reduced model, FMI 2.0 and 3.0 Co-Simulation, and Ker's
force-driven plant) in the master at 1 ms, driven by a source and recorded every tick:
(a) in-process, (b) isolated (``isolate=True``: a child process, one pipe round trip per
step). Also the component alone (set_inputs / do_step / get_outputs, no master) both
ways, and a bare pipe echo between two processes (the transport's floor). The runs
alternate (a, b, a, b, ...) and the best of ``--repeat`` is kept, because on a shared
machine the slowest runs measure the neighbours. The target is (b)/(a) <= 2.

A user's pair of FMUs, each added alone (the Reference-FMUs Dahlquist -> gain ->
Feedthrough, ``fmu(...)`` twice): in this process, isolated as by default (one child
process for the run's isolated FMUs, the native loop running there), and isolated with
a group each (``group=ChildGroup()``: a child each, a round trip a step each, what every
isolated FMU had before they were gathered). A step's cost is the difference of a run
of ``--pair-seconds`` + 1 s and one of 1 s (their loops, ``Result.wall_s``), divided by the
ticks between, so that neither the children's start nor their end is in it; the whole
1 s run is reported beside it. Last, the closed loop ``lqr-step`` on ``fmu:reduced`` with
the plant in this process and isolated (the servo's C twin then isolated beside it).
Run:  .venv/bin/python -m benchmarks.performance.bench_isolation [--seconds 5]
      [--pair-seconds 60]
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
from benchmarks.performance import REFERENCE_FMUS, description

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


def user_pair(how: str, T: float) -> tuple[float, float]:
    """(the whole run, its loop: ``Result.wall_s``, from after the set-ups) in seconds
    of ``T`` s of Dahlquist -> gain -> Feedthrough, the two FMUs added alone: ``how``
    "here" (in this process), "gathered" (isolated, the default) or "apart" (isolated,
    a child each)."""
    from cosim.core.connection import Linear
    from cosim.core.master import Master
    from cosim.fmi import fmu
    from cosim.fmi.isolated import ChildGroup
    m = Master(h=H)
    for path, name in (("Dahlquist.fmu", "d"), ("Feedthrough.fmu", "f")):
        kw = {"isolate": how != "here"}
        if how == "apart":
            kw["group"] = ChildGroup()
        m.add(fmu(os.path.join(REFERENCE_FMUS, path), name=name, **kw))
    m.connect("d.x", "f.Float64_continuous_input", modifiers=[Linear(2.0, 0.5)])
    t0 = time.perf_counter()
    r = m.run(T, record=["f.Float64_continuous_output"], every=1000)
    return time.perf_counter() - t0, r.wall_s


def pair_rows(seconds: float, repeat: int) -> list:
    """Per way of running the pair: the cost a step (s: the loops' difference) and the
    whole 1 s run (its start included)."""
    rows = []
    for how in ("here", "gathered", "apart"):
        short = [user_pair(how, 1.0) for _ in range(repeat)]
        long = min(user_pair(how, 1.0 + seconds)[1] for _ in range(repeat))
        rows.append({"how": how,
                     "step_s": (long - min(s[1] for s in short)) / round(seconds / H),
                     "run_1s_s": min(s[0] for s in short)})
    return rows


def closed_loop(isolate: bool, T: float) -> float:
    """The loop's seconds (``Result.wall_s``) of ``T`` s of ``lqr-step`` on
    ``fmu:reduced``, the plant in this process or isolated (then the servo's C twin is
    isolated beside it, in the same child: ``cosim.studies.systems.plate_servo``)."""
    from cosim.studies.scenarios import SCENARIOS
    from cosim.studies.systems import build
    m, _ = build(SCENARIOS["lqr-step"], "fmu:reduced",
                 {ISOLATE: "true"} if isolate else {})
    return m.run(T, record=False).wall_s


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each, best kept")
    ap.add_argument("--pair-seconds", type=float, default=60.0,
                    help="simulated seconds of the user's pair beyond its 1 s run (default "
                    "60: a step costs well under a microsecond there, and the runs' own "
                    "noise is some milliseconds)")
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
    pair = pair_rows(args.pair_seconds, args.repeat)
    here = pair[0]["step_s"]
    print("A user's two FMUs added alone (Dahlquist -> gain -> Feedthrough): us per step "
          "(the loop of a run of T + 1 s less that of 1 s), over in-process, and the whole "
          "1 s run:")
    for r in pair:
        print(f"  {r['how']:<10}{r['step_s'] * 1e6:>10.2f}{r['step_s'] / here:>8.1f}x"
              f"{r['run_1s_s']:>8.2f} s")
    loop = {}
    for iso in (False, True):
        short = min(closed_loop(iso, 1.0) for _ in range(args.repeat))
        loop[iso] = (min(closed_loop(iso, 1.0 + T) for _ in range(args.repeat)) - short) / n
    print(f"lqr-step on fmu:reduced (the Python LQR every 10 ticks): in this process "
          f"{loop[False] * 1e6:.1f} us a tick, isolated {loop[True] * 1e6:.1f} us "
          f"({loop[True] / loop[False]:.1f}x)")
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "isolation.json"), "w") as fh:
        json.dump({"seconds": T, "repeat": args.repeat, "pipe_round_trip_s": echo,
                   "rows": rows, "pair_seconds": args.pair_seconds, "user_pair": pair,
                   "closed_loop_tick_s": {"in_process": loop[False], "isolated": loop[True]}},
                  fh, indent=2)


if __name__ == "__main__":
    main()
