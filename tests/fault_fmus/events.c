/* A small FMI 2.0 Model Exchange FMU with the events the Reference-FMUs do not show.
 *
 * Variables: Real 0 x (output, state, dx/dt = 1, x(0) = 0), Real 1 der(x),
 *            Integer 0 count (output: events handled).
 * One event indicator, z = x - T_z. What the FMU does is read at instantiation from
 * resources/mode.txt, "NAME T":
 *   time T      a time event at T (nextEventTime), which counts
 *   state T     a state event where x crosses T, which counts and leaves x alone
 *   chatter T   a state event where x crosses T, whose handling sets x back by 1e-14,
 *               before the crossing: the next crossing follows 1e-14 s later, forever
 *   end_init    asks to end the simulation in its first event iteration (initialisation)
 * Without the file it has neither events nor an indicator crossing (T_z = 1e300).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

typedef struct {
    fmi2CallbackFunctions cb;
    char mode[32];
    double T, time, x;
    int count, initialised, time_event_done;
} Ev;

static void read_mode(Ev *e, fmi2String resources) {
    char path[4096];
    const char *dir = resources ? resources : "";
    if (strncmp(dir, "file://", 7) == 0) dir += 7;
    snprintf(path, sizeof path, "%s/mode.txt", dir);
    FILE *f = fopen(path, "r");
    e->mode[0] = 0;
    e->T = 1e300;
    if (f) {
        if (fscanf(f, "%31s %lf", e->mode, &e->T) < 1) e->mode[0] = 0;
        fclose(f);
    }
}

static int is(Ev *e, const char *m) { return strcmp(e->mode, m) == 0; }

static double indicator_level(Ev *e) {
    return (is(e, "state") || is(e, "chatter")) ? e->T : 1e300;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    Ev *e = calloc(1, sizeof(Ev));
    if (!e) return NULL;
    e->cb = *cb;
    read_mode(e, resources);
    return e;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol,
                               fmi2Real t0, fmi2Boolean stopDef, fmi2Real stop) {
    ((Ev *)c)->time = t0;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Ev *e = c;
    for (size_t i = 0; i < n; i++) v[i] = vr[i] == 0 ? e->x : 1.0;
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) v[i] = ((Ev *)c)->count;
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) { return fmi2Error; }

fmi2Status fmi2EnterEventMode(fmi2Component c) { return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Ev *e = c;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    if (!e->initialised) {  /* the first event iteration: initialisation */
        e->initialised = 1;
        if (is(e, "end_init")) info->terminateSimulation = fmi2True;
    } else if (is(e, "time") && !e->time_event_done && e->time >= e->T) {
        e->time_event_done = 1;
        e->count++;
    } else if (is(e, "state") && e->x >= e->T) {
        e->count++;
    } else if (is(e, "chatter") && e->x >= e->T) {
        e->count++;
        e->x = e->T - 1e-14;  /* back before the crossing */
        info->valuesOfContinuousStatesChanged = fmi2True;
    }
    if (is(e, "time") && !e->time_event_done) {
        info->nextEventTimeDefined = fmi2True;
        info->nextEventTime = e->T;
    }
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
    ((Ev *)c)->time = t;
    return fmi2OK;
}
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    if (n) ((Ev *)c)->x = x[0];
    return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    if (n) dx[0] = 1.0;
    return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    Ev *e = c;
    if (n) z[0] = e->x - indicator_level(e);
    return fmi2OK;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    if (n) x[0] = ((Ev *)c)->x;
    return fmi2OK;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    if (n) x[0] = 1.0;
    return fmi2OK;
}
