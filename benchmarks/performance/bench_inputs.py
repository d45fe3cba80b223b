"""Replaying an input file (``simulate --input``): speed, exactness, memory.

1. Speed: ``python -m cosim simulate --plant P --input FILE --stop-time T`` for T = 10 s
   and 60 s (FILE: a smooth two-axis motion with its derivatives, every 1 ms) against a
   bare fmpy loop over the same FMU (bench_fmu.bare_fmpy: set inputs, doStep, get
   outputs) for 10 s and 60 s. The replay ratio is (CLI 60 s - CLI 10 s) / (bare 60 s -
   bare 10 s): start-up cancels, reading, recording and writing the files stay in. Each
   time is the minimum over ``--repeat`` runs, as CPU seconds (user + system of the
   process: steadier on a shared machine) and as wall seconds. Target: <= 1.3.
2. Exactness: the largest ball position error over 10 s against the continuous solution
   (the model's equations with the exact motion, scipy DOP853, rtol 1e-12), per plant,
   with the derivatives in the file and with angles only; for the analytic plants also
   the error of the alternative per-tick motion that keeps the rate exact at both tick
   ends (tick-mean acceleration, start-of-tick rate) and of the old held start-of-tick
   acceleration. Target: <= 1e-8 m.
3. Memory: peak resident memory of a process that reads a generated file of
   ``--mb`` MB (200 by default) over its whole span and hands out the inputs of every
   tick, as a replay does (the table is evaluated a chunk of ticks at a time), and of
   one that only imports.

Run:  .venv/bin/python -m benchmarks.performance.bench_inputs [--repeat 3] [--mb 200]
      [--skip-speed] [--skip-exactness] [--skip-memory]
Writes results/benchmarks/inputs.json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchmarks.performance import description

H = 1e-3
KIN = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")
# sums of sines of a few hundredths of a radian at 0.3-1 Hz: (amplitude, Hz, phase)
MOTION = {"alpha": [(0.03, 0.3, 0.4), (0.02, 0.7, 1.3)],
          "beta": [(0.02, 0.45, 2.1), (0.01, 1.0, 0.2)]}


def motion(t):
    """(alpha, alpha', alpha'', beta, beta', beta'') of MOTION at t (arrays), exact."""
    out = []
    for axis in ("alpha", "beta"):
        a = ad = add = 0.0
        for A, f, ph in MOTION[axis]:
            w = 2 * math.pi * f
            a = a + A * np.sin(w * t + ph)
            ad = ad + A * w * np.cos(w * t + ph)
            add = add - A * w * w * np.sin(w * t + ph)
        out += [a, ad, add]
    return out


def write_motion(path, stop, names, h=H):
    """The motion every h up to ``stop`` as CSV with the columns ``names``."""
    k = np.arange(round(stop / h) + 1)
    m = dict(zip(KIN, motion(k * h)))
    cols = [m[n].tolist() for n in names]
    with open(path, "w") as fh:
        fh.write("time," + ",".join(names) + "\n")
        for i in range(len(k)):
            fh.write(f"{k[i] * h:.3f}," + ",".join(repr(c[i]) for c in cols) + "\n")
    return path


# --- 1. speed ---------------------------------------------------------------------------

def _cli(plant, path, stop, out):
    """CPU and wall seconds of one ``simulate`` command, start-up included."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "cosim", "simulate", "--plant", plant, "--input",
                    path, "--stop-time", f"{stop:g}", "--out", out], check=True,
                   capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall


def _bare(fmu_path, stop):
    from benchmarks.performance.bench_fmu import bare_fmpy
    c0, t0 = time.process_time(), time.perf_counter()
    bare_fmpy(fmu_path, "kinematic", stop)
    return time.process_time() - c0, time.perf_counter() - t0


