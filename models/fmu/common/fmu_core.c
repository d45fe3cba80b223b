/* The FMI-version-independent part of the wrapper; see fmu_core.h. */

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fmu_core.h"

/* ---- logging and the one error path -------------------------------------------- */

static const char *category_of(int status) {
    switch (status) {
    case S_WARNING: return "logStatusWarning";
    case S_DISCARD: return "logStatusDiscard";
    case S_ERROR: return "logStatusError";
    case S_FATAL: return "logStatusFatal";
    default: return "logEvents";
    }
}

static void vlog(Instance *c, int status, const char *category, const char *fmt,
                 va_list ap) {
    char buf[1024];
    if (!c || !c->log) return;
    /* discards, errors and fatal errors are always reported, the rest on request */
    if (status < S_DISCARD && !c->logging_on) return;
    vsnprintf(buf, sizeof buf, fmt, ap);
    c->log(c, status, category ? category : category_of(status), buf);
}

void core_log(Instance *c, int status, const char *category, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, status, category, fmt, ap);
    va_end(ap);
}

int core_fail(Instance *c, const char *fn, const char *fmt, ...) {
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    core_log(c, S_ERROR, "logStatusError", "%s: %s", fn, msg);
    if (c) c->mode = M_ERROR;
    return S_ERROR;
}

const char *core_mode_name(int mode) {
    switch (mode) {
    case M_INSTANTIATED: return "Instantiated";
    case M_INIT: return "InitializationMode";
    case M_EVENT: return "EventMode";
    case M_CONT: return "ContinuousTimeMode";
    case M_STEP: return "StepMode";
    case M_STEP_FAILED: return "StepFailed";
    case M_TERMINATED: return "Terminated";
    case M_ERROR: return "Error";
    case M_FATAL: return "Fatal";
    default: return "unknown";
    }
}

int core_allowed(Instance *c, const char *fn, int modes) {
    if (!c) return S_ERROR;
    if (!(c->mode & modes))
        return core_fail(c, fn, "not allowed in state %s", core_mode_name(c->mode));
    return S_OK;
}

/* ---- creation ---------------------------------------------------------------------- */

static void load_defaults(Instance *c) {
    for (int i = 0; i < N_VARS; i++) c->s.v[i] = VARS[i].start;
    c->s.time = c->start_time;
    c->s.off_plate = 0;
    c->s.inputs_at_end = 0;
    c->dirty = 1;
}

Instance *core_new(const char *name, int fmi_version, int is_cs, int logging_on,
                   CoreLogger log, void *env, void *callbacks, CoreAlloc alloc,
                   CoreFree dealloc) {
    Instance *c = (Instance *)alloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->name = (char *)alloc(strlen(name) + 1, 1);
    if (!c->name) {
        dealloc(c);
        return NULL;
    }
    strcpy(c->name, name);
    c->fmi_version = fmi_version;
    c->is_cs = is_cs;
    c->logging_on = logging_on;
    c->log = log;
    c->env = env;
    c->callbacks = callbacks;
    c->alloc = alloc;
    c->dealloc = dealloc;
    c->start_time = 0.0;
    c->mode = M_INSTANTIATED;
    load_defaults(c);
    return c;
}

void core_free(Instance *c) {
    if (!c) return;
    CoreFree dealloc = c->dealloc;
    dealloc(c->name);
    dealloc(c);
}

/* ---- derived values ---------------------------------------------------------------- */

static void init_states(Instance *c) {
    for (int i = 0; i < N_STATES; i++) c->s.v[STATE_VR[i]] = c->s.v[STATE_START_VR[i]];
#if MODEL_INITIALIZE
    model_initialize(c->s.v);
#endif
}

static void gather(const Instance *c, double *x, double *w) {
    for (int i = 0; i < N_STATES; i++) x[i] = c->s.v[STATE_VR[i]];
    for (int i = 0; i < N_INPUTS; i++) w[i] = c->s.v[INPUT_VR[i]];
}

