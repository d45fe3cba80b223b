"""Instructions a tick of a plant in the master, counted by valgrind: a figure that does not
move with the machine's phase.

Wall times on the 2-core machine drift by 3x between its fast and slow phases, and a
change of a few per cent cannot be seen in them. ``valgrind --tool=callgrind`` counts
the instructions a run executes, whatever else the machine does: the same count for
the same code and inputs (to the instruction for the same command, within about 0.03 %
between environments). Each plant runs in a child process under
callgrind; the child warms up, switches the instrumentation on, and runs the measured
part inside a call of libc's ``qsort_r`` (through ctypes), which callgrind is told to
count (``--toggle-collect=qsort_r``): imports and set-up are outside the count.

The measured part is the real-time-factor run of ``bench_plants``: the plant in the
master, driven by sines on its inputs, every output recorded, for ``--seconds``
simulated seconds at h = 1 ms (the plant's set-up included). ``--against DIR`` runs the
same driver, written here, on another checkout (``git worktree add DIR COMMIT``), so
that two commits are compared by the count alone.

Run:  .venv/bin/python -m benchmarks.performance.bench_instructions [--plants full exudyn]
      [--seconds 0.5] [--against DIR]
Needs valgrind (Debian's package). Writes results/benchmarks/instructions.json.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import os
import re
import shutil
import subprocess
import sys

from benchmarks.performance import description

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEFAULT_PLANTS = ("full", "reduced", "ker-full", "fmu:reduced", "exudyn", "exudyn-ker")

# The child: the same driver for every checkout (only names every commit of the project
# has since the registry and the recorder exist), the count confined to qsort_r's call.
CHILD = r'''
import ctypes, math, os, subprocess, sys, time
from cosim.blocks.sources import Signal
from cosim.core.master import Master
from cosim.core.observers import Recorder
from cosim.plants import registry
from cosim.plants.registry import REGISTRY

A, W = 0.05, 2 * math.pi * 0.5
name, seconds = sys.argv[1], float(sys.argv[2])
kind = REGISTRY[name].input_kind
if kind == "force":
    f = {"F1": lambda t: 0.02 * math.sin(W * t), "F2": lambda t: 0.02 * math.cos(W * t)}
else:
    f = {"alpha": lambda t: A * math.sin(W * t), "alpha_dot": lambda t: A * W * math.cos(W * t),
         "alpha_ddot": lambda t: -A * W * W * math.sin(W * t)}
    if kind == "kinematic":
        f.update({"beta": lambda t: A * math.cos(W * t),
                  "beta_dot": lambda t: -A * W * math.sin(W * t),
                  "beta_ddot": lambda t: -A * W * W * math.cos(W * t)})
half = {"plate.half_u": "inf"} if kind == "beam" else {"plate.half_u": "inf", "plate.half_v": "inf"}

def run(T):
    m = Master()
    m.add(Signal("input", f))
    p = m.add(registry.plant(name, dict(half)))
    for n in p.inputs:
        m.connect(f"input.{n}", f"plant.{n}")
    m.observe(Recorder([f"plant.{o}" for o in p.outputs]))
    m.run(T, record=False)

run(0.05)  # imports, first builds and caches outside the count
subprocess.run(["callgrind_control", "-i", "on", str(os.getpid())], capture_output=True)
t = time.time()
while time.time() - t < 6.0:  # valgrind takes the request while the program runs
    pass
done = []

def measured(a, b):
    if not done:
        done.append(1)
        run(seconds)
    return 0

CMP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)
libc = ctypes.CDLL(None)
arr = (ctypes.c_int * 2)(1, 2)
libc.qsort(arr, 2, ctypes.sizeof(ctypes.c_int), CMP(measured))  # glibc's qsort calls qsort_r
'''


def count(tree: str, plant: str, seconds: float) -> int:
    """Instructions of ``seconds`` of ``plant`` in the master, run from checkout ``tree``."""
    env = dict(os.environ, PYTHONPATH=tree, PYTHONHASHSEED="0")
    cmd = ["valgrind", "--tool=callgrind", "--instr-atstart=no", "--collect-atstart=no",
           "--toggle-collect=qsort_r", "--callgrind-out-file=/dev/null",
           sys.executable, "-c", CHILD, plant, repr(seconds)]
    p = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    m = re.search(r"Collected\s*:\s*(\d+)", p.stderr)
    if p.returncode != 0 or m is None:
        tail = "\n".join(p.stderr.strip().splitlines()[-5:])
        raise RuntimeError(f"{plant} in {tree}: the counted run failed:\n{tail}")
    return int(m.group(1))


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--plants", nargs="+", default=list(DEFAULT_PLANTS),
                    help="registered plants (default: %(default)s)")
    ap.add_argument("--seconds", type=float, default=0.5,
                    help="simulated seconds counted per plant (default 0.5; the count is "
                    "about 50 times slower than the run)")
    ap.add_argument("--against", metavar="DIR",
                    help="another checkout of the project (git worktree), counted the same way")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="counted runs at a time (the counts do not depend on the load; "
                    "default: the machine's cores)")
    ap.add_argument("--out", default="results/benchmarks", help="output folder")
    args = ap.parse_args(argv)
    if shutil.which("valgrind") is None or shutil.which("callgrind_control") is None:
        sys.exit("bench_instructions: needs valgrind (Debian: apt-get install valgrind)")
    ticks = round(args.seconds / 1e-3)
    trees = {"this": ROOT} | ({"against": os.path.abspath(args.against)} if args.against else {})
    rows = []
    print(f"instructions a tick, {args.seconds:g} s of each plant in the master (set-up "
          f"included), h = 1 ms")
    with concurrent.futures.ThreadPoolExecutor(max(1, args.jobs)) as pool:
        counted = {(key, plant): pool.submit(count, tree, plant, args.seconds)
                   for plant in args.plants for key, tree in trees.items()}
    for plant in args.plants:
        row = {"plant": plant}
        for key in trees:
            row[f"{key}_per_tick"] = counted[(key, plant)].result() / ticks
        if args.against:
            row["against_over_this"] = row["against_per_tick"] / row["this_per_tick"]
            print(f"  {plant:<14}{row['this_per_tick']:>12,.0f} here, "
                  f"{row['against_per_tick']:>12,.0f} there: {row['against_over_this']:.2f}x")
        else:
            print(f"  {plant:<14}{row['this_per_tick']:>12,.0f}")
        rows.append(row)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "instructions.json"), "w") as fh:
        json.dump({"seconds": args.seconds, "against": args.against, "rows": rows}, fh,
                  indent=2)


if __name__ == "__main__":
    main()
