/* Reference step (the Python form is cosim/studies/references.py, step): u_to from
 * t >= t0 on, else u_from; v alike. The FMU knows its time as a sum of communication
 * steps, so a time within 1e-9 s of t0 counts as t0 (the master's ticks are exact). */

#include <math.h>

#include "model.h"

const char *model_check(const double *v) { (void)v; return NULL; }

void model_calculated(double *v) { (void)v; }

void model_outputs(double *v, const double *x, const double *w) {
    const double t = v[VR_time], t0 = v[VR_t0];
    const int after = t >= t0 - 1e-9 * fmax(1.0, fabs(t0));
    (void)x; (void)w;
    v[VR_u_ref] = after ? v[VR_u_to] : v[VR_u_from];
    v[VR_v_ref] = after ? v[VR_v_to] : v[VR_v_from];
}

void model_step(const double *v, double *x, const double *w, double dt) {
    (void)v; (void)x; (void)w; (void)dt;
}
