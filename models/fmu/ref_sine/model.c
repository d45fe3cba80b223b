/* Reference sine (the Python form is cosim/studies/references.py, sine):
 * offset + amplitude sin(2 pi freq_hz t) on u (axis_u) or v, 0 on the other. */

#include <math.h>

#include "model.h"

static const double PI = 3.141592653589793;  /* Python's math.pi */

const char *model_check(const double *v) { (void)v; return NULL; }

void model_calculated(double *v) { (void)v; }

void model_outputs(double *v, const double *x, const double *w) {
    const double om = 2.0 * PI * v[VR_freq_hz];
    const double f = v[VR_offset] + v[VR_amplitude] * sin(om * v[VR_time]);
    (void)x; (void)w;
    v[VR_u_ref] = v[VR_axis_u] != 0.0 ? f : 0.0;
    v[VR_v_ref] = v[VR_axis_u] != 0.0 ? 0.0 : f;
}

void model_step(const double *v, double *x, const double *w, double dt) {
    (void)v; (void)x; (void)w; (void)dt;
}
