/* The plate actuator of the robot scenarios (the Python form is cosim/blocks/servo.py,
 * PlateServo): per axis a second-order servo stepped at the base step h,
 *   angle'' = wn^2 (clip(cmd, +-angle_max) - angle) - 2 zeta wn angle',
 * the acceleration held over each step, limited to +-accel_max and so that the rate
 * ends the step within +-rate_max; angle and rate integrated exactly for it. Term for
 * term the Python expressions, in their order (built with -ffp-contract=off). */

#include <math.h>

#include "model.h"

const char *model_check(const double *v) {
    if (!(v[VR_wn] > 0.0)) return "wn must be positive";
    if (!(v[VR_zeta] > 0.0)) return "zeta must be positive";
    if (!(v[VR_angle_max] > 0.0)) return "angle_max must be positive";
    if (!(v[VR_rate_max] > 0.0)) return "rate_max must be positive";
    if (!(v[VR_accel_max] > 0.0)) return "accel_max must be positive";
    if (!(v[VR_h] > 0.0) || !isfinite(v[VR_h])) return "h must be a positive step";
    return NULL;
}

void model_calculated(double *v) { (void)v; }

static double accel(const double *v, double angle, double rate, double cmd) {
    const double h = v[VR_h], wn = v[VR_wn], zeta = v[VR_zeta];
    const double amax = v[VR_angle_max], rmax = v[VR_rate_max], acc_max = v[VR_accel_max];
    const double target = fmin(amax, fmax(-amax, cmd));
    double acc = wn * wn * (target - angle) - 2.0 * zeta * wn * rate;
    if (acc_max < INFINITY) acc = fmin(acc_max, fmax(-acc_max, acc));
    return fmin((rmax - rate) / h, fmax((-rmax - rate) / h, acc));
}

/* the outputs at the sample instant: the state and the acceleration the step uses */
void model_outputs(double *v, const double *x, const double *w) {
    v[VR_alpha] = x[0];
    v[VR_alpha_dot] = x[1];
    v[VR_alpha_ddot] = accel(v, x[0], x[1], w[0]);
    v[VR_beta] = x[2];
    v[VR_beta_dot] = x[3];
    v[VR_beta_ddot] = accel(v, x[2], x[3], w[1]);
}

void model_step(const double *v, double *x, const double *w, double dt) {
    const double h = v[VR_h];
    long n = (long)floor(dt / h + 0.5);
    if (n < 1) n = 1;
    double a = x[0], ad = x[1], b = x[2], bd = x[3];
    for (long i = 0; i < n; i++) {
        const double add = accel(v, a, ad, w[0]);
        const double bdd = accel(v, b, bd, w[1]);
        const double a1 = a + ad * h + 0.5 * add * h * h, ad1 = ad + add * h;
        const double b1 = b + bd * h + 0.5 * bdd * h * h, bd1 = bd + bdd * h;
        a = a1; ad = ad1; b = b1; bd = bd1;
    }
    x[0] = a; x[1] = ad; x[2] = b; x[3] = bd;
}
