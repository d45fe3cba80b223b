"""Real-time factor and accuracy of the Exudyn multibody plant at 1 ms, and where the time goes.

The scenario is the smooth two-axis excitation of tests/unit/exudyn/test_exudyn.py (alpha, beta sines
of 0.05 rad at 0.5 and 0.65 Hz; the ball starts at (0.02, -0.03) m with the rates that
keep it near the middle). For every solver setting of the kinematic plant:

(a) bare: the plant alone, set_inputs / do_step / get_outputs once per 1 ms tick with the
    inputs precomputed;
(b) master: a source, the plant and a recorder of all its outputs in the master;
    the same two for the analytic full model ModelPlant(RentschFull) in the same run
    give the ratios;
(c) accuracy: the plant and the analytic full model side by side in one master on the
    same inputs: max ball-position distance between them, and to Rentsch's full model
    integrated with the exact, continuous inputs (DOP853, rtol 1e-11); max contact slip
    (m/s) and |gap| (m) from the plant's diagnostics.

(d) per-step cost: the bare loops of the Exudyn plant (default settings) and of the
    analytic full model, alternated ``--repeat`` times in the same run, best of each, in
    microseconds per 1 ms tick and as the ratio Exudyn / analytic; once with the sampled
    inputs of (a) (angle, rate and acceleration of the sines: the next tick's inputs do
    not continue the last tick's polynomial, so the plant carries the ball over a plate
    jump every tick) and once with servo-like inputs (angle and rate integrated exactly
    from the held acceleration, as cosim.servo.PlateServo delivers them: no jumps).

Real-time factor = simulated seconds / wall seconds; CPU seconds (process time) are given
too, because the two cores of this machine are shared. Then the force-driven plant with
a PD plate law in the master, a cProfile of the bare kinematic loop and Exudyn's own
solver timers.

Run:  .venv/bin/python -m benchmarks.performance.bench_exudyn [--seconds 10]
Writes results/benchmarks/exudyn.json.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import math
import os
import pstats
import time

import numpy as np

from cosim.core.component import Component
from cosim.plants.analytic import ModelPlant
from cosim.blocks.sources import Signal
from cosim.core.master import Master
from cosim.models import Ball, KerCoupled, RentschFull
from cosim.models.ball import G
from cosim.models.exudyn import make_exudyn_ker_plant, make_exudyn_plant
from cosim.models.exudyn.builder import read_state
from cosim.models.ker import KerParams
from cosim.core.observers import Recorder
from benchmarks.performance import description

H = 1e-3
A, FA, FB = 0.05, 0.5, 0.65
BALL = Ball()
SETTINGS = [
    ("default", {}),
    ("tol 1e-8", {"solver.tolerance": 1e-8}),
    ("tol 1e-6", {"solver.tolerance": 1e-6}),
    ("rho 1.0", {"solver.spectral_radius": 1.0}),
    ("rho 0.6", {"solver.spectral_radius": 0.6}),
    ("2 substeps", {"solver.substeps": 2}),
    ("4 substeps", {"solver.substeps": 4}),
]


def excitation():
    wa, wb = 2 * math.pi * FA, 2 * math.pi * FB
    return {"alpha": lambda t: A * math.sin(wa * t),
            "alpha_dot": lambda t: A * wa * math.cos(wa * t),
            "alpha_ddot": lambda t: -A * wa * wa * math.sin(wa * t),
            "beta": lambda t: A * math.sin(wb * t), "beta_dot": lambda t: A * wb * math.cos(wb * t),
            "beta_ddot": lambda t: -A * wb * wb * math.sin(wb * t)}


def w0():
    """The inputs at t = 0, given to the plants so that nothing is rebuilt at tick 0."""
    return {k: f(0.0) for k, f in excitation().items()}


def initial():
    c = BALL.c
    return {"u0": 0.02, "v0": -0.03, "u_dot0": -c * G * A / (2 * math.pi * FB),
            "v_dot0": c * G * A / (2 * math.pi * FA)}


def sampled_inputs(n):
    """The inputs of n ticks, each sampled from the sines."""
    f = list(excitation().values())
    return [[g(k * H) for g in f] for k in range(n)]


def servo_like_inputs(n):
    """Angle and rate integrated exactly from the sampled acceleration held over each
    tick (what the plate servo delivers): tick k + 1 starts where tick k's polynomial
    ends."""
    w = sampled_inputs(n)
    out = [list(w[0])]
    for k in range(1, n):
        a, ad, add, b, bd, bdd = out[-1]
        out.append([a + ad * H + 0.5 * add * H * H, ad + add * H, w[k][2],
                    b + bd * H + 0.5 * bdd * H * H, bd + bdd * H, w[k][5]])
    return out


def bare(plant, seconds, inputs=None):
    """Wall and CPU seconds of the plant alone over ``seconds`` at 1 ms."""
    n = round(seconds / H)
    w = sampled_inputs(n) if inputs is None else inputs
    plant.setup(H)
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(n):
        plant.set_inputs(w[k])
        plant.do_step(k, 1)
        plant.get_outputs()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    plant.terminate()
    return wall, cpu


class Contact:
    """Observer: max slip and |gap| of the Exudyn plant."""

    def __init__(self, plant):
        self.plant, self.slip, self.gap = plant, 0.0, 0.0

    def start(self, master, n_end):
        pass

    def observe(self, tick):
        d = self.plant.diagnostics()
        self.slip = max(self.slip, d["slip"])
        self.gap = max(self.gap, abs(d["gap"]))

    def finish(self, tick):
        pass


def alone_in_master(plant, seconds):
    """Wall and CPU seconds of a source, the plant and a recorder of all its outputs."""
    m = Master(h=H)
    m.add(Signal("src", excitation()))
    m.add(plant)
    for n in plant.inputs:
        m.connect(f"src.{n}", f"{plant.name}.{n}")
    m.observe(Recorder([f"{plant.name}.{o}" for o in plant.outputs]))
    t0, c0 = time.perf_counter(), time.process_time()
    m.run(seconds)
    return time.perf_counter() - t0, time.process_time() - c0


def in_master(params, seconds, exact):
    m = Master(h=H)
    m.add(Signal("src", excitation()))
    ic = initial()
    exu = m.add(make_exudyn_plant({**ic, **params}, name="exu", initial_inputs=w0()))
    m.add(ModelPlant(RentschFull(ball=BALL), name="ref", initial=ic, initial_inputs=w0()))
    for n in exu.inputs:
        m.connect(f"src.{n}", f"exu.{n}")
        m.connect(f"src.{n}", f"ref.{n}")
    rec = Recorder(["exu.u", "exu.v", "ref.u", "ref.v"])
    m.observe(rec)
    t0, c0 = time.perf_counter(), time.process_time()
    m.run(seconds)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    D = rec.as_dict()
    err_ref = float(np.hypot(D["exu.u"] - D["ref.u"], D["exu.v"] - D["ref.v"]).max())
    u, v = exact
    err_exact = float(np.hypot(D["exu.u"] - u, D["exu.v"] - v).max())
    err_ref_exact = float(np.hypot(D["ref.u"] - u, D["ref.v"] - v).max())
    # contact checks in a separate short run (the observer costs more than the plant)
    m2 = Master(h=H)
    m2.add(Signal("src", excitation()))
    exu2 = m2.add(make_exudyn_plant({**ic, **params}, name="exu", initial_inputs=w0()))
    for n in exu2.inputs:
        m2.connect(f"src.{n}", f"exu.{n}")
    contact = Contact(exu2)
    m2.observe(contact)
    m2.run(min(seconds, 2.0))
    return {"master_wall_s": wall, "master_cpu_s": cpu, "err_vs_analytic_m": err_ref,
            "err_vs_exact_m": err_exact, "analytic_err_vs_exact_m": err_ref_exact,
            "slip_max_m_s": contact.slip, "gap_max_m": contact.gap}


def exact_solution(seconds):
    from scipy.integrate import solve_ivp
    model = RentschFull(ball=BALL)
    f = list(excitation().values())
    x0 = model.initial_state(initial(), [g(0.0) for g in f])
    t = np.arange(round(seconds / H) + 1) * H
    sol = solve_ivp(lambda tt, x: model.rhs(x, [g(tt) for g in f]), (0.0, t[-1]), x0,
                    method="DOP853", rtol=1e-11, atol=1e-13, t_eval=t)
    return sol.y[0], sol.y[1]


class PlatePD(Component):
    """PD law on Ker's plate angles (as in tests/unit/exudyn/test_exudyn.py)."""

    feedthrough = True
    inputs = ("theta_x", "theta_y", "theta_x_dot", "theta_y_dot")
    outputs = ("F1", "F2")

    def __init__(self, name, J_ball, wn=60.0, zeta=0.7, Ath=0.02):
        p = KerParams()
        self.name, self.p, self.k, self.c, self.A = name, p, wn * wn, 2 * zeta * wn, Ath
        self.Jx, self.Jy = p.J_px + J_ball, p.J_py + J_ball
        self.w, self._y = [0.0] * 4, [0.0, 0.0]

    def set_inputs(self, values):
        self.w = list(values)

    def do_step(self, tick, n):
        t = tick * self.h
        rx, ry = self.A * math.sin(math.pi * t), self.A * math.sin(0.7 * math.pi * t)
        tx, ty, txd, tyd = self.w
        self._y = [self.Jx * (self.k * (rx - tx) - self.c * txd) / self.p.a1,
                   self.Jy * (self.k * (ry - ty) - self.c * tyd) / self.p.b2]

    def get_outputs(self):
        return self._y