def speed(plants, repeat, tmp):
    from cosim.plants.fmu_plants import make_fmu_plant
    files = {T: write_motion(os.path.join(tmp, f"m{T}.csv"), T, KIN) for T in (10, 60)}
    rows = []
    for plant in plants:
        fmu_path = make_fmu_plant(plant, {}).path
        best = {}
        for _ in range(repeat):  # interleaved, so that a busy moment hits both alike
            for T in (10, 60):
                for what, f in (("cli", lambda: _cli(plant, files[T], T, os.path.join(
                        tmp, "out"))), ("bare", lambda: _bare(fmu_path, T))):
                    cpu, wall = f()
                    for unit, v in (("cpu", cpu), ("wall", wall)):
                        best[what, T, unit] = min(best.get((what, T, unit), math.inf), v)
        row = {"plant": plant}
        for unit in ("cpu", "wall"):
            d_cli = best["cli", 60, unit] - best["cli", 10, unit]
            d_bare = best["bare", 60, unit] - best["bare", 10, unit]
            row.update({f"cli_10s_{unit}_s": best["cli", 10, unit],
                        f"cli_60s_{unit}_s": best["cli", 60, unit],
                        f"bare_10s_{unit}_s": best["bare", 10, unit],
                        f"bare_60s_{unit}_s": best["bare", 60, unit],
                        f"us_per_step_replay_{unit}": d_cli / 50e3 * 1e6,
                        f"us_per_step_bare_{unit}": d_bare / 50e3 * 1e6,
                        f"replay_over_bare_{unit}": d_cli / d_bare})
        rows.append(row)
    print(f"replay of a 1 ms input file (min of {repeat}); ratio = (CLI 60 s - CLI 10 s) / "
          "(bare fmpy 60 s - 10 s), target <= 1.3")
    print(f"{'plant':<14}{'unit':>5}{'CLI 10 s':>10}{'CLI 60 s':>10}{'bare 10':>9}"
          f"{'bare 60':>9}{'us/step':>9}{'bare us':>9}{'ratio':>7}")
    for r in rows:
        for unit in ("cpu", "wall"):
            print(f"{r['plant']:<14}{unit:>5}{r[f'cli_10s_{unit}_s']:>9.3f}s"
                  f"{r[f'cli_60s_{unit}_s']:>9.3f}s{r[f'bare_10s_{unit}_s']:>8.3f}s"
                  f"{r[f'bare_60s_{unit}_s']:>8.3f}s{r[f'us_per_step_replay_{unit}']:>9.2f}"
                  f"{r[f'us_per_step_bare_{unit}']:>9.2f}{r[f'replay_over_bare_{unit}']:>7.2f}")
    return rows


# --- 2. exactness -----------------------------------------------------------------------

def _continuous(cls, stop):
    from scipy.integrate import solve_ivp
    from cosim.models import Ball
    model = cls(Ball())
    n = len(model.inputs)

    def w(t):
        return [float(v) for v in motion(t)][:n]
    x0 = model.initial_state({}, w(0.0))
    return solve_ivp(lambda t, x: model.rhs(x, w(t)), (0.0, stop), x0, method="DOP853",
                     rtol=1e-12, atol=1e-14, dense_output=True).sol


def _error(tr, ref, beam):
    y = ref(tr["time"])
    if beam:
        return float(np.abs(tr["u"] - y[0]).max())
    return float(np.hypot(tr["u"] - y[0], tr["v"] - y[1]).max())


def _alternative(plant, cls, stop, variant):
    """The ball error of an analytic plant driven by another per-tick motion: "tick-mean"
    (the start rate, (rate_{k+1} - rate_k)/h) or "held" (the start acceleration)."""
    from cosim.plants.registry import make_plant
    n = len(cls.inputs)
    k = np.arange(round(stop / H) + 2)
    m = np.array(motion(k * H))[:n].T
    if variant == "tick-mean":
        for i in range(0, n, 3):
            m[:-1, i + 2] = np.diff(m[:, i + 1]) / H
    p = make_plant(plant, {}, initial_inputs=dict(zip(cls.inputs, m[0])))
    p.setup(H)
    ref = _continuous(cls, stop)
    err = 0.0
    for j in range(len(k) - 2):
        p.set_inputs(m[j].tolist())
        p.do_step(j, 1)
        y, r = p.get_outputs(), ref((j + 1) * H)
        err = max(err, abs(y[0] - r[0]) if n == 3 else math.hypot(y[0] - r[0], y[1] - r[1]))
    return err


