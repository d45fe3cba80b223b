/*
 * The interface between the shared FMI wrapper (fmu_core.c, fmi2Functions.c,
 * fmi3Functions.c) and one model (<model>/model.c).
 *
 * Every variable of a model lives in one array of doubles indexed by its value
 * reference (Booleans as 0.0 / 1.0). The build script generates, from the model's
 * model.json, the header "variables.h" (VR_<name> constants and counts) and the file
 * "variables.c" (the tables declared below). A model then only fills four callbacks.
 */
#ifndef BALLPLATE_MODEL_H
#define BALLPLATE_MODEL_H

#include <math.h>
#include <stddef.h>

typedef enum { T_REAL, T_BOOL } VarType;

typedef enum {
    C_INDEPENDENT, C_PARAMETER, C_CALCULATED_PARAMETER, C_INPUT, C_OUTPUT, C_LOCAL
} Causality;

typedef enum { V_CONSTANT, V_FIXED, V_TUNABLE, V_DISCRETE, V_CONTINUOUS } Variability;

typedef struct {
    const char *name;
    VarType type;
    Causality causality;
    Variability variability;
    double start;            /* start value (0 where the variable has none) */
} VarInfo;

#include "variables.h"

/* generated tables (variables.c); one unused entry more, so that none is empty */
extern const VarInfo VARS[N_VARS];
extern const unsigned STATE_VR[N_STATES + 1];        /* states, in state order */
extern const unsigned STATE_START_VR[N_STATES + 1];  /* parameter holding the initial value */
extern const unsigned INPUT_VR[N_INPUTS + 1];        /* real inputs, in input order */
#if !DISCRETE_MODEL
extern const unsigned DERIV_VR[N_STATES + 1];        /* der(state) variables */
#endif
#if HAS_PLATE
/* N_POSITIONS of them: two on the plate, one on the beam */
extern const unsigned POSITION_VR[N_POSITIONS];  /* ball position on the plate */
extern const unsigned HALF_VR[N_POSITIONS];      /* plate half-sizes along them */
extern const unsigned INDICATOR_VR[N_POSITIONS]; /* event indicators 1 - |pos|/half */
#endif

/* ---- the model callbacks ------------------------------------------------------ */

/* NULL when the parameters in v are valid, else a message naming the parameter. */
const char *model_check(const double *v);

/* Set the calculated parameters in v from the parameters. */
void model_calculated(double *v);

#if MODEL_INITIALIZE
/* A state whose initial value is not one parameter's (model.json "initialize": the spin,
 * which starts relative to the plate's own rate): adjust the states in v, each already
 * set from its start parameter, from the parameters and the inputs at the start. */
void model_initialize(double *v);
#endif

#if DISCRETE_MODEL
/* A discrete block (Co-Simulation only): advance the states x over a communication step
 * of dt seconds with the inputs w held (the block's own sub-steps are its business). */
void model_step(const double *v, double *x, const double *w, double dt);
#else
/* dx = f(x, w) with the parameters in v, states x (state order) and inputs w
 * (input order, already extrapolated to the evaluation time by the wrapper). */
void model_derivatives(const double *v, const double *x, const double *w, double *dx);
#endif

/* The outputs that are not states (the contact force F_n, F_t) from the parameters in v,
 * the states x and the inputs w at the same instant (the wrapper passes, in
 * Co-Simulation, the step's inputs extrapolated to its end; in Model Exchange and at
 * initialisation the inputs as set). Writes them into v. */
void model_outputs(double *v, const double *x, const double *w);

#if HAS_PLATE
/* ---- the contact force, shared by every model (as models/contact.py) ---------- */

/* F = (F_n, F_u, F_v) = m (a_centre - g_p) in plate axes (N), Newton's law for the ball
 * centre (Rentsch eq 3.31 solved for the reaction), with the centre at
 * rho = (u, v + d, height) in plate axes, the plate motion w = (alpha, alpha', alpha'',
 * beta, beta', beta'') (Omega = (alpha' cos b, beta', alpha' sin b), eq 3.25) and the
 * model's own u'', v''. The C twin of contact_forces_given_accel in models/contact.py,
 * term for term in its order (the FMUs are built with -ffp-contract=off, so the two
 * agree to round-off). */
static inline void contact_force(double m, double g, double d, double height, double u,
                                 double v, double ud, double vd, const double *w,
                                 double udd, double vdd, double *F) {
    const double ad = w[1], add = w[2], b = w[3], bd = w[4], bdd = w[5];
    const double sb = sin(b), cb = cos(b);
    const double Wu = ad * cb, Wv = bd, Ww = ad * sb;
    const double Wdu = add * cb - ad * bd * sb, Wdv = bdd, Wdw = add * sb + ad * bd * cb;
    const double py = v + d, r = height;
    const double c1 = Wv * r - Ww * py;      /* Omega x rho */
    const double c2 = Ww * u - Wu * r;
    const double c3 = Wu * py - Wv * u;
    const double Au = (Wdv * r - Wdw * py) + (Wv * c3 - Ww * c2) - 2.0 * Ww * vd;
    const double Av = (Wdw * u - Wdu * r) + (Ww * c1 - Wu * c3) + 2.0 * Ww * ud;
    const double Aw = (Wdu * py - Wdv * u) + (Wu * c2 - Wv * c1) + 2.0 * (Wu * vd - Wv * ud);
    const double ca = cos(w[0]);
    const double gu = g * ca * sin(b), gv = -g * sin(w[0]), gw = -g * ca * cos(b);
    F[0] = m * (Aw - gw);
    F[1] = m * (udd + Au - gu);
    F[2] = m * (vdd + Av - gv);
}

/* ---- the ball, shared by every model (as models/ball.py) ---------------------- */

/* NULL when ball.m and ball.r are valid, else the message. */
static inline const char *ball_check(const double *v) {
    if (!(v[VR_ball_m] > 0.0)) return "ball.m must be positive";
    if (!(v[VR_ball_r] > 0.0)) return "ball.r must be positive";
    return NULL;
}

/* J = k m r^2 with k = 2/3 (thin shell) or 2/5 (solid); sets c = m r^2 / (m r^2 + J)
 * and returns J. */
static inline double ball_calculated(double *v) {
    const double mr2 = v[VR_ball_m] * v[VR_ball_r] * v[VR_ball_r];
    const double J = (v[VR_ball_hollow] != 0.0 ? 2.0 / 3.0 : 2.0 / 5.0) * mr2;
    v[VR_c] = mr2 / (mr2 + J);
    return J;
}
#endif /* HAS_PLATE */

#endif
