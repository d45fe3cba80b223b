"""``python -m cosim design METHOD [options]``: print a controller design.

METHOD is one of rise-time, itae, bessel, lqr (Rentsch §4.2, continuous state feedback
of one plate axis), rentsch-4.4 (§4.4, discrete, estimator x(k+1|k) and integrator) and
rentsch-4.5 (§4.5, discrete, input delay, reduced estimator and PI state feedback).
Wire it into the main parser with ``add_parser(subparsers)``.
"""

from __future__ import annotations

import argparse
import math
import os

from cosim.core.artifacts import dumps

EPILOG = ("Units are SI: m, kg, s, rad, rad/s. Gains: K = (k1 [rad/m], k2 [rad s/m]) of "
          "u = -K x + k0 r; the v axis is driven by alpha with v'' = -c g alpha, the u "
          "axis by beta with u'' = +c g beta, so the gains of the two axes differ in "
          "sign. Exit status 0 on success, 2 for a refused parameter.")

CONTINUOUS = ("rise-time", "itae", "bessel", "lqr")
BALL_DEFAULTS = {"continuous": (0.01, 0.02, True),   # Rentsch §4.1: hollow, 10 g, 2 cm
                 "discrete": (0.1, 0.027, False)}    # Appendix D: billiard ball


def _common() -> argparse.ArgumentParser:
    c = argparse.ArgumentParser(add_help=False)
    c.add_argument("--json", action="store_true",
                   help="print the design as one JSON object (default: readable text)")
    c.add_argument("--axis", choices=("u", "v", "both"), default="v",
                   help="plate axis: v (driven by alpha, b = -c g, Rentsch's eq 4.8), u "
                        "(driven by beta, b = +c g) or both (JSON: an object with keys u "
                        "and v); default v")
    c.add_argument("--ball-m", type=float, metavar="KG",
                   help="ball mass in kg (default 0.01 for rise-time/itae/bessel/lqr, 0.1 "
                        "for rentsch-4.4/4.5); only c = m r^2/(m r^2 + J) enters the design")
    c.add_argument("--ball-r", type=float, metavar="M",
                   help="ball radius in m (default 0.02, resp. 0.027)")
    hs = c.add_mutually_exclusive_group()
    hs.add_argument("--hollow", dest="hollow", action="store_const", const=True,
                    help="thin spherical shell, J = 2/3 m r^2, c = 3/5 (default for "
                         "rise-time/itae/bessel/lqr)")
    hs.add_argument("--solid", dest="hollow", action="store_const", const=False,
                    help="solid ball, J = 2/5 m r^2, c = 5/7 (default for rentsch-4.4/4.5)")
    c.add_argument("--g", type=float, default=9.81, metavar="M_S2",
                   help="gravitational acceleration in m/s^2 (default 9.81)")
    c.add_argument("--gain-at-hz", type=float, action="append", metavar="F",
                   help="also report |r -> y| at F Hz (repeatable), e.g. 0.5 for "
                        "Rentsch's sinusoid test (0.88 with lqr --q 10)")
    c.add_argument("--plot", metavar="DIR",
                   help="write PNG Bode plots into DIR: the closed loop r -> y, and for "
                        "rentsch-4.4/4.5 also the sensitivity S and complementary "
                        "sensitivity T (Fig. 4.27)")
    return c