def exactness(tmp, stop=10.0, exudyn_stop=2.0):
    from cosim import models as M
    from cosim.studies.simulate import simulate
    analytic = {"full": M.RentschFull, "reduced": M.RentschReduced,
                "linear": M.RentschLinear, "linear-di": M.RentschDoubleIntegrator,
                "beam": M.BeamNonlinear, "beam-linear": M.BeamLinear}
    fmus = {f"{pre}:{m}": cls for pre in ("fmu", "fmu3", "fmu-me", "fmu3-me")
            for m, cls in (("reduced", M.RentschReduced), ("linear", M.RentschLinear),
                           ("linear-di", M.RentschDoubleIntegrator))}
    files = {}
    for T in (stop, exudyn_stop):
        for beam in (False, True):
            for deriv in (True, False):
                names = (KIN[:3] if beam else KIN) if deriv else \
                    (("alpha",) if beam else ("alpha", "beta"))
                files[T, beam, deriv] = write_motion(
                    os.path.join(tmp, f"e{T:g}{beam:d}{deriv:d}.csv"), T, names)
    rows = []
    plants = list(analytic.items()) + list(fmus.items()) + [("exudyn", M.RentschFull)]
    for plant, cls in plants:
        beam = cls in (M.BeamNonlinear, M.BeamLinear)
        T = exudyn_stop if plant == "exudyn" else stop
        ref = _continuous(cls, T)
        row = {"plant": plant, "stop_time_s": T}
        for deriv in (True, False):
            out = os.path.join(tmp, "o")
            try:
                simulate(plant, files[T, beam, deriv], T, out)
            except Exception as exc:  # noqa: BLE001 - a plant that cannot run is reported
                row["error"] = f"{type(exc).__name__}: {exc}"
                break
            tr = _read_columns(os.path.join(out, "trajectory.csv"))
            row["derivatives_m" if deriv else "angles_only_m"] = _error(tr, ref, beam)
        if plant in analytic:
            row["tick_mean_start_rate_m"] = _alternative(plant, cls, T, "tick-mean")
            row["held_start_acceleration_m"] = _alternative(plant, cls, T, "held")
        rows.append(row)
    print(f"\nlargest ball position error against the continuous solution (target 1e-8 m; "
          f"exudyn: {exudyn_stop:g} s against the full model)")
    print(f"{'plant':<18}{'T':>5}{'derivatives':>13}{'angles only':>13}"
          f"{'tick-mean':>11}{'held acc':>10}")
    for r in rows:
        if "error" in r:
            print(f"{r['plant']:<18}{r['stop_time_s']:>5g}  not run: {r['error']}")
            continue
        alt = "".join(f"{r[k]:>11.2e}" if k in r else f"{'':>11}"
                      for k in ("tick_mean_start_rate_m", "held_start_acceleration_m"))
        print(f"{r['plant']:<18}{r['stop_time_s']:>5g}{r['derivatives_m']:>13.2e}"
              f"{r['angles_only_m']:>13.2e}{alt}")
    return rows


def _read_columns(path):
    import csv
    with open(path) as fh:
        rows = list(csv.reader(fh))
    data = np.array(rows[1:], dtype=float)
    return {n: data[:, j] for j, n in enumerate(rows[0])}


# --- 3. memory --------------------------------------------------------------------------

