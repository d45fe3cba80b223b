/* Discrete state feedback per plate axis, Rentsch eq 4.9 (the Python form is
 * controllers/state_feedback.py, StateFeedback): the commands from the inputs of the
 * sample instant, held until the next. */

#include "model.h"

const char *model_check(const double *v) { (void)v; return NULL; }

void model_calculated(double *v) { (void)v; }

void model_outputs(double *v, const double *x, const double *w) {
    const double u = w[0], ud = w[1], vv = w[2], vd = w[3], ur = w[4], vr = w[5];
    (void)x;
    v[VR_alpha_cmd] = -(v[VR_K_v1] * vv + v[VR_K_v2] * vd) + v[VR_k0_v] * vr;
    v[VR_beta_cmd] = -(v[VR_K_u1] * u + v[VR_K_u2] * ud) + v[VR_k0_u] * ur;
}

void model_step(const double *v, double *x, const double *w, double dt) {
    (void)v; (void)x; (void)w; (void)dt;  /* no state: the outputs follow the inputs */
}