/* calculated parameters, derivatives and event indicators at the current time */
static void refresh(Instance *c) {
    double x[N_STATES + 1], w[N_INPUTS + 1];
    if (c->mode == M_INIT || c->mode == M_INSTANTIATED) init_states(c);
    c->s.v[VR_time] = c->s.time;
    model_calculated(c->s.v);
    gather(c, x, w);
#if DISCRETE_MODEL
    /* a block's outputs: its state and the inputs as set (feedthrough) at this instant */
    model_outputs(c->s.v, x, w);
    c->dirty = 0;
}
#else
    double dx[N_STATES + 1];
    model_derivatives(c->s.v, x, w, dx);
    for (int i = 0; i < N_STATES; i++) c->s.v[DERIV_VR[i]] = dx[i];
    /* the contact force belongs to the plate's motion at this instant: after a CS step
     * that is the step's Taylor polynomial at its end, as the Python plant adapter's */
    model_outputs(c->s.v, x, c->s.inputs_at_end ? c->s.w_end : w);
    for (int i = 0; i < N_POSITIONS; i++)
        c->s.v[INDICATOR_VR[i]] = 1.0 - fabs(c->s.v[POSITION_VR[i]]) / c->s.v[HALF_VR[i]];
    c->dirty = 0;
}
#endif

#if HAS_PLATE
/* index of the position that is off the plate (|pos| > half (1 - margin), or NaN), or -1 */
static int off_plate_axis(const Instance *c, double margin) {
    for (int i = 0; i < N_POSITIONS; i++) {
        double pos = c->s.v[POSITION_VR[i]], half = c->s.v[HALF_VR[i]];
        if (!(fabs(pos) <= half * (1.0 - margin))) return i;
    }
    return -1;
}

static void report_off_plate(Instance *c, int axis) {
    unsigned p = POSITION_VR[axis], hv = HALF_VR[axis];
    core_log(c, S_DISCARD, "logStatusDiscard",
             "ball left the plate at t = %.6f s: %s = %.6f m (expected |%s| <= %s = %g m)",
             c->s.time, VARS[p].name, c->s.v[p], VARS[p].name, VARS[hv].name, c->s.v[hv]);
}
#else
static int off_plate_axis(const Instance *c, double margin) { (void)c; (void)margin; return -1; }
static void report_off_plate(Instance *c, int axis) { (void)c; (void)axis; }
#endif

/* ---- life cycle -------------------------------------------------------------------- */

int core_setup(Instance *c, double start_time) {
    if (!isfinite(start_time)) return core_fail(c, "setup", "start time is not finite");
    c->start_time = start_time;
    c->s.time = start_time;
    c->dirty = 1;
    return S_OK;
}

int core_enter_init(Instance *c) {
    c->mode = M_INIT;
    c->dirty = 1;
    return S_OK;
}

int core_check_parameters(Instance *c, const char *fn) {
    const char *msg = model_check(c->s.v);
    if (msg) return core_fail(c, fn, "%s", msg);
#ifdef VR_SUBSTEP
    double hmax = c->s.v[VR_SUBSTEP];
    if (!(hmax > 0.0) || !isfinite(hmax))
        return core_fail(c, fn, "%s = %g s is refused (expected a positive sub-step)",
                         VARS[VR_SUBSTEP].name, hmax);
#endif
#if HAS_PLATE
    for (int i = 0; i < N_POSITIONS; i++)
        if (!(c->s.v[HALF_VR[i]] > 0.0))
            return core_fail(c, fn, "%s = %g m is refused (expected a positive half-size)",
                             VARS[HALF_VR[i]].name, c->s.v[HALF_VR[i]]);
#endif
    return S_OK;
}

int core_exit_init(Instance *c) {
    int axis, st;
    init_states(c);
    if ((st = core_check_parameters(c, "exitInitializationMode")) != S_OK) return st;
    refresh(c);
#if HAS_PLATE
    axis = off_plate_axis(c, 0.0);
    if (axis >= 0) {
        unsigned p = POSITION_VR[axis];
        return core_fail(c, "exitInitializationMode",
                         "the ball starts off the plate: %s = %g m (expected |%s| <= %s = %g m)",
                         VARS[p].name, c->s.v[p], VARS[p].name, VARS[HALF_VR[axis]].name,
                         c->s.v[HALF_VR[axis]]);
    }
#else
    (void)axis;
#endif
    c->mode = c->is_cs ? M_STEP : M_EVENT;
    return S_OK;
}

int core_terminate(Instance *c) {
    c->mode = M_TERMINATED;
    return S_OK;
}

int core_reset(Instance *c) {
    c->start_time = 0.0;
    load_defaults(c);
    c->mode = M_INSTANTIATED;
    return S_OK;
}

