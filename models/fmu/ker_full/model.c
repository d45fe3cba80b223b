/* Ker's force-driven plate with the ball as a rolling sphere r above it (the radius terms
 * of eq 5 kept; the physics of exudyn-ker). The Python form is models/ker_full.py,
 * KerFull; the terms are written in its order. The plate turns by theta_y about the
 * fixed x axis, then by -theta_x about the turned y axis (Rentsch's gimbal, alpha =
 * theta_y, beta = -theta_x, d = 0). Ball: Newton-Euler in plate axes (Rentsch eq 3.31,
 * 3.34, 3.40, spin eq 3.35); plate: Euler's equations about the pivot projected on its
 * two degrees of freedom, loaded by -R at the contact point and by the actuator forces.
 * The plate residual is affine in (alpha'', beta''), so the 2x2 system is built from
 * the residual at three values of them and solved directly. */

#include <math.h>

#include "model.h"

const char *model_check(const double *v) {
    const char *bad = ball_check(v);
    if (bad) return bad;
    if (!(v[VR_plate_J_px] > 0.0)) return "plate.J_px must be positive";
    if (!(v[VR_plate_J_py] > 0.0)) return "plate.J_py must be positive";
    if (!(v[VR_plate_J_pz] > 0.0)) return "plate.J_pz must be positive";
    return NULL;
}

void model_calculated(double *v) {
    v[VR_ball_J] = ball_calculated(v);
}

/* the spin starts relative to the plate's own normal rate alpha' sin(beta) */
void model_initialize(double *v) {
    v[VR_omega_w] = v[VR_theta_y_dot0] * sin(-v[VR_theta_x0]) + v[VR_omega_w0];
}

/* plate residuals (alpha, beta) in out[0..1], the ball's x'', y'' in out[2..3] and
 * omega_w' in out[4], for given plate accelerations alpha'' = add, beta'' = bdd */
static void residual(const double *p, const double *X, const double *F, double add,
                     double bdd, double *out) {
    const double x = X[0], xd = X[1], tx = X[2], txd = X[3];
    const double y = X[4], yd = X[5], ty = X[6], tyd = X[7], ow = X[8];
    const double F1 = F[0], F2 = F[1];
    const double m = p[VR_ball_m], r = p[VR_ball_r], c = p[VR_c], g = p[VR_g];
    const double a = ty, ad = tyd, b = -tx, bd = -txd;        /* Rentsch's gimbal angles */
    const double sa = sin(a), ca = cos(a), sb = sin(b), cb = cos(b);
    const double Wu = ad * cb, Wv = bd, Ww = ad * sb;                         /* eq 3.25 */
    const double Wdu = add * cb - ad * bd * sb, Wdv = bdd, Wdw = add * sb + ad * bd * cb;
    const double c1 = Wv * r - Ww * y;
    const double c2 = Ww * x - Wu * r;
    const double c3 = Wu * y - Wv * x;
    const double Au = (Wdv * r - Wdw * y) + (Wv * c3 - Ww * c2) - 2.0 * Ww * yd;
    const double Av = (Wdw * x - Wdu * r) + (Ww * c1 - Wu * c3) + 2.0 * Ww * xd;
    const double Aw = (Wdu * y - Wdv * x) + (Wu * c2 - Wv * c1) + 2.0 * (Wu * yd - Wv * xd);
    const double gu = g * ca * sb, gv = -g * sa, gw = -g * ca * cb;
    const double ou = Wu - yd / r, ov = Wv + xd / r;                          /* eq 3.40 */
    const double Wxo_u = Wv * ow - Ww * ov;
    const double Wxo_v = Ww * ou - Wu * ow;
    const double xdd = c * (gu - Au) - (1.0 - c) * r * (Wdv + Wxo_v);
    const double ydd = c * (gv - Av) + (1.0 - c) * r * (Wdu + Wxo_u);
    const double Ru = m * (xdd + Au - gu), Rv = m * (ydd + Av - gv), Rw = m * (Aw - gw);
    /* torque about the pivot: -R at (x, y, 0), F_i e_z at (a_i, b_i, 0); e_z in plate
     * axes is the third row of T */
    const double ez0 = -ca * sb, ez1 = sa, ez2 = ca * cb;
    const double fx = F1 * p[VR_actuator_a1] + F2 * p[VR_actuator_a2];
    const double fy = F1 * p[VR_actuator_b1] + F2 * p[VR_actuator_b2];
    const double Mu = -(y * Rw) + fy * ez2;
    const double Mv = x * Rw - fx * ez2;
    const double Mw = -(x * Rv - y * Ru) + fx * ez1 - fy * ez0;
    const double Ju = p[VR_plate_J_py], Jv = p[VR_plate_J_px], Jw = p[VR_plate_J_pz];
    const double Eu = Ju * Wdu + (Jw - Jv) * Wv * Ww - Mu;
    const double Ev = Jv * Wdv + (Ju - Jw) * Ww * Wu - Mv;
    const double Ew = Jw * Wdw + (Jv - Ju) * Wu * Wv - Mw;
    out[0] = Eu * cb + Ew * sb;       /* dOmega/dalpha' = (cos b, 0, sin b) */
    out[1] = Ev;                      /* dOmega/dbeta' = (0, 1, 0) */
    out[2] = xdd;
    out[3] = ydd;
    out[4] = Wv * ou - Wu * ov;
}

void model_derivatives(const double *p, const double *X, const double *w, double *dx) {
    double r0[5], r1[5], r2[5];
    residual(p, X, w, 0.0, 0.0, r0);
    residual(p, X, w, 1.0, 0.0, r1);
    residual(p, X, w, 0.0, 1.0, r2);
    const double m11 = r1[0] - r0[0], m21 = r1[1] - r0[1];
    const double m12 = r2[0] - r0[0], m22 = r2[1] - r0[1];
    const double det = m11 * m22 - m12 * m21;
    const double add = (-r0[0] * m22 + r0[1] * m12) / det;
    const double bdd = (-r0[1] * m11 + r0[0] * m21) / det;
    dx[0] = X[1];
    dx[1] = r0[2] + add * (r1[2] - r0[2]) + bdd * (r2[2] - r0[2]);
    dx[2] = X[3];
    dx[3] = -bdd;                     /* theta_x = -beta, theta_y = alpha */
    dx[4] = X[5];
    dx[5] = r0[3] + add * (r1[3] - r0[3]) + bdd * (r2[3] - r0[3]);
    dx[6] = X[7];
    dx[7] = add;
    dx[8] = r0[4];
}

/* F = (F_n, F_u, F_v): the force R of the plate on the ball (Newton's law for the
 * centre, r above the plate) with this model's own accelerations, plate angles as the
 * gimbal's -- the Python twin is models/contact.py, contact_forces_ker_full (and the
 * outputs of the multibody plant exudyn-ker, models/exudyn/rows.c). */
void ker_full_contact_force(const double *p, const double *X, const double *w, double *F) {
    double dx[N_STATES];
    model_derivatives(p, X, w, dx);
    const double kin[6] = {X[6], X[7], dx[7], -X[2], -X[3], -dx[3]};
    contact_force(p[VR_ball_m], p[VR_g], 0.0, p[VR_ball_r], X[0], X[4], X[1], X[5], kin,
                  dx[1], dx[5], F);
}

/* F_n, F_t of ker_full_contact_force */
void model_outputs(double *p, const double *X, const double *w) {
    double F[3];
    ker_full_contact_force(p, X, w, F);
    p[VR_F_n] = F[0];
    p[VR_F_t] = hypot(F[1], F[2]);
}