def ker_closed_loop(seconds):
    ball = Ball(m=0.085, r=0.025, hollow=False)
    c = ball.c
    ic = {"u0": -0.03, "v0": 0.02, "u_dot0": c * G * 0.02 / math.pi,
          "v_dot0": c * G * 0.02 / (0.7 * math.pi)}
    out = {}
    plants = (("exudyn-ker", make_exudyn_ker_plant(ic, name="p")),
              ("ker (ModelPlant)", ModelPlant(KerCoupled(ball=ball), name="p", initial=ic)))
    for label, plant in plants:
        m = Master(h=H)
        m.add(plant)
        m.add(PlatePD("pd", ball.J))
        for s in PlatePD.inputs:
            m.connect(f"p.{s}", f"pd.{s}")
        for s in PlatePD.outputs:
            m.connect(f"pd.{s}", f"p.{s}")
        rec = Recorder(["p.u", "p.v"])
        m.observe(rec)
        t0, c0 = time.perf_counter(), time.process_time()
        m.run(seconds)
        out[label] = {"wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
                      "u": rec.column("p.u"), "v": rec.column("p.v")}
    e = float(np.hypot(out["exudyn-ker"]["u"] - out["ker (ModelPlant)"]["u"],
                       out["exudyn-ker"]["v"] - out["ker (ModelPlant)"]["v"]).max())
    return {k: {"wall_s": v["wall_s"], "cpu_s": v["cpu_s"]} for k, v in out.items()}, e


