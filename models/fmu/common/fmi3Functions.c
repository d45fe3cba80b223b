/* FMI 3.0 (Co-Simulation and Model Exchange) on top of fmu_core.c.
 * Each function names the states it is allowed in; the core refuses the rest. */

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_core.h"

#define INST ((Instance *)instance)

#define GETTER_MODES (M_INIT | M_EVENT | M_CONT | M_STEP | M_TERMINATED | M_ERROR)
#define SETTER_MODES (M_INSTANTIATED | M_INIT | M_EVENT | M_CONT | M_STEP)
#define STATE_MODES (M_INSTANTIATED | M_INIT | M_EVENT | M_CONT | M_STEP | M_TERMINATED | M_ERROR)

#define BEGIN(fn, modes)                                              \
    if (!instance) return fmi3Error;                                  \
    { int st_ = core_allowed(INST, fn, modes); if (st_) return (fmi3Status)st_; }

#define BEGIN_ME(fn, modes)                                           \
    BEGIN(fn, modes)                                                  \
    if (INST->is_cs) return (fmi3Status)core_fail(INST, fn, "a Model Exchange function, " \
                                                  "but the instance is Co-Simulation");

#define BEGIN_CS(fn, modes)                                           \
    BEGIN(fn, modes)                                                  \
    if (!INST->is_cs) return (fmi3Status)core_fail(INST, fn, "a Co-Simulation function, " \
                                                   "but the instance is Model Exchange");

#define UNSUPPORTED(fn, why) \
    BEGIN(fn, M_ANY) return (fmi3Status)core_fail(INST, fn, "not supported (%s)", why);

static void logger3(Instance *inst, int status, const char *category, const char *message) {
    fmi3LogMessageCallback cb = (fmi3LogMessageCallback)(inst->callbacks);
    if (cb) cb(inst->env, (fmi3Status)status, category, message);
}

static void *calloc_(size_t n, size_t size) { return calloc(n, size); }
static void free_(void *p) { free(p); }

/* ---- inquiry, logging, creation ------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                               size_t nCategories, const fmi3String categories[]) {
    static const char *known[] = {"logEvents", "logStatusWarning", "logStatusDiscard",
                                  "logStatusError", "logStatusFatal", "logAll"};
    BEGIN("fmi3SetDebugLogging", M_ANY & ~M_FATAL)
    for (size_t i = 0; i < nCategories; i++) {
        int ok = 0;
        for (size_t k = 0; k < sizeof known / sizeof known[0]; k++)
            if (categories[i] && strcmp(categories[i], known[k]) == 0) ok = 1;
        if (!ok)
            return (fmi3Status)core_fail(INST, "fmi3SetDebugLogging",
                                         "unknown log category '%s' (expected one of: "
                                         "logEvents, logStatusWarning, logStatusDiscard, "
                                         "logStatusError, logStatusFatal, logAll)",
                                         categories[i] ? categories[i] : "(null)");
    }
    INST->logging_on = loggingOn ? 1 : 0;
    return fmi3OK;
}

static fmi3Instance instantiate(fmi3String name, fmi3String token, int is_cs,
                                fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback logMessage) {
    const char *fn = is_cs ? "fmi3InstantiateCoSimulation" : "fmi3InstantiateModelExchange";
    char msg[300];
    if (!name || !*name) {
        if (logMessage) logMessage(env, fmi3Error, "logStatusError", "missing instance name");
        return NULL;
    }
    if (!token || strcmp(token, INSTANTIATION_TOKEN) != 0) {
        if (logMessage) {
            snprintf(msg, sizeof msg, "%s: wrong instantiationToken %s (expected %s)", fn,
                     token ? token : "(null)", INSTANTIATION_TOKEN);
            logMessage(env, fmi3Error, "logStatusError", msg);
        }
        return NULL;
    }
    Instance *inst = core_new(name, 3, is_cs, loggingOn ? 1 : 0, logger3, env,
                              (void *)logMessage, calloc_, free_);
    if (!inst && logMessage) logMessage(env, fmi3Error, "logStatusError", "out of memory");
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    return instantiate(instanceName, instantiationToken, 0, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName,
                                         fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)intermediateUpdate;
    if (eventModeUsed || nRequiredIntermediateVariables) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: event mode and intermediate variables "
                       "are not supported (hasEventMode = false)");
        return NULL;
    }
    return instantiate(instanceName, instantiationToken, 1, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
                                               fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU supports Model Exchange and "
                   "Co-Simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (instance) core_free(INST);
}

/* ---- initialisation, termination ----------------------------------------------------- */

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    BEGIN("fmi3EnterInitializationMode", M_INSTANTIATED)
    int st = core_setup(INST, startTime);
    if (st) return (fmi3Status)st;
    return (fmi3Status)core_enter_init(INST);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    BEGIN("fmi3ExitInitializationMode", M_INIT)
    return (fmi3Status)core_exit_init(INST);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    BEGIN_ME("fmi3EnterEventMode", M_EVENT | M_CONT)
    INST->mode = M_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    BEGIN("fmi3Terminate", M_EVENT | M_CONT | M_STEP | M_ERROR)
    return (fmi3Status)core_terminate(INST);
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    BEGIN("fmi3Reset", M_ANY & ~M_FATAL)
    return (fmi3Status)core_reset(INST);
}