/* ---- variables --------------------------------------------------------------------- */

static int settable_modes(const VarInfo *vi) {
    switch (vi->causality) {
    case C_PARAMETER:
        return vi->variability == V_TUNABLE ? (M_INSTANTIATED | M_INIT | M_EVENT | M_STEP)
                                            : (M_INSTANTIATED | M_INIT);
    case C_INPUT:
        return M_INSTANTIATED | M_INIT | M_EVENT | M_CONT | M_STEP;
    default:
        return 0;
    }
}

static const char *causality_name(Causality cz) {
    switch (cz) {
    case C_INDEPENDENT: return "independent";
    case C_PARAMETER: return "parameter";
    case C_CALCULATED_PARAMETER: return "calculatedParameter";
    case C_INPUT: return "input";
    case C_OUTPUT: return "output";
    default: return "local";
    }
}

static int check_vr(Instance *c, const char *fn, unsigned vr, VarType type) {
    if (vr >= N_VARS)
        return core_fail(c, fn, "unknown value reference %u (this FMU has 0..%d)", vr,
                         N_VARS - 1);
    if (VARS[vr].type != type)
        return core_fail(c, fn, "variable '%s' (value reference %u) is a %s, not a %s",
                         VARS[vr].name, vr, VARS[vr].type == T_REAL ? "Real" : "Boolean",
                         type == T_REAL ? "Real" : "Boolean");
    return S_OK;
}

int core_set(Instance *c, const char *fn, unsigned vr, VarType type, double value) {
    int st;
    if ((st = check_vr(c, fn, vr, type)) != S_OK) return st;
    const VarInfo *vi = &VARS[vr];
    int modes = settable_modes(vi);
    if (!(c->mode & modes)) {
        if (!modes)
            return core_fail(c, fn, "variable '%s' cannot be set (causality %s)", vi->name,
                             causality_name(vi->causality));
        return core_fail(c, fn, "variable '%s' (%s%s) cannot be set in state %s", vi->name,
                         vi->variability == V_TUNABLE ? "tunable " :
                         vi->variability == V_FIXED ? "fixed " : "",
                         causality_name(vi->causality), core_mode_name(c->mode));
    }
    if (type == T_REAL && !isfinite(value) && vi->causality == C_INPUT)
        return core_fail(c, fn, "input '%s' = %g is not finite", vi->name, value);
    c->s.v[vr] = type == T_BOOL ? (value != 0.0 ? 1.0 : 0.0) : value;
    c->dirty = 1;
    if (vi->causality == C_INPUT) c->s.inputs_at_end = 0;   /* the inputs of this instant */
    if (vi->causality == C_PARAMETER && (c->mode & (M_EVENT | M_STEP)))
        return core_check_parameters(c, fn);
    return S_OK;
}

int core_get(Instance *c, const char *fn, unsigned vr, VarType type, double *value) {
    int st;
    if ((st = check_vr(c, fn, vr, type)) != S_OK) return st;
    if (c->dirty || c->mode == M_INIT) refresh(c);
    *value = c->s.v[vr];
    return S_OK;
}

/* ---- co-simulation ----------------------------------------------------------------- */

/* inputs tau seconds after the step's start: angle triples (angle, rate, acceleration)
 * follow their Taylor polynomial, force inputs are held */
static void inputs_at(const double *w0, double tau, double *w) {
    for (int i = 0; i < N_INPUTS; i++) w[i] = w0[i];
#if KINEMATIC_INPUTS
    if (tau == 0.0) return;
    for (int i = 0; i + 2 < N_INPUTS; i += 3) {
        double a = w0[i], ad = w0[i + 1], add = w0[i + 2];
        w[i] = a + ad * tau + 0.5 * add * tau * tau;
        w[i + 1] = ad + add * tau;
    }
#else
    (void)tau;
#endif
}

