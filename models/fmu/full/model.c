/* Rentsch's full ball-on-plate model with spin, thesis eq 3.50/3.51 as rederived in
 * models/rentsch_full.py (its Python form; the terms are written in its order). In plate
 * axes, with Omega = (alpha' cos b, beta', alpha' sin b) (eq 3.25), rho = (u, v + d, r)
 * and c = m r^2 / (m r^2 + J):
 *   A = Omega' x rho + Omega x (Omega x rho) + 2 Omega x rho'_rel
 *   u'' = c (g_u - A_u) - (1 - c) r (Omega'_v + (Omega x omega)_v)
 *   v'' = c (g_v - A_v) + (1 - c) r (Omega'_u + (Omega x omega)_u)
 *   omega_w' = Omega_v omega_u - Omega_u omega_v                  (eq 3.35)
 * with omega_u = Omega_u - v'/r, omega_v = Omega_v + u'/r fixed by rolling (eq 3.40): the
 * state is the minimal (u, v, u', v', omega_w). */

#include <math.h>

#include "model.h"

const char *model_check(const double *v) {
    return ball_check(v);
}

void model_calculated(double *v) {
    ball_calculated(v);
}

/* the spin starts relative to the plate's own normal rate Omega_w = alpha' sin(beta) */
void model_initialize(double *v) {
    v[VR_omega_w] = v[VR_alpha_dot] * sin(v[VR_beta]) + v[VR_omega_w0];
}

void model_derivatives(const double *p, const double *x, const double *w, double *dx) {
    const double u = x[0], v = x[1], ud = x[2], vd = x[3], ow = x[4];
    const double a = w[0], ad = w[1], add = w[2], b = w[3], bd = w[4], bdd = w[5];
    const double r = p[VR_ball_r], g = p[VR_g], c = p[VR_c];
    const double sa = sin(a), ca = cos(a), sb = sin(b), cb = cos(b);
    const double Wu = ad * cb, Wv = bd, Ww = ad * sb;
    const double Wdu = add * cb - ad * bd * sb, Wdv = bdd, Wdw = add * sb + ad * bd * cb;
    const double py = v + p[VR_d];
    const double c1 = Wv * r - Ww * py;      /* Omega x rho */
    const double c2 = Ww * u - Wu * r;
    const double c3 = Wu * py - Wv * u;
    const double Au = (Wdv * r - Wdw * py) + (Wv * c3 - Ww * c2) - 2.0 * Ww * vd;
    const double Av = (Wdw * u - Wdu * r) + (Ww * c1 - Wu * c3) + 2.0 * Ww * ud;
    const double ou = Wu - vd / r;
    const double ov = Wv + ud / r;
    const double Wxo_u = Wv * ow - Ww * ov;
    const double Wxo_v = Ww * ou - Wu * ow;
    dx[0] = ud;
    dx[1] = vd;
    dx[2] = c * (g * ca * sb - Au) - (1.0 - c) * r * (Wdv + Wxo_v);
    dx[3] = c * (-g * sa - Av) + (1.0 - c) * r * (Wdu + Wxo_u);
    dx[4] = Wv * ou - Wu * ov;
}

/* omega_u, omega_v from rolling (eq 3.40); F_n, F_t: the reaction of Newton's law for the
 * ball centre (eq 3.31 solved for R) with this model's own u'', v'' -- the Python twin is
 * the model's output() (models/contact.py, contact_forces_given_accel). */
void model_outputs(double *p, const double *x, const double *w) {
    double dx[N_STATES], F[3];
    const double r = p[VR_ball_r];
    model_derivatives(p, x, w, dx);
    contact_force(p[VR_ball_m], p[VR_g], p[VR_d], r, x[0], x[1], x[2], x[3], w, dx[2], dx[3], F);
    p[VR_omega_u] = w[1] * cos(w[3]) - x[3] / r;
    p[VR_omega_v] = w[4] + x[2] / r;
    p[VR_F_n] = F[0];
    p[VR_F_t] = hypot(F[1], F[2]);
}
