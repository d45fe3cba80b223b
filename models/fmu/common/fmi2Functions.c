/* FMI 2.0 (Co-Simulation and Model Exchange) on top of fmu_core.c.
 * Each function names the states it is allowed in; the core refuses the rest. */

#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_core.h"

#define INST ((Instance *)c)

#define GETTER_MODES (M_INIT | M_EVENT | M_CONT | M_STEP | M_STEP_FAILED | M_TERMINATED | M_ERROR)
#define SETTER_MODES (M_INSTANTIATED | M_INIT | M_EVENT | M_CONT | M_STEP)
#define STATE_MODES (M_INSTANTIATED | M_INIT | M_EVENT | M_CONT | M_STEP | M_STEP_FAILED | \
                     M_TERMINATED | M_ERROR)

#define BEGIN(fn, modes)                                              \
    if (!c) return fmi2Error;                                         \
    { int st_ = core_allowed(INST, fn, modes); if (st_) return (fmi2Status)st_; }

#define BEGIN_ME(fn, modes)                                           \
    BEGIN(fn, modes)                                                  \
    if (INST->is_cs) return (fmi2Status)core_fail(INST, fn, "a Model Exchange function, " \
                                                  "but the instance is Co-Simulation");

#define BEGIN_CS(fn, modes)                                           \
    BEGIN(fn, modes)                                                  \
    if (!INST->is_cs) return (fmi2Status)core_fail(INST, fn, "a Co-Simulation function, " \
                                                   "but the instance is Model Exchange");

/* FMI 2's logger takes a printf format: pass the message with '%' doubled */
static void logger2(Instance *inst, int status, const char *category, const char *message) {
    const fmi2CallbackFunctions *cb = (const fmi2CallbackFunctions *)inst->callbacks;
    char buf[2100];
    size_t j = 0;
    if (!cb || !cb->logger) return;
    for (size_t i = 0; message[i] && j + 2 < sizeof buf; i++) {
        if (message[i] == '%') buf[j++] = '%';
        buf[j++] = message[i];
    }
    buf[j] = 0;
    cb->logger(cb->componentEnvironment, inst->name, (fmi2Status)status, category, buf);
}

static void *calloc_(size_t n, size_t size) { return calloc(n, size); }
static void free_(void *p) { free(p); }

/* ---- inquiry, logging, creation ------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    static const char *known[] = {"logEvents", "logStatusWarning", "logStatusDiscard",
                                  "logStatusError", "logStatusFatal", "logAll"};
    BEGIN("fmi2SetDebugLogging", M_ANY & ~M_FATAL)
    for (size_t i = 0; i < nCategories; i++) {
        int ok = 0;
        for (size_t k = 0; k < sizeof known / sizeof known[0]; k++)
            if (categories[i] && strcmp(categories[i], known[k]) == 0) ok = 1;
        if (!ok)
            return (fmi2Status)core_fail(INST, "fmi2SetDebugLogging",
                                         "unknown log category '%s' (expected one of: "
                                         "logEvents, logStatusWarning, logStatusDiscard, "
                                         "logStatusError, logStatusFatal, logAll)",
                                         categories[i] ? categories[i] : "(null)");
    }
    INST->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                              fmi2String fmuGUID, fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    CoreAlloc alloc = functions->allocateMemory ? functions->allocateMemory : calloc_;
    CoreFree dealloc = functions->freeMemory ? functions->freeMemory : free_;
    const char *name = instanceName ? instanceName : "";
    if (!instanceName || !*instanceName) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: wrong GUID %s (expected %s)",
                          fmuGUID ? fmuGUID : "(null)", INSTANTIATION_TOKEN);
        return NULL;
    }
    if (fmuType != fmi2CoSimulation && fmuType != fmi2ModelExchange) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: unknown fmuType %d", (int)fmuType);
        return NULL;
    }
    Instance *inst = core_new(name, 2, fmuType == fmi2CoSimulation, loggingOn ? 1 : 0,
                              logger2, functions->componentEnvironment, (void *)functions,
                              alloc, dealloc);
    if (!inst)
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "fmi2Instantiate: out of memory");
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c) core_free(INST);
}

/* ---- initialisation, termination ----------------------------------------------------- */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    BEGIN("fmi2SetupExperiment", M_INSTANTIATED)
    return (fmi2Status)core_setup(INST, startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    BEGIN("fmi2EnterInitializationMode", M_INSTANTIATED)
    return (fmi2Status)core_enter_init(INST);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    BEGIN("fmi2ExitInitializationMode", M_INIT)
    return (fmi2Status)core_exit_init(INST);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    BEGIN("fmi2Terminate", M_EVENT | M_CONT | M_STEP | M_STEP_FAILED | M_ERROR)
    return (fmi2Status)core_terminate(INST);
}