def _add_discrete(methods, common) -> None:
    """The discrete designs of Rentsch §4.4 and §4.5."""
    s = methods.add_parser("rentsch-4.4", parents=[common], epilog=EPILOG,
                           help="discrete state feedback, integrator, full estimator",
                           description="Discrete controller of Rentsch §4.4: ZOH plant "
                           "(eq 4.18), [K kI] by acker at z = e^{sT} of the poles from "
                           "omega_n, zeta and the integrator pole, prefilter k0 (eq 4.22), "
                           "estimator x(k+1|k) (eq 4.23). Its output is applied one sample "
                           "after the measurement.")
    s.add_argument("--T", type=float, default=0.25, metavar="S",
                   help="sample period in s (default 0.25, a 4 Hz camera)")
    s.add_argument("--wn", type=float, default=4.0, metavar="RAD_S",
                   help="s-plane natural frequency of the state feedback, rad/s (default 4)")
    s.add_argument("--zeta", type=float, default=0.8,
                   help="s-plane damping ratio of the state feedback (default 0.8)")
    s.add_argument("--integrator-pole", type=float, default=-0.2, metavar="RAD_S",
                   help="s-plane pole of the additional integrator, rad/s (default -0.2)")
    s.add_argument("--estimator-factor", type=float, default=1.5,
                   help="estimator natural frequency as a multiple of --wn (default 1.5, "
                        "i.e. 6 rad/s)")
    s.add_argument("--estimator-zeta", type=float, default=0.8,
                   help="damping ratio of the estimator poles (default 0.8)")

    s = methods.add_parser("rentsch-4.5", parents=[common], epilog=EPILOG,
                           help="discrete PI state feedback with input delay and reduced "
                                "estimator",
                           description="Discrete controller of Rentsch §4.5: plant with "
                           "input delay tau < T (eq 4.27/4.28), u = -K_d x_d - kI x_I - "
                           "kP (y - r) (eq 4.29), reduced estimator of the velocity "
                           "(eq 4.30-4.34). Its output is applied tau after the "
                           "measurement.")
    s.add_argument("--T", type=float, default=0.2, metavar="S",
                   help="sample period in s (default 0.2)")
    s.add_argument("--tau", type=float, default=0.07, metavar="S",
                   help="computational delay in s, 0 <= tau < T (default 0.07)")
    s.add_argument("--wn", type=float, default=4.0, metavar="RAD_S",
                   help="s-plane natural frequency of the state feedback, rad/s (default 4)")
    s.add_argument("--zeta", type=float, default=0.8,
                   help="s-plane damping ratio of the state feedback (default 0.8)")
    s.add_argument("--integrator-pole", type=float, default=-0.2, metavar="RAD_S",
                   help="s-plane pole of the additional integrator, rad/s (default -0.2)")
    s.add_argument("--delay-pole", type=float, default=0.0, metavar="Z",
                   help="z-plane pole of the delay state u(k-1) (default 0)")
    s.add_argument("--estimator-pole", type=float, default=-6.0, metavar="RAD_S",
                   help="s-plane pole of the reduced (velocity) estimator, rad/s "
                        "(default -6)")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``design`` command on an argparse subparsers object."""
    common = _common()
    p = subparsers.add_parser(
        "design", help="design a plate-axis controller (Rentsch §4.2-4.5) and print it",
        description="Design a controller for one plate axis with python-control and print "
        "its gains (K, k0, kI, kP, L where they apply), the closed-loop bandwidth "
        "(-3 dB point of r -> y) and the closed-loop poles. Run 'design METHOD --help' "
        "for the options of a method.", epilog=EPILOG)
    methods = p.add_subparsers(dest="method", required=True, metavar="METHOD")

    s = methods.add_parser("rise-time", parents=[common], epilog=EPILOG,
                           help="poles from a rise time and a damping ratio (eq C.13)",
                           description="Continuous state feedback (Rentsch §4.2): omega_n "
                           "from the rise time T (tangent through the inflection point "
                           "reaches the step height, Appendix C) and zeta, poles of "
                           "s^2 + 2 zeta omega_n s + omega_n^2, gains by acker, prefilter "
                           "k0 of eq 4.10.")
    s.add_argument("--T", type=float, default=0.5, metavar="S",
                   help="rise time in s (default 0.5)")
    s.add_argument("--zeta", type=float, default=0.7,
                   help="damping ratio, >= 0 (default 0.7)")
    s = methods.add_parser("itae", parents=[common], epilog=EPILOG,
                           help="ITAE prototype poles (-1 +- j) w0/sqrt 2",
                           description="Continuous state feedback (Rentsch §4.2) with the "
                           "second-order ITAE prototype poles (-1 +- j) w0 / sqrt(2).")
    s.add_argument("--w0", type=float, default=4.0, metavar="RAD_S",
                   help="cut-off frequency omega_0 in rad/s (default 4)")
    s = methods.add_parser("bessel", parents=[common], epilog=EPILOG,
                           help="Bessel prototype poles (-0.866 +- 0.5 j) w0",
                           description="Continuous state feedback (Rentsch §4.2) with the "
                           "second-order Bessel poles (-0.8660 +- 0.5000 j) w0.")
    s.add_argument("--w0", type=float, default=4.0, metavar="RAD_S",
                   help="cut-off frequency omega_0 in rad/s (default 4)")
    s = methods.add_parser("lqr", parents=[common], epilog=EPILOG,
                           help="LQR with Q = q C'C, R = r (eq 4.11)",
                           description="Continuous LQR state feedback (Rentsch §4.2): "
                           "minimises the integral of q y^2 + r u^2.")
    s.add_argument("--q", type=float, default=10.0, help="output weight q (default 10)")
    s.add_argument("--r", type=float, default=1.0, help="input weight r (default 1)")

    _add_discrete(methods, common)
    for sp in methods.choices.values():
        sp.set_defaults(func=run_design)
    p.set_defaults(func=run_design)
    return p


def _ball(args):
    from cosim.models import Ball
    from cosim.controllers.design import DesignError
    kind = "continuous" if args.method in CONTINUOUS else "discrete"
    m0, r0, h0 = BALL_DEFAULTS[kind]
    m = m0 if args.ball_m is None else args.ball_m
    r = r0 if args.ball_r is None else args.ball_r
    hollow = h0 if args.hollow is None else args.hollow
    try:
        return Ball(m=m, r=r, hollow=hollow)
    except ValueError as exc:
        raise DesignError(args.method, str(exc), variable="--ball-m/--ball-r",
                          expected="a positive mass and radius") from None


def design_axis(args, ball, axis: str):
    """(design object, continuous plant or None) for one axis."""
    from cosim.controllers import design as D
    from cosim.controllers import discrete as Dd
    g = args.g
    if not (g > 0 and math.isfinite(g)):
        raise D.DesignError(args.method, f"g={g!r}", variable="--g",
                            expected="a positive acceleration in m/s^2")
    meth = args.method
    if meth in CONTINUOUS:
        plant = D.plate_axis_plant(ball, axis, g)
        if meth == "rise-time":
            return D.rise_time_axis(ball, args.T, args.zeta, axis, g), plant
        if meth == "itae":
            return D.itae_axis(ball, args.w0, axis, g), plant
        if meth == "bessel":
            return D.bessel_axis(ball, args.w0, axis, g), plant
        return D.lqr_axis(ball, args.q, args.r, axis, g), plant
    if meth == "rentsch-4.4":
        return Dd.design_rentsch_44(ball, args.T, args.wn, args.zeta, args.integrator_pole,
                                    args.estimator_factor, args.estimator_zeta, axis, g), None
    if meth == "rentsch-4.5":
        return Dd.design_rentsch_45(ball, args.T, args.tau, args.wn, args.zeta,
                                    args.integrator_pole, args.delay_pole,
                                    args.estimator_pole, axis, g), None
    raise D.DesignError("design", f"unknown method {meth!r}", variable="METHOD",
                        expected=", ".join(CONTINUOUS + ("rentsch-4.4", "rentsch-4.5")))


def describe(args, ball, axis: str) -> dict:
    """The printed record of one axis."""
    from cosim.controllers.design import AxisDesign, closed_loop, gain_at
    d, plant = design_axis(args, ball, axis)
    if isinstance(d, AxisDesign):
        out = d.as_dict()
        out["closed_loop_poles"] = out.pop("poles")
        out["axis"] = axis
        out["c"] = ball.c
        cl = closed_loop(plant, d.K, d.k0)
    else:
        out = d.as_dict()
        cl = d.state_feedback_loop()
    if args.gain_at_hz:
        out["gain_at_hz"] = {f"{f:g}": gain_at(cl, 2.0 * math.pi * f) for f in args.gain_at_hz}
    if args.plot:
        from cosim.controllers.plots import write_bode_plots
        folder = os.path.join(args.plot, axis) if args.axis == "both" else args.plot
        out["plots"] = write_bode_plots(d, folder, plant)
    return out


def _text(rec: dict) -> str:
    lines = [f"{rec['method']} (axis {rec['axis']})"]
    for key in ("params", "K", "k0", "kI", "L", "K_d", "kP", "bandwidth_rad_s",
                "crossover_rad_s", "closed_loop_poles", "closed_loop_poles_z",
                "closed_loop_poles_s", "gain_at_hz", "output_applied", "plots"):
        if key in rec:
            lines.append(f"  {key}: {rec[key]}")
    return "\n".join(lines)


def run_design(args) -> int:
    ball = _ball(args)
    axes = ("u", "v") if args.axis == "both" else (args.axis,)
    recs = {ax: describe(args, ball, ax) for ax in axes}
    head = {"ball": {"m_kg": ball.m, "r_m": ball.r, "hollow": ball.hollow, "c": ball.c},
            "g": args.g}
    if args.json:
        if args.axis == "both":
            doc = {"method": args.method, **head, **recs}
        else:
            doc = {**recs[axes[0]], **head}
        print(dumps(doc))
    else:
        print(f"ball m={ball.m:g} kg r={ball.r:g} m {'hollow' if ball.hollow else 'solid'}"
              f" (c={ball.c:.4f}), g={args.g:g} m/s^2")
        for ax in axes:
            print(_text(recs[ax]))
    return 0