def per_step_cost(seconds, repeat):
    """Best-of-``repeat`` microseconds per tick of the bare loops, Exudyn (default
    settings) and the analytic full model alternated in one run, for both input kinds."""
    n = round(seconds / H)
    out = {}
    for kind, inputs in (("sampled", sampled_inputs(n)), ("servo-like", servo_like_inputs(n))):
        w_start = dict(zip(excitation(), inputs[0]))
        best = {"exudyn": math.inf, "full": math.inf}
        jumps = None
        for _ in range(repeat):
            exu = make_exudyn_plant(initial(), initial_inputs=w_start)
            wall, _ = bare(exu, seconds, inputs)
            best["exudyn"] = min(best["exudyn"], wall / n * 1e6)
            jumps = getattr(exu, "jumps", None)   # counted since the carry exists
            ana = ModelPlant(RentschFull(ball=BALL), name="plant", initial=initial(),
                             initial_inputs=w_start)
            wall, _ = bare(ana, seconds, inputs)
            best["full"] = min(best["full"], wall / n * 1e6)
        out[kind] = {"exudyn_us_per_tick": best["exudyn"], "full_us_per_tick": best["full"],
                     "ratio": best["exudyn"] / best["full"], "jumps_carried": jumps}
    return out


def profile_bare(seconds, top=14):
    plant = make_exudyn_plant(initial(), initial_inputs=w0())
    pr = cProfile.Profile()
    pr.enable()
    bare(plant, seconds)
    pr.disable()
    buf = io.StringIO()
    pstats.Stats(pr, stream=buf).sort_stats("tottime").print_stats(top)
    lines = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
    start = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls"))
    return "\n".join(lines[start:start + top + 1])


