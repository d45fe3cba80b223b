/* Reference circle (the Python form is cosim/studies/references.py, circle):
 * u_c + radius cos(2 pi t / period), v_c + radius sin(2 pi t / period). */

#include <math.h>

#include "model.h"

static const double PI = 3.141592653589793;  /* Python's math.pi */

const char *model_check(const double *v) {
    if (!(v[VR_period] > 0.0)) return "period must be positive";
    return NULL;
}

void model_calculated(double *v) { (void)v; }

void model_outputs(double *v, const double *x, const double *w) {
    const double om = 2.0 * PI / v[VR_period], t = v[VR_time];
    (void)x; (void)w;
    v[VR_u_ref] = v[VR_u_c] + v[VR_radius] * cos(om * t);
    v[VR_v_ref] = v[VR_v_c] + v[VR_radius] * sin(om * t);
}

void model_step(const double *v, double *x, const double *w, double dt) {
    (void)v; (void)x; (void)w; (void)dt;
}
