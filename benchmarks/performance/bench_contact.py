"""Real-time factor of the unilateral-contact multibody plant ``exudyn-contact`` against
the glued ``exudyn`` plant, in the same run, on three motions at 1 ms.

* ``rolling``: the smooth two-axis excitation of bench_exudyn.py (sines of 0.05 rad at
  0.5 and 0.65 Hz, the ball near the middle): the contact holds throughout, so this is
  the cost of the event checks (the contact demand evaluated every solver step);
  also the largest ball-position difference between the two plants;
* ``bouncing``: a ball dropped from 5 cm onto a level plate at rest (restitution 0.5),
  flights, impacts and rolling;
* ``thrown``: an 8 Hz, 0.05 rad sine about x with the ball at v = 0.1 m: the plate throws
  the ball off (lift-off, flight, landings while the plate keeps moving).

The plants alone, set_inputs / do_step / get_outputs once per tick with the inputs
precomputed; each timing is the best of ``--repeat`` runs (the cores are shared).
Then the force-driven pair, ``exudyn-ker`` and ``exudyn-contact-ker``, each under a PD
plate law on 0.02 rad sines computed in the loop from its own outputs (the ball rolls;
at most 5 s: later the ball drifts off Table 1's plate).
Real-time factor = simulated seconds / wall seconds.

Run:  python -m benchmarks.performance.bench_contact [--seconds 10] [--repeat 3]
Writes results/benchmarks/contact.json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

from cosim.models.ball import G, Ball
from cosim.models.exudyn import make_exudyn_ker_plant, make_exudyn_plant
from cosim.models.exudyn.contact import make_exudyn_contact_plant
from cosim.models.exudyn.contact_ker import make_exudyn_contact_ker_plant
from cosim.models.ker import KER_BALL, KerParams
from benchmarks.performance import description

H = 1e-3
NAMES = ("alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot")


def sines(A=0.05, fa=0.5, fb=0.65):
    wa, wb = 2 * math.pi * fa, 2 * math.pi * fb
    return lambda t: [A * math.sin(wa * t), A * wa * math.cos(wa * t),
                      -A * wa * wa * math.sin(wa * t), A * math.sin(wb * t),
                      A * wb * math.cos(wb * t), -A * wb * wb * math.sin(wb * t)]


def cases():
    c = Ball().c
    A, fa, fb = 0.05, 0.5, 0.65
    ic = {"u0": 0.02, "v0": -0.03, "u_dot0": -c * G * A / (2 * math.pi * fb),
          "v_dot0": c * G * A / (2 * math.pi * fa)}
    thrown = sines(0.05, 8.0, 1.0)
    return {
        "rolling": (sines(), ic, {}),
        "bouncing": (lambda t: [0.0] * 6, {}, {"gap0": 0.05}),
        "thrown": (lambda t: thrown(t)[:3] + [0.0, 0.0, 0.0], {"v0": 0.1}, {}),
    }


def run(make, f, n):
    w = [f(k * H) for k in range(n + 1)]
    p = make(dict(zip(NAMES, w[0])))
    t0 = time.perf_counter()
    p.setup(H)
    rows = []
    for k in range(n):
        p.set_inputs(w[k])
        p.do_step(k, 1)
        rows.append(p.get_outputs())
    wall = time.perf_counter() - t0
    p.terminate()
    return wall, rows, p


def run_ker(make, n, A=0.02, fx=0.5, fy=0.35, wn=60.0, zeta=0.7):
    ball, P = KER_BALL, KerParams()
    c = ball.c
    ic = {"u0": -0.03, "v0": 0.02, "u_dot0": c * G * A / (2 * math.pi * fx),
          "v_dot0": c * G * A / (2 * math.pi * fy)}
    p = make(ic)
    Jx, Jy = P.J_px + ball.J, P.J_py + ball.J
    ref = [(A * math.sin(2 * math.pi * fx * k * H), A * math.sin(2 * math.pi * fy * k * H))
           for k in range(n)]
    t0 = time.perf_counter()
    p.setup(H)
    o = {nm: i for i, nm in enumerate(p.outputs)}
    itx, ity, itxd, ityd = o["theta_x"], o["theta_y"], o["theta_x_dot"], o["theta_y_dot"]
    y, rows = p.get_outputs(), []
    for k in range(n):
        rx, ry = ref[k]
        p.set_inputs([Jx * (wn * wn * (rx - y[itx]) - 2 * zeta * wn * y[itxd]) / P.a1,
                      Jy * (wn * wn * (ry - y[ity]) - 2 * zeta * wn * y[ityd]) / P.b2])
        p.do_step(k, 1)
        y = p.get_outputs()
        rows.append(y)
    wall = time.perf_counter() - t0
    p.terminate()
    return wall, rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    n = int(round(args.seconds / H))
    out = {"seconds": args.seconds, "h": H, "cases": {}}
    for name, (f, ic, extra) in cases().items():
        res = {}
        for plant in ("exudyn", "exudyn-contact"):
            if plant == "exudyn":
                make = lambda w0: make_exudyn_plant(ic, initial_inputs=w0)  # noqa: E731
            else:
                make = lambda w0: make_exudyn_contact_plant({**ic, **extra},  # noqa: E731
                                                            initial_inputs=w0)
            best = None
            for _ in range(args.repeat):
                wall, rows, p = run(make, f, n)
                best = wall if best is None else min(best, wall)
            res[plant] = {"wall_s": best, "us_per_tick": 1e6 * best / n,
                          "rtf": args.seconds / best}
            if plant == "exudyn-contact":
                res[plant]["events"] = len(p.events)
                res[plant]["reinits"] = p.reinits
                res[plant]["final_phase"] = p.phase
            res[plant + "_rows"] = rows
        a, b = res.pop("exudyn_rows"), res.pop("exudyn-contact_rows")
        if name == "rolling":
            res["max_position_difference_m"] = max(
                max(abs(y[0] - z[0]), abs(y[1] - z[1])) for y, z in zip(a, b))
        res["cost_ratio"] = res["exudyn-contact"]["wall_s"] / res["exudyn"]["wall_s"]
        out["cases"][name] = res
        e, c = res["exudyn"], res["exudyn-contact"]
        print(f"{name:9s} exudyn {e['us_per_tick']:6.1f} us/tick (RTF {e['rtf']:5.1f})   "
              f"exudyn-contact {c['us_per_tick']:6.1f} us/tick (RTF {c['rtf']:5.1f}), "
              f"ratio {res['cost_ratio']:.2f}, {c['events']} events, {c['reinits']} solver "
              f"initialisations" + (f", max |position difference| "
                                    f"{res['max_position_difference_m']:.1e} m"
                                    if "max_position_difference_m" in res else ""))
    res = {}
    nk = min(n, 5000)          # the PD-driven ball leaves Table 1's plate after about 6.8 s
    for plant, make in (("exudyn-ker", make_exudyn_ker_plant),
                        ("exudyn-contact-ker", make_exudyn_contact_ker_plant)):
        best = None
        for _ in range(args.repeat):
            wall, rows = run_ker(make, nk)
            best = wall if best is None else min(best, wall)
        res[plant] = {"wall_s": best, "us_per_tick": 1e6 * best / nk, "rtf": nk * H / best}
        res[plant + "_rows"] = rows
    a, b = res.pop("exudyn-ker_rows"), res.pop("exudyn-contact-ker_rows")
    res["max_position_difference_m"] = max(max(abs(y[0] - z[0]), abs(y[1] - z[1]))
                                           for y, z in zip(a, b))
    res["cost_ratio"] = res["exudyn-contact-ker"]["wall_s"] / res["exudyn-ker"]["wall_s"]
    out["cases"]["ker-rolling"] = res
    e, c = res["exudyn-ker"], res["exudyn-contact-ker"]
    print(f"ker PD    exudyn-ker {e['us_per_tick']:6.1f} us/tick (RTF {e['rtf']:5.1f})   "
          f"exudyn-contact-ker {c['us_per_tick']:6.1f} us/tick (RTF {c['rtf']:5.1f}), ratio "
          f"{res['cost_ratio']:.2f}, max |position difference| "
          f"{res['max_position_difference_m']:.1e} m")
    os.makedirs("results/benchmarks", exist_ok=True)
    with open("results/benchmarks/contact.json", "w") as fh:
        json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