fmi2Status fmi2Reset(fmi2Component c) {
    BEGIN("fmi2Reset", M_ANY & ~M_FATAL)
    return (fmi2Status)core_reset(INST);
}

/* ---- variables ----------------------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    BEGIN("fmi2GetReal", GETTER_MODES)
    for (size_t i = 0; i < nvr; i++) {
        int st = core_get(INST, "fmi2GetReal", vr[i], T_REAL, &value[i]);
        if (st) return (fmi2Status)st;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    BEGIN("fmi2GetBoolean", GETTER_MODES)
    for (size_t i = 0; i < nvr; i++) {
        double d;
        int st = core_get(INST, "fmi2GetBoolean", vr[i], T_BOOL, &d);
        if (st) return (fmi2Status)st;
        value[i] = d != 0.0 ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    (void)value;
    BEGIN("fmi2GetInteger", GETTER_MODES)
    if (nvr) return (fmi2Status)core_fail(INST, "fmi2GetInteger", "unknown value reference "
                                          "%u: this FMU has no Integer variables", vr[0]);
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)value;
    BEGIN("fmi2GetString", GETTER_MODES)
    if (nvr) return (fmi2Status)core_fail(INST, "fmi2GetString", "unknown value reference "
                                          "%u: this FMU has no String variables", vr[0]);
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    BEGIN("fmi2SetReal", SETTER_MODES)
    for (size_t i = 0; i < nvr; i++) {
        int st = core_set(INST, "fmi2SetReal", vr[i], T_REAL, value[i]);
        if (st) return (fmi2Status)st;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    BEGIN("fmi2SetBoolean", SETTER_MODES)
    for (size_t i = 0; i < nvr; i++) {
        int st = core_set(INST, "fmi2SetBoolean", vr[i], T_BOOL, value[i] ? 1.0 : 0.0);
        if (st) return (fmi2Status)st;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    (void)value;
    BEGIN("fmi2SetInteger", SETTER_MODES)
    if (nvr) return (fmi2Status)core_fail(INST, "fmi2SetInteger", "unknown value reference "
                                          "%u: this FMU has no Integer variables", vr[0]);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)value;
    BEGIN("fmi2SetString", SETTER_MODES)
    if (nvr) return (fmi2Status)core_fail(INST, "fmi2SetString", "unknown value reference "
                                          "%u: this FMU has no String variables", vr[0]);
    return fmi2OK;
}

/* ---- FMU states ---------------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    BEGIN("fmi2GetFMUstate", STATE_MODES)
    return (fmi2Status)core_get_fmu_state(INST, FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    BEGIN("fmi2SetFMUstate", STATE_MODES)
    return (fmi2Status)core_set_fmu_state(INST, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    BEGIN("fmi2FreeFMUstate", M_ANY & ~M_FATAL)
    return (fmi2Status)core_free_fmu_state(INST, FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    BEGIN("fmi2SerializedFMUstateSize", STATE_MODES)
    *size = core_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    BEGIN("fmi2SerializeFMUstate", STATE_MODES)
    return (fmi2Status)core_serialize(INST, FMUstate, (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    BEGIN("fmi2DeSerializeFMUstate", STATE_MODES)
    return (fmi2Status)core_deserialize(INST, (const unsigned char *)serializedState, size,
                                        FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    BEGIN("fmi2GetDirectionalDerivative", GETTER_MODES)
    return (fmi2Status)core_fail(INST, "fmi2GetDirectionalDerivative", "not provided "
                                 "(providesDirectionalDerivative = false)");
}

/* ---- Model Exchange ------------------------------------------------------------------ */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    BEGIN_ME("fmi2EnterEventMode", M_EVENT | M_CONT)
    INST->mode = M_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    int terminate = 0;
    BEGIN_ME("fmi2NewDiscreteStates", M_EVENT)
    int st = core_event_update(INST, &terminate);
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = terminate ? fmi2True : fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return (fmi2Status)st;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    BEGIN_ME("fmi2EnterContinuousTimeMode", M_EVENT)
    INST->mode = M_CONT;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation) {
    int enter = 0;
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN_ME("fmi2CompletedIntegratorStep", M_CONT)
    int st = core_completed_step(INST, &enter);
    *enterEventMode = enter ? fmi2True : fmi2False;
    *terminateSimulation = fmi2False;
    return (fmi2Status)st;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    BEGIN_ME("fmi2SetTime", M_EVENT | M_CONT)
    return (fmi2Status)core_set_time(INST, time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    BEGIN_ME("fmi2SetContinuousStates", M_CONT)
    return (fmi2Status)core_set_states(INST, x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    BEGIN_ME("fmi2GetDerivatives", M_INIT | M_EVENT | M_CONT | M_TERMINATED | M_ERROR)
    return (fmi2Status)core_get_derivatives(INST, derivatives, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    BEGIN_ME("fmi2GetEventIndicators", M_INIT | M_EVENT | M_CONT | M_TERMINATED | M_ERROR)
    return (fmi2Status)core_get_indicators(INST, eventIndicators, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    BEGIN_ME("fmi2GetContinuousStates", M_INIT | M_EVENT | M_CONT | M_TERMINATED | M_ERROR)
    return (fmi2Status)core_get_states(INST, x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    BEGIN_ME("fmi2GetNominalsOfContinuousStates", M_INSTANTIATED | M_INIT | M_EVENT | M_CONT |
             M_TERMINATED | M_ERROR)
    return (fmi2Status)core_get_nominals(INST, x_nominal, nx);
}

/* ---- Co-Simulation ------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    BEGIN_CS("fmi2SetRealInputDerivatives", SETTER_MODES)
    return (fmi2Status)core_fail(INST, "fmi2SetRealInputDerivatives", "not supported "
                                 "(canInterpolateInputs = false; the angle rates and "
                                 "accelerations are inputs of their own)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    BEGIN_CS("fmi2GetRealOutputDerivatives", GETTER_MODES)
    return (fmi2Status)core_fail(INST, "fmi2GetRealOutputDerivatives", "not supported "
                                 "(maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint) {
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    BEGIN_CS("fmi2DoStep", M_STEP)
    int st = core_do_step(INST, currentCommunicationPoint, communicationStepSize);
    if (st == S_DISCARD) INST->mode = M_STEP_FAILED;  /* the ball left the plate */
    return (fmi2Status)st;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    BEGIN_CS("fmi2CancelStep", M_STEP)
    return (fmi2Status)core_fail(INST, "fmi2CancelStep", "doStep never returns fmi2Pending");
}

#define STATUS_MODES (M_STEP | M_STEP_FAILED | M_TERMINATED | M_ERROR)

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    BEGIN_CS("fmi2GetStatus", STATUS_MODES)
    if (s != fmi2DoStepStatus) return fmi2Discard;
    *value = INST->mode == M_STEP_FAILED ? fmi2Discard : fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    BEGIN_CS("fmi2GetRealStatus", STATUS_MODES)
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = INST->s.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    BEGIN_CS("fmi2GetIntegerStatus", STATUS_MODES)
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    BEGIN_CS("fmi2GetBooleanStatus", STATUS_MODES)
    if (s != fmi2Terminated) return fmi2Discard;
    *value = INST->s.off_plate ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    BEGIN_CS("fmi2GetStringStatus", STATUS_MODES)
    return fmi2Discard;
}