int core_do_step(Instance *c, double t, double h) {
    const char *fn = "doStep";
    double x[N_STATES + 1], w0[N_INPUTS + 1];
    if (c->s.off_plate)
        return core_fail(c, fn, "the ball has left the plate at t = %.6f s; the simulation "
                         "has ended", c->s.time);
    if (!isfinite(t) || fabs(t - c->s.time) > 1e-9 * fmax(1.0, fabs(t)))
        return core_fail(c, fn, "currentCommunicationPoint = %.17g s is not the FMU's time "
                         "%.17g s", t, c->s.time);
    if (!(h > 0.0) || !isfinite(h))
        return core_fail(c, fn, "communicationStepSize = %g s (expected > 0)", h);
#if DISCRETE_MODEL
    model_calculated(c->s.v);
    gather(c, x, w0);
    model_step(c->s.v, x, w0, h);
#else
    double w[N_INPUTS + 1], xs[N_STATES + 1];
    double k1[N_STATES + 1], k2[N_STATES + 1], k3[N_STATES + 1], k4[N_STATES + 1];
    double hmax = c->s.v[VR_SUBSTEP];
    long n = (long)ceil(h / hmax - 1e-9);
    if (n < 1) n = 1;
    const double s = h / (double)n;
    model_calculated(c->s.v);
    gather(c, x, w0);
    for (long j = 0; j < n; j++) {
        const double t0 = (double)j * s;   /* from the integer sub-step count */
        inputs_at(w0, t0, w);
        model_derivatives(c->s.v, x, w, k1);
        inputs_at(w0, t0 + 0.5 * s, w);
        for (int i = 0; i < N_STATES; i++) xs[i] = x[i] + 0.5 * s * k1[i];
        model_derivatives(c->s.v, xs, w, k2);
        for (int i = 0; i < N_STATES; i++) xs[i] = x[i] + 0.5 * s * k2[i];
        model_derivatives(c->s.v, xs, w, k3);
        inputs_at(w0, t0 + s, w);
        for (int i = 0; i < N_STATES; i++) xs[i] = x[i] + s * k3[i];
        model_derivatives(c->s.v, xs, w, k4);
        for (int i = 0; i < N_STATES; i++)
            x[i] = x[i] + s / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
    /* the inputs stay those set at the step's start: the importer sets new ones */
    inputs_at(w0, h, c->s.w_end);
    c->s.inputs_at_end = 1;
#endif
    for (int i = 0; i < N_STATES; i++) c->s.v[STATE_VR[i]] = x[i];
    c->s.time = t + h;
    c->dirty = 1;
    for (int i = 0; i < N_STATES; i++)
        if (!isfinite(x[i]))
            return core_fail(c, fn, "state '%s' is not finite at t = %.6f s",
                             VARS[STATE_VR[i]].name, c->s.time);
    int axis = off_plate_axis(c, 0.0);
    if (axis >= 0) {
        c->s.off_plate = 1;
        report_off_plate(c, axis);
        return S_DISCARD;
    }
    return S_OK;
}

/* ---- model exchange ---------------------------------------------------------------- */

int core_set_time(Instance *c, double t) {
    c->s.time = t;
    c->dirty = 1;
    return S_OK;
}

static int check_n(Instance *c, const char *fn, size_t n, size_t expected, const char *what) {
    if (n != expected)
        return core_fail(c, fn, "%zu %s requested, this FMU has %zu", n, what, expected);
    return S_OK;
}

int core_set_states(Instance *c, const double *x, size_t n) {
    int st;
    if ((st = check_n(c, "setContinuousStates", n, N_STATES, "states")) != S_OK) return st;
    for (int i = 0; i < N_STATES; i++) c->s.v[STATE_VR[i]] = x[i];
    c->dirty = 1;
    return S_OK;
}

int core_get_states(Instance *c, double *x, size_t n) {
    int st;
    if ((st = check_n(c, "getContinuousStates", n, N_STATES, "states")) != S_OK) return st;
    if (c->dirty || c->mode == M_INIT) refresh(c);
    for (int i = 0; i < N_STATES; i++) x[i] = c->s.v[STATE_VR[i]];
    return S_OK;
}

int core_get_derivatives(Instance *c, double *dx, size_t n) {
    int st;
    if ((st = check_n(c, "getDerivatives", n, N_STATES, "derivatives")) != S_OK) return st;
    if (c->dirty || c->mode == M_INIT) refresh(c);
#if DISCRETE_MODEL  /* no Model Exchange interface is declared for a discrete block */
    (void)dx;
#else
    for (int i = 0; i < N_STATES; i++) dx[i] = c->s.v[DERIV_VR[i]];
#endif
    return S_OK;
}

int core_get_indicators(Instance *c, double *z, size_t n) {
    int st;
    if ((st = check_n(c, "getEventIndicators", n, N_POSITIONS, "event indicators"))
        != S_OK) return st;
    if (c->dirty || c->mode == M_INIT) refresh(c);
#if HAS_PLATE
    for (int i = 0; i < N_POSITIONS; i++) z[i] = c->s.v[INDICATOR_VR[i]];
#else
    (void)z;
#endif
    return S_OK;
}

int core_get_nominals(Instance *c, double *x, size_t n) {
    int st;
    if ((st = check_n(c, "getNominalsOfContinuousStates", n, N_STATES, "states")) != S_OK)
        return st;
    for (int i = 0; i < N_STATES; i++) x[i] = 1.0;
    return S_OK;
}

/* event iteration: the only event is the ball reaching the plate's edge, which ends
 * the simulation (a located crossing sits on the edge, hence the small margin) */
int core_event_update(Instance *c, int *terminate) {
    if (c->dirty) refresh(c);
    int axis = c->s.off_plate ? 0 : off_plate_axis(c, 1e-10);
    *terminate = 0;
    if (axis >= 0) {
        if (!c->s.off_plate) report_off_plate(c, axis);
        c->s.off_plate = 1;
        *terminate = 1;
    }
    return S_OK;
}

int core_completed_step(Instance *c, int *enter_event_mode) {
    if (c->dirty) refresh(c);
    *enter_event_mode = off_plate_axis(c, 0.0) >= 0;
    return S_OK;
}

/* ---- FMU states -------------------------------------------------------------------- */

#define STATE_MAGIC "BPFMUST1"

typedef struct {
    char magic[8];
    uint32_t n_vars;
    uint32_t size;
    char token[64];
    Snapshot s;
} Serialized;

int core_get_fmu_state(Instance *c, void **state) {
    if (!*state) {
        *state = c->alloc(1, sizeof(Snapshot));
        if (!*state) return core_fail(c, "getFMUState", "out of memory");
    }
    if (c->dirty) refresh(c);
    memcpy(*state, &c->s, sizeof(Snapshot));
    return S_OK;
}

int core_set_fmu_state(Instance *c, const void *state) {
    if (!state) return core_fail(c, "setFMUState", "the FMU state is NULL");
    memcpy(&c->s, state, sizeof(Snapshot));
    c->dirty = 1;
    return S_OK;
}

int core_free_fmu_state(Instance *c, void **state) {
    if (state && *state) {
        c->dealloc(*state);
        *state = NULL;
    }
    return S_OK;
}

size_t core_serialized_size(void) { return sizeof(Serialized); }

int core_serialize(Instance *c, const void *state, unsigned char *buf, size_t size) {
    Serialized out;
    if (!state) return core_fail(c, "serializeFMUState", "the FMU state is NULL");
    if (size < sizeof(Serialized))
        return core_fail(c, "serializeFMUState", "buffer of %zu bytes, %zu needed", size,
                         sizeof(Serialized));
    memset(&out, 0, sizeof out);
    memcpy(out.magic, STATE_MAGIC, 8);
    out.n_vars = N_VARS;
    out.size = (uint32_t)sizeof(Serialized);
    strncpy(out.token, INSTANTIATION_TOKEN, sizeof out.token - 1);
    memcpy(&out.s, state, sizeof(Snapshot));
    memcpy(buf, &out, sizeof out);
    return S_OK;
}

int core_deserialize(Instance *c, const unsigned char *buf, size_t size, void **state) {
    const char *fn = "deserializeFMUState";
    Serialized in;
    if (size != sizeof(Serialized))
        return core_fail(c, fn, "%zu bytes given, a state of this FMU has %zu", size,
                         sizeof(Serialized));
    memcpy(&in, buf, sizeof in);
    in.token[sizeof in.token - 1] = 0;
    if (memcmp(in.magic, STATE_MAGIC, 8) != 0 || in.n_vars != N_VARS ||
        strcmp(in.token, INSTANTIATION_TOKEN) != 0)
        return core_fail(c, fn, "the bytes are not a serialized state of this FMU (%s)",
                         INSTANTIATION_TOKEN);
    if (!*state) {
        *state = c->alloc(1, sizeof(Snapshot));
        if (!*state) return core_fail(c, fn, "out of memory");
    }
    memcpy(*state, &in.s, sizeof(Snapshot));
    return S_OK;
}