/* ---- variables ----------------------------------------------------------------------- */

static int scalar_count(Instance *inst, const char *fn, size_t nvr, size_t nValues) {
    if (nvr != nValues)
        return core_fail(inst, fn, "%zu values for %zu value references (all variables "
                         "are scalars)", nValues, nvr);
    return S_OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues) {
    BEGIN("fmi3GetFloat64", GETTER_MODES)
    int st = scalar_count(INST, "fmi3GetFloat64", nvr, nValues);
    for (size_t i = 0; i < nvr && !st; i++)
        st = core_get(INST, "fmi3GetFloat64", vr[i], T_REAL, &values[i]);
    return (fmi3Status)st;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    BEGIN("fmi3SetFloat64", SETTER_MODES)
    int st = scalar_count(INST, "fmi3SetFloat64", nvr, nValues);
    for (size_t i = 0; i < nvr && !st; i++)
        st = core_set(INST, "fmi3SetFloat64", vr[i], T_REAL, values[i]);
    return (fmi3Status)st;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues) {
    BEGIN("fmi3GetBoolean", GETTER_MODES)
    int st = scalar_count(INST, "fmi3GetBoolean", nvr, nValues);
    for (size_t i = 0; i < nvr && !st; i++) {
        double d = 0.0;
        st = core_get(INST, "fmi3GetBoolean", vr[i], T_BOOL, &d);
        values[i] = d != 0.0;
    }
    return (fmi3Status)st;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues) {
    BEGIN("fmi3SetBoolean", SETTER_MODES)
    int st = scalar_count(INST, "fmi3SetBoolean", nvr, nValues);
    for (size_t i = 0; i < nvr && !st; i++)
        st = core_set(INST, "fmi3SetBoolean", vr[i], T_BOOL, values[i] ? 1.0 : 0.0);
    return (fmi3Status)st;
}

