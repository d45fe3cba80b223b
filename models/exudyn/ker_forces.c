/* The contact force of Ker's coupled plant with the radius terms for exudyn-ker's
 * outputs, from the ker-full FMU's own physics (models/fmu/ker_full/model.c, compiled
 * beside this file with the variables.h its model.json generates): one C form of the
 * equations, which models/contact.py's contact_forces_ker_full (the Python form, and the
 * fallback) matches term for term. The same as model_outputs, but F_u and F_v kept
 * apart. */

#include "model.h"

const int ker_full_nvars = N_VARS;

/* F = (F_n, F_u, F_v) at the state X (the FMU's state order) under the forces w, with
 * the parameters in p (value references of ker_full/model.json) */
void ker_full_forces(const double *p, const double *X, const double *w, double *F) {
    double dx[N_STATES];
    model_derivatives(p, X, w, dx);
    const double kin[6] = {X[6], X[7], dx[7], -X[2], -X[3], -dx[3]};
    contact_force(p[VR_ball_m], p[VR_g], 0.0, p[VR_ball_r], X[0], X[4], X[1], X[5], kin,
                  dx[1], dx[5], F);
}
