"""Fidelity benchmark suite: pairs of plants that must agree and pairs that must not.

Each pair runs the same open-loop input through both plants in the master (1 ms) and
reports the largest distance between the two ball positions. Kinematic plants get a
smooth two-axis plate motion (10 s); force-driven plants get a plate held by the same
PD force law on both sides, tracking a smooth angle profile (5 s). A pair whose plant is
not available here (an FMU that did not build, Exudyn missing) is reported as skipped
with the reason.

Run:  .venv/bin/python -m benchmarks.fidelity.run [--out DIR]
Writes DIR/fidelity.json and DIR/fidelity.csv (default results/benchmarks).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import time

import numpy as np

from cosim.core.component import Component
from cosim.blocks.sources import Signal
from cosim.core.errors import CosimError
from cosim.models.motion import tick_motion
from cosim.core.master import Master
from cosim.core.observers import Recorder
from cosim.plants import registry
from cosim.plants.registry import REGISTRY

A, FA, FB = 0.05, 0.5, 0.65


def plate_motion(h: float = 1e-3):
    """Two sines, held per tick by the one rule (cosim.models.motion.tick_triple)."""
    wa, wb = 2 * math.pi * FA, 2 * math.pi * FB
    a = tick_motion(lambda t: A * math.sin(wa * t), lambda t: A * wa * math.cos(wa * t), h)
    b = tick_motion(lambda t: A * math.sin(wb * t), lambda t: A * wb * math.cos(wb * t), h)
    return {"alpha": a[0], "alpha_dot": a[1], "alpha_ddot": a[2],
            "beta": b[0], "beta_dot": b[1], "beta_ddot": b[2]}


class PlatePD(Component):
    """F1, F2 from a cascade of PD laws: the plate angle reference leans against the
    ball (x'' = -A g sin(theta_x), so theta_ref = +k (x, x') rolls it back) plus a
    small excitation; the forces hold the plate on it (Ker's geometry, F1 at
    a1 = 0.225 m on x, F2 at b2 = 0.185 m on y). Sampled every tick."""

    feedthrough = True
    inputs = ("u", "v", "u_dot", "v_dot", "theta_x", "theta_y", "theta_x_dot", "theta_y_dot",
              "ref_x", "ref_y")
    outputs = ("F1", "F2")

    def __init__(self, name="pd", kp=8.0, kd=0.8, kb=0.6, kbd=0.5):
        self.name, self.kp, self.kd, self.kb, self.kbd = name, kp, kd, kb, kbd
        self.w = [0.0] * 10
        self._y = [0.0, 0.0]

    def set_inputs(self, values):
        self.w = values

    def do_step(self, tick, n):
        x, y, xd, yd, tx, ty, txd, tyd, rx, ry = self.w
        rx += self.kb * x + self.kbd * xd
        ry += self.kb * y + self.kbd * yd
        self._y = [(self.kp * (rx - tx) - self.kd * txd) / 0.225,
                   (self.kp * (ry - ty) - self.kd * tyd) / 0.185]

    def get_outputs(self):
        return self._y


def run_plant(name: str, stop: float):
    entry = REGISTRY[name]
    m = Master()
    if entry.input_kind == "force":
        m.add(Signal("ref", {"ref_x": lambda t: 0.02 * math.sin(2 * math.pi * 0.4 * t),
                             "ref_y": lambda t: 0.02 * math.cos(2 * math.pi * 0.3 * t) - 0.02}),
              period=0.001)
        m.add(PlatePD())
        p = m.add(registry.plant(name, {"u0": "0.05", "v0": "-0.03"}))
        for s in ("u", "v", "u_dot", "v_dot", "theta_x", "theta_y", "theta_x_dot",
                  "theta_y_dot"):
            m.connect(f"plant.{s}", f"pd.{s}")
        m.connect("ref.ref_x", "pd.ref_x")
        m.connect("ref.ref_y", "pd.ref_y")
        m.connect("pd.F1", "plant.F1")
        m.connect("pd.F2", "plant.F2")
    else:
        m.add(Signal("input", plate_motion()))
        p = m.add(registry.plant(name))
        for s in p.inputs:
            m.connect(f"input.{s}", f"plant.{s}")
    rec = Recorder(["plant.u", "plant.v"])
    m.observe(rec)
    t0 = time.perf_counter()
    m.run(stop)
    return rec.column("plant.u").copy(), rec.column("plant.v").copy(), time.perf_counter() - t0


# (a, b, expectation, tolerance in m for pairs that must agree, what it shows)
PAIRS = [
    ("fmu:reduced", "reduced", "agree", 1e-8, "FMU (FMI 2 CS) vs the Python form"),
    ("fmu3:reduced", "reduced", "agree", 1e-8, "FMU (FMI 3 CS) vs the Python form"),
    ("fmu3:reduced", "fmu:reduced", "agree", 1e-12, "FMI 3.0 vs FMI 2.0 build"),
    ("fmu-me:reduced", "reduced", "agree", 1e-7, "Model Exchange (scipy) vs the Python form"),
    ("fmu:linear", "linear", "agree", 1e-8, "FMU vs the Python form"),
    ("fmu:linear-di", "linear-di", "agree", 1e-8, "FMU vs the Python form"),
    ("fmu:ker", "ker", "agree", 1e-8, "FMU vs the Python form"),
    ("exudyn", "full", "agree", 1e-4, "multibody vs the analytic full model"),
    ("exudyn-ker", "ker", "agree", 1e-3, "multibody vs Ker's coupled model"),
    ("reduced", "full", "differ", None, "no spin, r_C = r_B (eq 3.58, 3.61)"),
    ("linear", "full", "differ", None, "linearised (eq 3.53/3.54)"),
    ("linear-di", "full", "differ", None, "double integrators (eq 3.71)"),
    ("linear-di", "reduced", "differ", None, "linearised reduced model"),
    ("ker-decoupled", "ker", "differ", None, "decoupled (eq 10-11)"),
]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/benchmarks", help="output folder")
    args = ap.parse_args(argv)
    cache = {}
    rows = []
    for a, b, expect, tol, what in PAIRS:
        row = {"a": a, "b": b, "expect": expect, "tol_m": tol, "what": what}
        missing = [n for n in (a, b) if n not in REGISTRY]
        if missing:
            row.update(status="skipped", reason=f"plant {missing[0]} is not registered here")
            rows.append(row)
            continue
        try:
            stop = 5.0 if REGISTRY[a].input_kind == "force" else 10.0
            for n in (a, b):
                if n not in cache:
                    cache[n] = run_plant(n, stop)
            (ua, va, wa), (ub, vb, wb) = cache[a], cache[b]
            k = min(len(ua), len(ub))
            dev = float(np.hypot(ua[:k] - ub[:k], va[:k] - vb[:k]).max())
            if expect == "agree":
                status = "pass" if dev <= tol else "FAIL"
            else:  # expected to differ: the deviation is the result, there is no bound
                status = "measured"
            row.update(status=status, max_dev_m=dev, wall_a_s=wa, wall_b_s=wb)
        except CosimError as exc:
            row.update(status="error", reason=str(exc))
        rows.append(row)
    print(f"{'pair':<32}{'expect':>8}{'tol [m]':>10}{'max dev [m]':>13}{'status':>9}  what")
    for r in rows:
        dev = f"{r['max_dev_m']:.3e}" if "max_dev_m" in r else "-"
        tol = "-" if r["tol_m"] is None else f"{r['tol_m']:.0e}"
        print(f"{r['a'] + ' vs ' + r['b']:<32}{r['expect']:>8}{tol:>10}{dev:>13}"
              f"{r['status']:>9}  {r['what']}" + (f" ({r['reason']})" if "reason" in r else ""))
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "fidelity.json"), "w") as fh:
        json.dump(rows, fh, indent=2)
    keys = ["a", "b", "expect", "tol_m", "max_dev_m", "status", "what", "reason"]
    with open(os.path.join(args.out, "fidelity.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    return 0 if all(r["status"] in ("pass", "skipped", "measured") for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