/* the types this FMU has no variables of: only empty calls succeed */
#define NO_VARIABLES(fn, TYPE, Name, modes)                                              \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,     \
                  TYPE values[], size_t nValues) {                                     \
        (void)values; (void)nValues;                                                    \
        BEGIN(#fn, modes)                                                               \
        if (nvr) return (fmi3Status)core_fail(INST, #fn, "unknown value reference %u: " \
                                              "this FMU has no " Name " variables", vr[0]); \
        return fmi3OK;                                                                  \
    }

NO_VARIABLES(fmi3GetFloat32, fmi3Float32, "Float32", GETTER_MODES)
NO_VARIABLES(fmi3GetInt8, fmi3Int8, "Int8", GETTER_MODES)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8, "UInt8", GETTER_MODES)
NO_VARIABLES(fmi3GetInt16, fmi3Int16, "Int16", GETTER_MODES)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16, "UInt16", GETTER_MODES)
NO_VARIABLES(fmi3GetInt32, fmi3Int32, "Int32", GETTER_MODES)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32, "UInt32", GETTER_MODES)
NO_VARIABLES(fmi3GetInt64, fmi3Int64, "Int64", GETTER_MODES)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64, "UInt64", GETTER_MODES)
NO_VARIABLES(fmi3GetString, fmi3String, "String", GETTER_MODES)
NO_VARIABLES(fmi3SetFloat32, const fmi3Float32, "Float32", SETTER_MODES)
NO_VARIABLES(fmi3SetInt8, const fmi3Int8, "Int8", SETTER_MODES)
NO_VARIABLES(fmi3SetUInt8, const fmi3UInt8, "UInt8", SETTER_MODES)
NO_VARIABLES(fmi3SetInt16, const fmi3Int16, "Int16", SETTER_MODES)
NO_VARIABLES(fmi3SetUInt16, const fmi3UInt16, "UInt16", SETTER_MODES)
NO_VARIABLES(fmi3SetInt32, const fmi3Int32, "Int32", SETTER_MODES)
NO_VARIABLES(fmi3SetUInt32, const fmi3UInt32, "UInt32", SETTER_MODES)
NO_VARIABLES(fmi3SetInt64, const fmi3Int64, "Int64", SETTER_MODES)
NO_VARIABLES(fmi3SetUInt64, const fmi3UInt64, "UInt64", SETTER_MODES)
NO_VARIABLES(fmi3SetString, const fmi3String, "String", SETTER_MODES)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    BEGIN("fmi3GetBinary", GETTER_MODES)
    if (nvr) return (fmi3Status)core_fail(INST, "fmi3GetBinary", "unknown value reference "
                                          "%u: this FMU has no Binary variables", vr[0]);
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    BEGIN("fmi3SetBinary", SETTER_MODES)
    if (nvr) return (fmi3Status)core_fail(INST, "fmi3SetBinary", "unknown value reference "
                                          "%u: this FMU has no Binary variables", vr[0]);
    return fmi3OK;
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[]) {
    (void)vr; (void)nvr; (void)values;
    UNSUPPORTED("fmi3GetClock", "this FMU has no clocks")
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[]) {
    (void)vr; (void)nvr; (void)values;
    UNSUPPORTED("fmi3SetClock", "this FMU has no clocks")
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    UNSUPPORTED("fmi3GetNumberOfVariableDependencies", "see the ModelStructure")
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    UNSUPPORTED("fmi3GetVariableDependencies", "see the ModelStructure")
}

/* ---- FMU states ---------------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    BEGIN("fmi3GetFMUState", STATE_MODES)
    return (fmi3Status)core_get_fmu_state(INST, FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    BEGIN("fmi3SetFMUState", STATE_MODES)
    return (fmi3Status)core_set_fmu_state(INST, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    BEGIN("fmi3FreeFMUState", M_ANY & ~M_FATAL)
    return (fmi3Status)core_free_fmu_state(INST, FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size) {
    (void)FMUState;
    BEGIN("fmi3SerializedFMUStateSize", STATE_MODES)
    *size = core_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size) {
    BEGIN("fmi3SerializeFMUState", STATE_MODES)
    return (fmi3Status)core_serialize(INST, FMUState, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState) {
    BEGIN("fmi3DeserializeFMUState", STATE_MODES)
    return (fmi3Status)core_deserialize(INST, serializedState, size, FMUState);
}

/* ---- partial derivatives, configuration, clocks: not provided --------------------------- */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    UNSUPPORTED("fmi3GetDirectionalDerivative", "providesDirectionalDerivatives = false")
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    UNSUPPORTED("fmi3GetAdjointDerivative", "providesAdjointDerivatives = false")
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    UNSUPPORTED("fmi3EnterConfigurationMode", "this FMU has no structural parameters")
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    UNSUPPORTED("fmi3ExitConfigurationMode", "this FMU has no structural parameters")
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    UNSUPPORTED("fmi3GetIntervalDecimal", "this FMU has no clocks")
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    UNSUPPORTED("fmi3GetIntervalFraction", "this FMU has no clocks")
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                               size_t nvr, fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    UNSUPPORTED("fmi3GetShiftDecimal", "this FMU has no clocks")
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED("fmi3GetShiftFraction", "this FMU has no clocks")
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[]) {
    (void)vr; (void)nvr; (void)intervals;
    UNSUPPORTED("fmi3SetIntervalDecimal", "this FMU has no clocks")
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED("fmi3SetIntervalFraction", "this FMU has no clocks")
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                               size_t nvr, const fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    UNSUPPORTED("fmi3SetShiftDecimal", "this FMU has no clocks")
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    UNSUPPORTED("fmi3SetShiftFraction", "this FMU has no clocks")
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    UNSUPPORTED("fmi3EvaluateDiscreteStates", "this FMU has no clocks")
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    UNSUPPORTED("fmi3ActivateModelPartition", "no Scheduled Execution")
}

