"""Your own controller in a paper's experiment.

A PD law on the measured position and rate, written as a plain function, replaces
Rentsch's LQR in his §4.2 step experiment (10 ms sampling, through the plate servo, on
the multibody-free full model). Prints the figures of merit next to the LQR's.
"""

import cosim


def pd_controller(ball, period):
    """factory(ball, period) -> component: the gains place both axes at wn = 3 rad/s,
    zeta = 0.8 on the linear model u'' = c g beta, v'' = -c g alpha (Rentsch eq 3.71)."""
    cg = ball.c * 9.81
    kp, kd = 3.0 ** 2 / cg, 2 * 0.8 * 3.0 / cg

    def law(t, x):
        return {"alpha_cmd": kp * (x["v"] - x["v_ref"]) + kd * x["v_dot"],
                "beta_cmd": -kp * (x["u"] - x["u_ref"]) - kd * x["u_dot"]}

    return cosim.FunctionBlock("controller", law,
                               ["u", "u_dot", "v", "v_dot", "u_ref", "v_ref"],
                               ["alpha_cmd", "beta_cmd"])


if __name__ == "__main__":
    mine = cosim.run_scenario("lqr-step", plant="full", controller=pd_controller)
    lqr = cosim.run_scenario("lqr-step", plant="full")
    for label, r in (("PD (yours)", mine), ("LQR (Rentsch)", lqr)):
        m = r.metrics
        print(f"{label:<14} settling {m['settling_time_s']:.2f} s, "
              f"final error {m['final_error_m']:.2e} m, "
              f"largest angle {m['max_abs_angle_rad']:.3f} rad")
