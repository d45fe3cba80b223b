/* Rentsch's ball and beam, thesis §3.1 (the Python forms are models/beam.py; the terms
 * are written in their order), with c = m r^2 / (m r^2 + J):
 *   linear = false: eq 3.12  u'' = c ((u + d) alpha'^2 - g sin alpha) + r alpha''
 *   linear = true:  eq 3.13  u'' = -c g alpha + r alpha''
 * d, the rotation centre's distance from the origin along the beam, as in eq 3.70. */

#include <math.h>

#include "model.h"

const char *model_check(const double *v) {
    return ball_check(v);
}

void model_calculated(double *v) {
    ball_calculated(v);
}

void model_derivatives(const double *p, const double *x, const double *w, double *dx) {
    const double u = x[0], ud = x[1];
    const double a = w[0], ad = w[1], add = w[2];
    const double c = p[VR_c], g = p[VR_g], r = p[VR_ball_r];
    dx[0] = ud;
    if (p[VR_linear] != 0.0)
        dx[1] = -c * g * a + r * add;
    else
        dx[1] = c * ((u + p[VR_d]) * ad * ad - g * sin(a)) + r * add;
}

/* F_n, F_t: the full model's contact force on the beam as the plate's v axis with
 * beta = 0 (Rentsch eq 3.52: the plate's u, u', u'' are 0) and this model's own u'' --
 * the Python twin is the model's output() (models/contact.py, contact_forces_given_accel). */
void model_outputs(double *p, const double *x, const double *w) {
    double dx[N_STATES], F[3];
    const double plate[6] = {w[0], w[1], w[2], 0.0, 0.0, 0.0};
    model_derivatives(p, x, w, dx);
    contact_force(p[VR_ball_m], p[VR_g], p[VR_d], p[VR_ball_r], 0.0, x[0], 0.0, x[1], plate,
                  0.0, dx[1], F);
    p[VR_F_n] = F[0];
    p[VR_F_t] = hypot(F[1], F[2]);
}
