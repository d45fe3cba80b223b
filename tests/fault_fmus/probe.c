/* A small FMI 2.0 FMU (Co-Simulation and Model Exchange) that misbehaves on request.
 *
 * Variables (value references per type, as FMI 2.0 numbers them):
 *   Real    0 x (input), 1 y (output, state: dy/dt = k x), 2 k (parameter), 3 z = 2 x
 *           (output), 4 der(y)
 *   Integer 0 n (input), 1 count = steps taken + n (output)
 *   Boolean 0 on (input), 1 flag = on (output)
 * The misbehaviour is read at instantiation from resources/fault.txt, "NAME T": from
 * time T on (the step that starts at or after T) the FMU does NAME. Without the file it
 * behaves. The test suite writes the model description and the file for each case.
 */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"

typedef struct {
    fmi2CallbackFunctions cb;
    fmi2String name;
    char fault[32];
    double t_fault;
    double time, x, y, k, z;
    int n, count, on, flag;
    int terminated;
} Probe;

static void say(Probe *p, fmi2Status s, const char *cat, const char *msg) {
    if (p->cb.logger) p->cb.logger(p->cb.componentEnvironment, p->name, s, cat, msg);
}

static int is(Probe *p, const char *what) {
    return strcmp(p->fault, what) == 0 && p->time >= p->t_fault - 1e-12;
}

static void read_fault(Probe *p, fmi2String resources) {
    char path[4096];
    const char *dir = resources ? resources : "";
    if (strncmp(dir, "file://", 7) == 0) dir += 7;
    snprintf(path, sizeof path, "%s/fault.txt", dir);
    FILE *f = fopen(path, "r");
    p->fault[0] = 0;
    p->t_fault = 0.0;
    if (f) {
        if (fscanf(f, "%31s %lf", p->fault, &p->t_fault) < 1) p->fault[0] = 0;
        fclose(f);
    }
}

static void outputs(Probe *p) {
    p->z = 2.0 * p->x;
    p->flag = p->on;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Probe tmp;
    memset(&tmp, 0, sizeof tmp);
    tmp.cb = *cb;
    tmp.name = name;
    read_fault(&tmp, resources);
    if (strcmp(tmp.fault, "null_instantiate") == 0) {
        say(&tmp, fmi2Error, "logStatusError", "no licence for this host");
        return NULL;
    }
    if (strcmp(tmp.fault, "segv_instantiate") == 0) {
        volatile int *bad = NULL;
        *bad = 1;
    }
    Probe *p = (Probe *)calloc(1, sizeof(Probe));
    *p = tmp;
    p->k = 1.0;
    return p;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stopDef, fmi2Real stop) {
    ((Probe *)c)->time = start;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { outputs((Probe *)c); return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Probe *p = (Probe *)c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case 0: v[i] = p->x; break;
        case 1: v[i] = p->y; break;
        case 2: v[i] = p->k; break;
        case 3: v[i] = p->z; break;
        case 4: v[i] = p->k * p->x; break; /* der(y) */
        default: return fmi2Error;
        }
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Probe *p = (Probe *)c;
    for (size_t i = 0; i < n; i++) v[i] = vr[i] == 0 ? p->n : p->count + p->n;
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Probe *p = (Probe *)c;
    for (size_t i = 0; i < n; i++) v[i] = vr[i] == 0 ? p->on : p->flag;
    return fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    return fmi2Error;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Probe *p = (Probe *)c;
    if (is(p, "error_set")) {
        say(p, fmi2Error, "logStatusError", "input refused");
        return fmi2Error;
    }
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) p->x = v[i];
        else if (vr[i] == 2) p->k = v[i];
        else return fmi2Error;
    }
    outputs(p);
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Probe *p = (Probe *)c;
    for (size_t i = 0; i < n; i++) if (vr[i] == 0) p->n = v[i]; else return fmi2Error;
    return fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    Probe *p = (Probe *)c;
    for (size_t i = 0; i < n; i++) if (vr[i] == 0) p->on = v[i] != 0; else return fmi2Error;
    outputs(p);
    return fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    return fmi2Error;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real du[], fmi2Real dz[]) { return fmi2Error; }

/* Co-Simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) { return fmi2Error; }

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Probe *p = (Probe *)c;
    p->time = t;
    if (is(p, "segv_step")) { volatile int *bad = NULL; *bad = 1; }
    if (is(p, "abort_step")) abort();
    if (is(p, "exit_step")) exit(3);
    if (is(p, "hang_step")) for (;;) pause();  /* blocks without using the processor */
    if (is(p, "discard_step")) {
        say(p, fmi2Discard, "logStatusDiscard", "step size too large for the inner solver");
        return fmi2Discard;
    }
    if (is(p, "terminate_step")) {
        say(p, fmi2Discard, "logStatusDiscard", "the tank ran empty");
        p->terminated = 1;
        return fmi2Discard;
    }
    if (is(p, "error_step")) {
        say(p, fmi2Error, "logStatusError", "matrix is singular");
        return fmi2Error;
    }
    p->y += p->k * p->x * h;
    if (is(p, "overflow")) p->y = p->y * 1e300 * 1e300;
    p->count += 1;
    p->time = t + h;
    outputs(p);
    if (is(p, "warn_step")) {
        say(p, fmi2Warning, "logStatusWarning", "input x is outside the validated range");
        return fmi2Warning;
    }
    return fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Discard; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    *v = ((Probe *)c)->time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s != fmi2Terminated) return fmi2Discard;
    *v = ((Probe *)c)->terminated;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Discard; }

/* Model Exchange: the one state y, dy/dt = k x; no events */
fmi2Status fmi2EnterEventMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e) {
    memset(e, 0, sizeof *e);
    return fmi2OK;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior,
                                       fmi2Boolean *enter, fmi2Boolean *terminate) {
    *enter = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    Probe *p = (Probe *)c;
    p->time = t;
    if (is(p, "segv_step")) { volatile int *bad = NULL; *bad = 1; }
    return fmi2OK;
}
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    ((Probe *)c)->y = x[0];
    return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    Probe *p = (Probe *)c;
    dx[0] = p->k * p->x;
    return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) { return fmi2OK; }
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    x[0] = ((Probe *)c)->y;
    return fmi2OK;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    x[0] = 1.0;
    return fmi2OK;
}
