"""Performance suite: every figure is a ratio against a baseline measured in the same run.

1. Closed loop: the lqr-step scenario (reference and LQR controller at 10 ms, servo and a
   built FMU plant at 1 ms, its 16 signals recorded each tick, as ``run_scenario`` runs
   it) in the master, against a bare fmpy loop on the same FMU (set inputs, doStep, get
   outputs, nothing else); ``--repeat`` pairs of runs, the two of a pair one after the
   other, and the ratio is the median of the pairs' ratios (the 2-core machine's speed
   drifts by up to 1.6x within a minute: a pair sees one speed, the minima of the two
   columns may not).
   Target: <= 1.3x the bare loop's time per step.
2. The same closed loop with libcosim (libcosimpy, where installed) stepping the FMU and
   the same Python controller and servo between its steps. Target: master at least as
   fast.
3. Real-time factor of each plant at 1 ms in the master (open loop, its outputs
   recorded). Targets: every analytic plant's FMU >= 50x, ``full`` >= 40x,
   ``exudyn-ker`` >= 10x. The sines change every tick; a force-driven multibody plant
   pays Exudyn's initial-acceleration solve at each new force, so ``exudyn-ker`` and
   ``exudyn-contact-ker`` also run with their forces held 10 ms (``HELD_FORCES``), as
   Ker's controller holds them.
4. Wall time of the default compare-models suite (the physical ball included) and of
   validity-map at its default size, serial and with 2 jobs; beside compare-models' the
   sum of its runs' own times (``runs_s``: what the suite costs with no overhead),
   that of its per-scenario files (``files_s``: a CSV and a PNG each) and the wall time
   of the runs alone (``runs_wall_s``). Target: <= 30 s with 2 jobs.
5. A profile of the closed loop: where the time goes.

Beside each part, ``gauge_s``: one fixed pure-Python workload run on both cores at once
(:func:`gauge`, a time per core), taken before and after it. On a machine whose speed
drifts it tells the phase a figure was measured in: two figures are comparable where
their gauges are.

Run:  .venv/bin/python -m benchmarks.performance.run [--seconds 10] [--quick]
Writes results/benchmarks/performance.json and prints the tables.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import statistics
import tempfile
import time

from benchmarks.performance.bench_fmu import bare_fmpy
from benchmarks.performance.bench_plants import in_master as plant_in_master
from cosim.plants.registry import REGISTRY
from cosim.studies.scenarios import SCENARIOS
from cosim.studies.systems import build
from benchmarks.performance import description

H = 1e-3
#: Ker's controller period, at which the force-driven plants' inputs change in his loops
KER_PERIOD = 0.01
#: the plants also run with their forces held KER_PERIOD (their cost is per new force)
HELD_FORCES = ("exudyn-ker", "exudyn-contact-ker")


def closed_loop_master(plant: str, seconds: float) -> float:
    """Wall seconds of lqr-step on ``plant``, recorded as ``run_scenario`` records it
    (the scenario's recorder; ``record=False``: no second record of every output)."""
    m, _ = build(SCENARIOS["lqr-step"], plant)
    return m.run(seconds, record=False).wall_s


def closed_loop_libcosim(path: str, seconds: float):
    """lqr-step with libcosim stepping the FMU; controller and servo in Python between
    the steps, inputs through an override manipulator, outputs from a last-value
    observer, every output kept each tick. Returns wall seconds or None."""
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimManipulator import CosimManipulator
        from libcosimpy.CosimObserver import CosimObserver
        from libcosimpy.CosimSlave import CosimLocalSlave
    except Exception as exc:  # not installed or its native library does not load
        return None, f"libcosimpy not usable: {type(exc).__name__}: {exc}"
    from fmpy import read_model_description
    from cosim.controllers import StateFeedback, lqr_axis
    from cosim.models import Ball
    from cosim.blocks.servo import PlateServo
    log_output_level(CosimLogLevel.ERROR)
    md = read_model_description(path)
    if not md.fmiVersion.startswith("2"):
        return None, "libcosim imports FMI 2.0 only"
    vr = {v.name: v.valueReference for v in md.modelVariables}
    servo = PlateServo()
    servo.setup(H)
    in_vr = [vr[n] for n in servo.outputs]
    out_names = ("u", "u_dot", "v", "v_dot")
    out_vr = [vr[n] for n in out_names]
    scn = SCENARIOS["lqr-step"]
    ball = Ball(m=0.01, r=0.02, hollow=True)
    du, dv = lqr_axis(ball, scn.q if hasattr(scn, "q") else 10.0, 1.0, "u"), \
        lqr_axis(ball, 10.0, 1.0, "v")
    ctrl = StateFeedback(du.K, du.k0, dv.K, dv.k0)
    ex = CosimExecution.from_step_size(int(round(H * 1e9)))
    slave = CosimLocalSlave(fmu_path=path, instance_name="plant")
    idx = ex.add_local_slave(slave)
    man = CosimManipulator.create_override()
    ex.add_manipulator(man)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    n = round(seconds / H)
    rows = []
    y = [0.0] * 4
    t0 = time.perf_counter()
    for k in range(n):
        if k % 10 == 0:
            r = 0.1 if k * H >= 0.5 else 0.0
            ctrl.set_inputs([y[0], y[1], y[2], y[3], r, r])
            ctrl.do_step(k, 10)
        servo.set_inputs(ctrl.get_outputs())
        servo.do_step(k, 1)
        man.slave_real_values(idx, in_vr, list(servo.get_outputs()))
        if not ex.step(1):
            return None, f"libcosim step {k} failed"
        y = obs.last_real_values(idx, out_vr)
        rows.append(y)
    wall = time.perf_counter() - t0
    del slave
    return wall, ""


def _gauge_one(_=None) -> float:
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        acc = 0.0
        for i in range(2_000_000):
            acc += i * 0.5
        best = min(best, time.perf_counter() - t0)
    return best


def gauge(processes: int = 2) -> list[float]:
    """Seconds of a fixed pure-Python workload (2e6 float additions in a loop, the best
    of three) in ``processes`` processes at once, sorted: a reading of the machine's
    speed at this moment. One process is not enough: the two cores of this machine do
    not always run at one speed (measured: 0.11 s on one beside 0.24 s on the other),
    and a study on two workers needs both."""
    import multiprocessing
    with multiprocessing.get_context("spawn").Pool(processes) as pool:
        return sorted(pool.map(_gauge_one, range(processes)))


def timed_cli(args: list[str]) -> float:
    import subprocess
    import sys
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "cosim", *args], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def profile_closed_loop(plant: str, seconds: float, top: int = 12) -> str:
    m, _ = build(SCENARIOS["lqr-step"], plant)
    pr = cProfile.Profile()
    pr.enable()
    m.run(seconds, record=False)
    pr.disable()
    s = io.StringIO()
    pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(top)
    return s.getvalue()


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=5,
                    help="pairs of closed-loop runs (bare fmpy, master), one after the other; "
                    "the median of the pairs' ratios counts (default 5)")
    ap.add_argument("--quick", action="store_true",
                    help="skip the compare-models / validity-map wall times")
    ap.add_argument("--closed-loop", action="store_true",
                    help="parts 1 and 2 only (the closed loop against the bare fmpy loop "
                    "and libcosim)")
    ap.add_argument("--out", default="results/benchmarks", help="output folder")
    args = ap.parse_args(argv)
    T, n = args.seconds, round(args.seconds / H)
    res = {"seconds": T, "gauge_s": {"start": gauge()}}
    print("machine gauge " + ", ".join(f"{g:.3f}" for g in res["gauge_s"]["start"])
          + " s (one a core, see gauge(); lower is faster)")

    from cosim.plants.fmu_plants import make_fmu_plant
    fmu = make_fmu_plant("fmu:reduced", {})
    path = str(fmu.path)
    bare_runs, master_runs = [], []
    for _ in range(max(1, args.repeat)):  # in turn, so that both see the same machine
        bare_runs.append(bare_fmpy(path, "kinematic", T))
        master_runs.append(closed_loop_master("fmu:reduced", T))
    ratio = statistics.median(m / b for m, b in zip(master_runs, bare_runs))
    t_bare, t_master = min(bare_runs), min(master_runs)
    t_lc, why = closed_loop_libcosim(path, T)
    res["closed_loop"] = {"bare_fmpy_us_per_step": 1e6 * t_bare / n,
                          "master_us_per_step": 1e6 * t_master / n,
                          "master_over_bare": ratio,
                          "master_over_bare_of_minima": t_master / t_bare,
                          "runs": args.repeat,
                          "bare_fmpy_us_per_step_all": [1e6 * t / n for t in bare_runs],
                          "master_us_per_step_all": [1e6 * t / n for t in master_runs],
                          "libcosim_us_per_step": None if t_lc is None else 1e6 * t_lc / n,
                          "master_over_libcosim": None if t_lc is None else t_master / t_lc,
                          "libcosim_note": why}
    print(f"1. closed loop lqr-step on fmu:reduced, {T:g} s at 1 ms")
    c = res["closed_loop"]
    print(f"   master/bare {c['master_over_bare']:.2f} (median of {args.repeat} pairs of runs; "
          f"target <= 0.5, issue 31); fastest runs: bare fmpy loop {c['bare_fmpy_us_per_step']:.1f} "
          f"us/step, master {c['master_us_per_step']:.1f} us/step")
    if t_lc is not None:
        print(f"2. libcosim with the same Python controller and servo "
              f"{c['libcosim_us_per_step']:.1f} us/step: master/libcosim "
              f"{c['master_over_libcosim']:.2f} (target <= 1)")
    else:
        print(f"2. libcosim: skipped ({why})")
    if args.closed_loop:
        _write(args.out, res)
        return res

    rtf = {}
    for name, entry in REGISTRY.items():
        if "-me:" in name:
            continue
        try:
            wall = plant_in_master(name, T)
        except Exception as exc:  # a plant that cannot run here is reported, not hidden
            rtf[name] = {"error": str(exc)}
            continue
        rtf[name] = {"wall_s": wall, "real_time_factor": T / wall}
    res["real_time_factor"] = rtf
    # the force-driven multibody plants recompute their accelerations at each new force
    # (plant.py, _apply_forces): above, new forces every tick, their worst case; in Ker's
    # loops the controller holds them 10 ms
    held = {}
    for name in HELD_FORCES:
        if "wall_s" in rtf.get(name, {}):
            wall = plant_in_master(name, T, input_period=KER_PERIOD)
            held[name] = {"wall_s": wall, "real_time_factor": T / wall}
    res["real_time_factor_forces_held_10ms"] = held
    res["gauge_s"]["after_real_time_factors"] = gauge()
    print(f"3. real-time factor at 1 ms (open loop in the master, recorded), {T:g} s")
    for name, r in rtf.items():
        print(f"   {name:<16}" + (f"{r['real_time_factor']:8.1f}x" if "wall_s" in r
                                  else f"  error: {r['error']}"))
    for name, r in held.items():
        print(f"   {name:<16}{r['real_time_factor']:8.1f}x with the forces held "
              f"{KER_PERIOD * 1e3:g} ms (Ker's controller period; above: new every tick)")

    if not args.quick:
        with tempfile.TemporaryDirectory() as tmp:
            w = {}
            for jobs in (1, 2):
                out = os.path.join(tmp, f"cm{jobs}")
                w[f"compare_models_jobs{jobs}_gauge_s"] = gauge()
                w[f"compare_models_jobs{jobs}_s"] = timed_cli(
                    ["compare-models", "--no-progress", "--jobs", str(jobs), "--out", out])
                # beside it, what its runs cost by themselves (the physical ball included)
                with open(os.path.join(out, "summary.json")) as fh:
                    cm = json.load(fh)
                w[f"compare_models_jobs{jobs}_runs_s"] = cm["sim_s"]
                w[f"compare_models_jobs{jobs}_files_s"] = cm["files_s"]
                w[f"compare_models_jobs{jobs}_runs_wall_s"] = cm["wall_s"]
                w[f"validity_map_jobs{jobs}_s"] = timed_cli(
                    ["validity-map", "--no-progress", "--jobs", str(jobs), "--out",
                     os.path.join(tmp, f"vm{jobs}")])
        res["wall_times"] = w
        res["gauge_s"]["after_wall_times"] = gauge()
        print("4. wall time (whole command, process start included)")
        for k, v in w.items():
            print(f"   {k:<34}" + (", ".join(f"{g:.3f}" for g in v) + " s"
                                      if k.endswith("gauge_s") else f"{v:8.1f} s"))

    prof = profile_closed_loop("fmu:reduced", min(T, 5.0))
    res["profile"] = prof
    print("5. profile of the closed loop (cProfile, by own time)")
    print("\n".join("   " + line for line in prof.splitlines()[:30]))
    _write(args.out, res)


def _write(folder: str, res: dict) -> None:
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, "performance.json"), "w") as fh:
        json.dump(res, fh, indent=2)


if __name__ == "__main__":
    main()