def solver_timers(seconds):
    """Exudyn's own timers over the bare loop (seconds per category)."""
    plant = make_exudyn_plant(initial(), initial_inputs=w0())
    plant.setup(H)
    s = plant._sys
    s.settings.show.computationTime = True      # switches the solver's timers on
    s.solver.InitializeSolver(s.mbs, s.settings)
    read_state(s)
    f = list(excitation().values())
    n = round(seconds / H)
    for k in range(n):
        plant.set_inputs([g(k * H) for g in f])
        plant.do_step(k, 1)
    t = s.solver.timer
    keys = ("factorization", "jacobianAE", "jacobianODE2", "massMatrix", "ODE2RHS", "AERHS",
            "reactionForces", "newtonIncrement", "integrationFormula", "visualization",
            "overhead", "python")
    res = {k: getattr(t, k) for k in keys}
    res["newton_per_step"] = s.solver.it.newtonStepsCount / n
    res["jacobians_per_step"] = s.solver.it.newtonJacobiCount / n
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--out", default="results/benchmarks", help="output folder")
    ap.add_argument("--repeat", type=int, default=5,
                    help="runs of each bare loop for the per-step cost (best is kept)")
    args = ap.parse_args(argv)
    T = args.seconds
    exact = exact_solution(T)
    analytic = lambda: ModelPlant(RentschFull(ball=BALL), name="plant", initial=initial(),
                                  initial_inputs=w0())
    wall_a, cpu_a = bare(analytic(), T)
    wall_am, cpu_am = alone_in_master(analytic(), T)
    rows = []
    for label, params in SETTINGS:
        mk = lambda: make_exudyn_plant({**initial(), **params}, initial_inputs=w0())
        wall_b, cpu_b = bare(mk(), T)
        wall_m, cpu_m = alone_in_master(mk(), T)
        r = {"setting": label, "params": params, "bare_wall_s": wall_b, "bare_cpu_s": cpu_b,
             "rtf_bare": T / wall_b, "rtf_bare_cpu": T / cpu_b,
             "bare_over_analytic": wall_b / wall_a,
             "alone_master_wall_s": wall_m, "alone_master_cpu_s": cpu_m,
             "rtf_master": T / wall_m, "rtf_master_cpu": T / cpu_m,
             "master_over_analytic": wall_m / wall_am}
        r.update(in_master(params, T, exact))
        rows.append(r)
    print(f"Exudyn kinematic plant, {T:g} s simulated at 1 ms communication steps. Analytic "
          f"full model (ModelPlant, RK4) in the same run: bare {wall_a:.3f} s "
          f"(RTF {T / wall_a:.0f}), in the master {wall_am:.3f} s (RTF {T / wall_am:.0f}).")
    print(f"{'setting':<12}{'bare [s]':>9}{'RTF':>6}{'/full':>6}{'master [s]':>11}{'RTF':>6}"
          f"{'RTF cpu':>8}{'/full':>6}{'err vs full':>12}{'vs exact':>10}{'slip':>9}{'gap':>9}")
    for r in rows:
        print(f"{r['setting']:<12}{r['bare_wall_s']:>9.3f}{r['rtf_bare']:>6.1f}"
              f"{r['bare_over_analytic']:>6.2f}{r['alone_master_wall_s']:>11.3f}"
              f"{r['rtf_master']:>6.1f}{r['rtf_master_cpu']:>8.1f}{r['master_over_analytic']:>6.2f}"
              f"{r['err_vs_analytic_m']:>12.2e}{r['err_vs_exact_m']:>10.2e}"
              f"{r['slip_max_m_s']:>9.1e}{r['gap_max_m']:>9.1e}")
    print("bare: the plant alone; master: source + plant + recorder of all outputs; /full: "
          "time over the analytic plant's in the same setting.\nerr vs full: max |ball "
          "position - analytic full model's| over the run, both in one master; vs exact: "
          "against the full model\nintegrated with the continuous inputs (the analytic "
          f"plant itself is {rows[0]['analytic_err_vs_exact_m']:.2e} m off that: its per-tick "
          "restart of the input polynomial).")
    cost = per_step_cost(min(T, 5.0), args.repeat)
    print(f"\nPer-step cost, bare loops, best of {args.repeat} ({min(T, 5.0):g} s each, "
          "Exudyn default settings and the analytic full model alternated):")
    for kind, c in cost.items():
        print(f"  {kind:<11} exudyn {c['exudyn_us_per_tick']:6.1f} us/tick, full "
              f"{c['full_us_per_tick']:6.1f} us/tick, ratio {c['ratio']:.2f} "
              f"(plate jumps carried: {c['jumps_carried']})")
    ker, ker_err = ker_closed_loop(min(T, 5.0))
    Tk = min(T, 5.0)
    print(f"\nForce-driven, PD plate law in the master, {Tk:g} s:")
    for k, v in ker.items():
        print(f"  {k:<18} {v['wall_s']:.3f} s wall (RTF {Tk / v['wall_s']:.1f}), "
              f"{v['cpu_s']:.3f} s CPU")
    print(f"  max ball-position difference exudyn-ker vs KerCoupled: {ker_err:.2e} m "
          f"(25 mm ball: Ker's model drops the radius terms)")
    prof = profile_bare(min(T, 5.0))
    print(f"\nProfile of the bare kinematic loop ({min(T, 5.0):g} s, cProfile, by own time):")
    print(prof)
    timers = solver_timers(min(T, 5.0))
    n = round(min(T, 5.0) / H)
    print("\nExudyn's solver timers over the same loop (us per step):")
    print("  " + ", ".join(f"{k} {v / n * 1e6:.1f}" for k, v in timers.items()
                           if not k.endswith("_per_step")))
    print(f"  Newton iterations per step {timers['newton_per_step']:.2f}, "
          f"Jacobians per step {timers['jacobians_per_step']:.2f}")
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "exudyn.json"), "w") as fh:
        json.dump({"seconds": T, "analytic_bare_wall_s": wall_a, "analytic_bare_cpu_s": cpu_a,
                   "analytic_master_wall_s": wall_am, "analytic_master_cpu_s": cpu_am,
                   "rows": rows, "per_step_cost": cost, "ker": ker, "ker_err_m": ker_err, "profile": prof,
                   "solver_timers_s": timers}, fh, indent=2)


if __name__ == "__main__":
    main()
