/* Rentsch's reduced ball-on-plate model, thesis eq 3.69 (= eq 3.73), with c = m r^2 /
 * (m r^2 + J):
 *   u'' = c [u beta'^2 + g cos(alpha) sin(beta) + u alpha'^2 sin^2(beta)
 *            + (v + d) alpha'' sin(beta) + 2 v' alpha' sin(beta)]
 *   v'' = c [(v + d) alpha'^2 - g sin(alpha) - u alpha'' sin(beta)
 *            - 2 u alpha' beta' cos(beta) - 2 u' alpha' sin(beta)]
 * The Python form is models/rentsch_reduced.py; the terms are written in its order. */

#include <math.h>

#include "model.h"

const char *model_check(const double *v) {
    return ball_check(v);
}

void model_calculated(double *v) {
    ball_calculated(v);
}

void model_derivatives(const double *p, const double *x, const double *w, double *dx) {
    const double u = x[0], v = x[1], ud = x[2], vd = x[3];
    const double a = w[0], ad = w[1], add = w[2], b = w[3], bd = w[4];
    const double c = p[VR_c], g = p[VR_g], vd_ = v + p[VR_d];
    const double sa = sin(a), ca = cos(a), sb = sin(b), cb = cos(b);
    dx[0] = ud;
    dx[1] = vd;
    dx[2] = c * (u * bd * bd + g * ca * sb + u * ad * ad * sb * sb
                 + vd_ * add * sb + 2.0 * vd * ad * sb);
    dx[3] = c * (vd_ * ad * ad - g * sa - u * add * sb
                 - 2.0 * u * ad * bd * cb - 2.0 * ud * ad * sb);
}

/* F_n, F_t: the full model's contact force (Newton's law for the ball centre, Rentsch
 * eq 3.31, centre r above the plate) on this model's state and its own u'', v'' -- the
 * Python twin is the model's output() (models/contact.py, contact_forces_given_accel). */
void model_outputs(double *p, const double *x, const double *w) {
    double dx[N_STATES], F[3];
    model_derivatives(p, x, w, dx);
    contact_force(p[VR_ball_m], p[VR_g], p[VR_d], p[VR_ball_r], x[0], x[1], x[2], x[3], w,
                  dx[2], dx[3], F);
    p[VR_F_n] = F[0];
    p[VR_F_t] = hypot(F[1], F[2]);
}
