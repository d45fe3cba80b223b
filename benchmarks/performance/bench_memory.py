"""Long runs in bounded memory: peak resident memory of a replay recorded at every tick.

``python -m cosim simulate --plant P --input FILE --stop-time T`` records every output of
the plant at every 1 ms tick; above 32 MB the record streams to a temporary file in
chunks and is read back memory-mapped (cosim.core.observers.Recorder), and the CSV is
written block by block. This measures the peak resident memory (``ru_maxrss`` of the
child process) of a 10 min and a 60 min replay, and of a run that only imports the
package. Target: the 60 min run within 1.25 x + 20 MB of the 10 min one, and below
400 MB.

The input file gives the plate angles every 10 ms (a smooth two-axis motion); the
replay evaluates it on the 1 ms grid.

Run:  .venv/bin/python -m benchmarks.performance.bench_memory [--plant fmu:reduced]
      [--minutes 10,60]
Writes results/benchmarks/memory.json.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from benchmarks.performance import description


def _input(path: str, seconds: float) -> None:
    t = np.arange(0.0, seconds + 1e-9, 0.01)
    a = 0.03 * np.sin(2 * np.pi * 0.3 * t) + 0.02 * np.sin(2 * np.pi * 0.7 * t + 1.3)
    b = 0.02 * np.sin(2 * np.pi * 0.45 * t + 2.1) + 0.01 * np.sin(2 * np.pi * t + 0.2)
    with open(path, "w") as fh:
        fh.write("time,alpha,beta\n")
        for row in zip(t, a, b):
            fh.write("%.2f,%r,%r\n" % tuple(map(float, row)))


def _peak_rss_mb(cmd: list[str]) -> tuple[float, float]:
    """(peak RSS in MB, wall s) of ``cmd`` run as a child (ru_maxrss: kB on Linux)."""
    t0 = time.perf_counter()
    code = ("import resource, runpy, sys; sys.argv = %r; "
            "rc = 0\ntry:\n    runpy.run_module(sys.argv[0], run_name='__main__')\n"
            "except SystemExit as e:\n    rc = e.code or 0\n"
            "print('PEAK', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss); "
            "sys.exit(rc)") % (cmd,)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    peak = int(next(ln.split()[1] for ln in r.stdout.splitlines() if ln.startswith("PEAK")))
    return peak / 1024.0, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--plant", default="fmu:reduced")
    ap.add_argument("--minutes", default="10,60")
    args = ap.parse_args(argv)
    minutes = [float(m) for m in args.minutes.split(",")]
    rows = []
    base, _ = _peak_rss_mb(["cosim", "plants"])
    with tempfile.TemporaryDirectory() as tmp:
        for m in minutes:
            inp = os.path.join(tmp, f"in{m:g}.csv")
            _input(inp, 60 * m)
            out = os.path.join(tmp, f"out{m:g}")
            peak, wall = _peak_rss_mb(["cosim", "simulate", "--plant", args.plant, "--input",
                                       inp, "--stop-time", str(60 * m), "--out", out])
            size = os.path.getsize(os.path.join(out, "trajectory.csv")) / 2 ** 20
            rows.append({"minutes": m, "ticks": int(60 * m * 1000) + 1, "peak_rss_mb": peak,
                         "wall_s": wall, "trajectory_csv_mb": size})
            print(f"{m:>5g} min: peak RSS {peak:7.1f} MB, {wall:6.1f} s, "
                  f"trajectory.csv {size:7.1f} MB")
    print(f"import only: peak RSS {base:.1f} MB")
    if len(rows) >= 2:
        a, b = rows[0]["peak_rss_mb"], rows[-1]["peak_rss_mb"]
        print(f"{rows[-1]['minutes']:g} min vs {rows[0]['minutes']:g} min: {b / a:.3f} x "
              f"(target <= 1.25 x + 20 MB = {1.25 * a + 20:.1f} MB, and < 400 MB)")
    os.makedirs("results/benchmarks", exist_ok=True)
    with open("results/benchmarks/memory.json", "w") as fh:
        json.dump({"plant": args.plant, "import_only_peak_rss_mb": base, "runs": rows}, fh,
                  indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
