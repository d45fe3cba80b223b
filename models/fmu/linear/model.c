/* Rentsch's linearised ball-on-plate models (the Python forms are in models/linear.py):
 *   r_term = true:  eq 3.53/3.54   u'' = c g beta - r beta'',  v'' = -c g alpha + r alpha''
 *   r_term = false: eq 3.71        u'' = c g beta,             v'' = -c g alpha
 * d only multiplies second-order terms and drops out of the linearisation. */

#include "model.h"

const char *model_check(const double *v) {
    if (!(v[VR_ball_m] > 0.0)) return "ball.m must be positive";
    if (!(v[VR_ball_r] > 0.0)) return "ball.r must be positive";
    return NULL;
}

void model_calculated(double *v) {
    /* as models/ball.py: J = k m r^2 with k = 2/3 (shell) or 2/5 (solid) */
    const double r2 = v[VR_ball_r] * v[VR_ball_r], mr2 = v[VR_ball_m] * r2;
    const double J = (v[VR_ball_hollow] != 0.0 ? 2.0 / 3.0 : 2.0 / 5.0) * v[VR_ball_m] * r2;
    v[VR_c] = mr2 / (mr2 + J);
}

void model_derivatives(const double *p, const double *x, const double *w, double *dx) {
    const double cg = p[VR_c] * p[VR_g];
    const double rr = (p[VR_r_term] != 0.0 ? 1.0 : 0.0) * p[VR_ball_r];
    const double a = w[0], add = w[2], b = w[3], bdd = w[5];
    dx[0] = x[2];
    dx[1] = x[3];
    dx[2] = cg * b - rr * bdd;
    dx[3] = -cg * a + rr * add;
}