/* ---- Model Exchange ------------------------------------------------------------------ */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    int terminate = 0;
    BEGIN_ME("fmi3UpdateDiscreteStates", M_EVENT)
    int st = core_event_update(INST, &terminate);
    *discreteStatesNeedUpdate = false;
    *terminateSimulation = terminate != 0;
    *nominalsOfContinuousStatesChanged = false;
    *valuesOfContinuousStatesChanged = false;
    *nextEventTimeDefined = false;
    *nextEventTime = 0.0;
    return (fmi3Status)st;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    BEGIN_ME("fmi3EnterContinuousTimeMode", M_EVENT)
    INST->mode = M_CONT;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation) {
    int enter = 0;
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN_ME("fmi3CompletedIntegratorStep", M_CONT)
    int st = core_completed_step(INST, &enter);
    *enterEventMode = enter != 0;
    *terminateSimulation = false;
    return (fmi3Status)st;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    BEGIN_ME("fmi3SetTime", M_EVENT | M_CONT)
    return (fmi3Status)core_set_time(INST, time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    BEGIN_ME("fmi3SetContinuousStates", M_CONT)
    return (fmi3Status)core_set_states(INST, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    BEGIN_ME("fmi3GetContinuousStateDerivatives",
             M_INIT | M_EVENT | M_CONT | M_TERMINATED | M_ERROR)
    return (fmi3Status)core_get_derivatives(INST, derivatives, nContinuousStates);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators) {
    BEGIN_ME("fmi3GetEventIndicators", M_INIT | M_EVENT | M_CONT | M_TERMINATED | M_ERROR)
    return (fmi3Status)core_get_indicators(INST, eventIndicators, nEventIndicators);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    BEGIN_ME("fmi3GetContinuousStates", M_INIT | M_EVENT | M_CONT | M_TERMINATED | M_ERROR)
    return (fmi3Status)core_get_states(INST, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    BEGIN_ME("fmi3GetNominalsOfContinuousStates",
             M_INSTANTIATED | M_INIT | M_EVENT | M_CONT | M_TERMINATED | M_ERROR)
    return (fmi3Status)core_get_nominals(INST, nominals, nContinuousStates);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    BEGIN("fmi3GetNumberOfEventIndicators", M_ANY & ~M_FATAL)
    *nEventIndicators = N_POSITIONS;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    BEGIN("fmi3GetNumberOfContinuousStates", M_ANY & ~M_FATAL)
    *nContinuousStates = N_STATES;
    return fmi3OK;
}

/* ---- Co-Simulation ------------------------------------------------------------------- */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    UNSUPPORTED("fmi3EnterStepMode", "hasEventMode = false: the FMU is in step mode after "
                "initialization")
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    UNSUPPORTED("fmi3GetOutputDerivatives", "maxOutputDerivativeOrder = 0")
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentCommunicationPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    BEGIN_CS("fmi3DoStep", M_STEP)
    int st = core_do_step(INST, currentCommunicationPoint, communicationStepSize);
    *eventHandlingNeeded = false;
    *earlyReturn = false;
    *lastSuccessfulTime = INST->s.time;
    *terminateSimulation = INST->s.off_plate != 0;
    /* the ball leaving the plate completes the step and asks the importer to stop */
    return st == S_DISCARD ? fmi3OK : (fmi3Status)st;
}
