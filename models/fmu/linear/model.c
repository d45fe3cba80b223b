/* Rentsch's linearised ball-on-plate models (the Python forms are in models/linear.py):
 *   r_term = true:  eq 3.53/3.54   u'' = c g beta - r beta'',  v'' = -c g alpha + r alpha''
 *   r_term = false: eq 3.71        u'' = c g beta,             v'' = -c g alpha
 * d only multiplies second-order terms and drops out of the linearisation. */

#include <math.h>

#include "model.h"

const char *model_check(const double *v) {
    return ball_check(v);
}

void model_calculated(double *v) {
    ball_calculated(v);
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