# the peak resident memory of this process: VmHWM (Linux; ru_maxrss would keep the
# parent's peak across fork and exec), else ru_maxrss
_READ = """
import resource, sys, time
from cosim.studies.inputs import InputTable
KIN = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")
t0 = time.perf_counter()
if sys.argv[1] != "-":
    t = InputTable(sys.argv[1], KIN, float(sys.argv[2]))
    t.setup(1e-3)
secs = time.perf_counter() - t0
t1 = time.perf_counter()
if sys.argv[1] != "-":
    for k in range(t.n_ticks + 1):
        t.row(k)
step_secs = time.perf_counter() - t1
try:
    with open("/proc/self/status") as fh:
        kib = next(int(l.split()[1]) for l in fh if l.startswith("VmHWM:"))
except (OSError, StopIteration):
    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(kib, secs, step_secs)
"""


def memory(tmp, mb):
    path = os.path.join(tmp, "big.csv")
    stop, chunk = 0.0, 100_000
    k0 = 0
    with open(path, "w") as fh:   # the motion with derivatives until the file has mb MB
        fh.write("time," + ",".join(KIN) + "\n")
        while fh.tell() < mb * 1e6:
            k = np.arange(k0, k0 + chunk)
            cols = [c.tolist() for c in motion(k * H)]
            fh.write("".join(f"{k[i] * H:.3f}," + ",".join(repr(c[i]) for c in cols) + "\n"
                             for i in range(chunk)))
            k0 += chunk
    stop = (k0 - 1) * H
    size = os.path.getsize(path)

    def run(*args):
        out = subprocess.run([sys.executable, "-c", _READ, *args], check=True,
                             capture_output=True, text=True).stdout.split()
        return int(out[0]) * 1024, float(out[1]), float(out[2])   # KiB
    base, _, _ = run("-")
    peak, secs, steps = run(path, f"{stop:.3f}")
    peak10, secs10, steps10 = run(path, "10")
    os.remove(path)
    res = {"file_mb": size / 1e6, "rows": k0, "stop_time_s": stop,
           "import_only_peak_rss_mb": base / 1e6, "read_whole_span_peak_rss_mb": peak / 1e6,
           "read_whole_span_s": secs, "every_tick_whole_span_s": steps,
           "read_10s_peak_rss_mb": peak10 / 1e6, "read_10s_s": secs10,
           "used_rows_mb": k0 * 7 * 8 / 1e6,
           "whole_tick_table_mb": (round(stop / H) + 1) * 6 * 8 / 1e6}
    print(f"\nreading a {size / 1e6:.0f} MB file ({k0} rows, {stop:g} s at 1 ms) and handing "
          f"out every tick: peak RSS {peak / 1e6:.0f} MB over its whole span (read {secs:.1f} "
          f"s, every tick {steps:.1f} s; the rows used are {res['used_rows_mb']:.0f} MB, a "
          f"whole tick table would be {res['whole_tick_table_mb']:.0f} MB), "
          f"{peak10 / 1e6:.0f} MB for 10 s of it ({secs10:.1f} s); a process that only "
          f"imports: {base / 1e6:.0f} MB")
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--repeat", type=int, default=3, help="runs per timing (minimum kept)")
    ap.add_argument("--plants", default="fmu:reduced,fmu3:reduced",
                    help="FMU plants for the speed figure")
    ap.add_argument("--mb", type=float, default=200.0, help="size of the memory test file")
    ap.add_argument("--skip-speed", action="store_true")
    ap.add_argument("--skip-exactness", action="store_true")
    ap.add_argument("--skip-memory", action="store_true")
    ap.add_argument("--out", default="results/benchmarks", help="output folder")
    args = ap.parse_args(argv)
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        if not args.skip_speed:
            out["speed"] = speed(args.plants.split(","), args.repeat, tmp)
        if not args.skip_exactness:
            out["exactness"] = exactness(tmp)
        if not args.skip_memory:
            out["memory"] = memory(tmp, args.mb)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "inputs.json"), "w") as fh:
        json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
