/* FMI 3.0 co-simulation wrapper around the C API that aofc_rt.export generates (NAME.h).
   aofc_rt.fmu compiles it with aofc_fmu_config.h, which names the design (AOFC_FMU_NAME, the
   instantiation token, the value references, the telemetry list). C11, so no exception can leave it.

   Rules kept here: FMI 3 has no memory callbacks, so each instance is one calloc in
   fmi3InstantiateCoSimulation, freed in fmi3FreeInstance (and an FMU state is one calloc in
   fmi3GetFMUState/fmi3DeserializeFMUState, freed in fmi3FreeFMUState); no globals, no heap in
   fmi3DoStep, nothing written to stdout or stderr: messages go to the environment's logMessage,
   formatted into the instance's own buffer.

   Timing: fmi3DoStep(t, h) samples the inputs set before it (those at t), runs one controller step
   and holds the results (u_cmd and the telemetry) as the outputs over [t, t + h]; h must be the
   design's sample time. No event mode, clocks, intermediate update, derivatives or model exchange:
   those functions exist (the standard's full set is exported) and return fmi3Error with a logged
   "not supported". What it shares with the FMI 2 wrapper is in fmu_common.h. */
#include <stdlib.h>

#include "fmi3_decl.h"

#include "aofc_fmu_config.h"

#define FMU_FN(x) "fmi3" x
#define FMU_STATUS fmi3Status
#define FMU_OK fmi3OK
#define FMU_WARNING fmi3Warning
#define FMU_ERROR fmi3Error
#define FMU_BOOLEAN fmi3Boolean
#define FMU_TRUE fmi3True
#define FMU_FALSE fmi3False
#define FMU_VR fmi3ValueReference
#define FMU_BOOLEAN_BYTES unsigned char /* fmi3Boolean is a C bool: one byte */
#define FMU_STATE_MAGIC 0x33554D46u /* "FMU3": the layout's version */
#define FMU_STATE_NAME "FMUState"
#define FMU_INSTANCE_FIELDS \
    fmi3LogMessageCallback log_message; \
    fmi3InstanceEnvironment env;
#define FMU_HAS_LOGGER(in) ((in)->log_message != NULL)
#define FMU_LOG(in, status, category, message) (in)->log_message((in)->env, status, category, message)
/* FMI 3 has no allocator callbacks: the instance and each FMU state are one calloc each. */
#define FMU_ALLOC(in, n) calloc(1, n)
#define FMU_FREE(in, p) free(p)
#define FMU_NO_MEMORY "out of memory"

/* An FMU of several channels (aofc_fmu_config.h defines AOFC_FMU_CHANNELS): fmu_channels.h, the
   same functions over the N-channel C API. */
#ifdef AOFC_FMU_CHANNELS
#include "fmu_channels.h"
#else
#include "fmu_common.h"
#endif

/* A function of the standard this FMU does not provide: fmi3Error and a logged reason. */
#define NOT_SUPPORTED(c, fn, why) \
    do { \
        if ((c) == NULL) return fmi3Error; \
        return fail((instance_t *)(c), fn, "not supported: " why); \
    } while (0)

/* ---- inquiry, logging, instantiation */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    if (c == NULL) return fmi3Error;
    instance_t *in = (instance_t *)c;
    (void)nCategories;
    (void)categories; /* every category goes together */
    in->logging = loggingOn;
    return fmi3OK;
}

static void refuse_instance(fmi3InstanceEnvironment env, fmi3LogMessageCallback log_message, const char *fn,
                            const char *why) {
    instance_t probe; /* a stack instance only to log a refusal before any memory exists */
    memset(&probe, 0, sizeof probe);
    probe.log_message = log_message;
    probe.env = env;
    fail(&probe, fn, why);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    static const char fn[] = "fmi3InstantiateCoSimulation";
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed; /* fmi3DoStep never returns early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate; /* providesIntermediateUpdate=false: never called */
    if (instanceName == NULL || instanceName[0] == '\0') {
        refuse_instance(instanceEnvironment, logMessage, fn, "instanceName must be a non-empty string");
        return NULL;
    }
    if (instantiationToken == NULL || strcmp(instantiationToken, AOFC_FMU_TOKEN) != 0) {
        refuse_instance(instanceEnvironment, logMessage, fn, "instantiationToken is not this FMU's (" AOFC_FMU_TOKEN
                        "): another design's modelDescription.xml?");
        return NULL;
    }
    if (eventModeUsed) {
        refuse_instance(instanceEnvironment, logMessage, fn, "not supported: event mode (hasEventMode=false)");
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        refuse_instance(instanceEnvironment, logMessage, fn,
                        "not supported: intermediate variables (providesIntermediateUpdate=false)");
        return NULL;
    }
    /* The instance's only allocation (FMI 3 has no allocator callbacks), freed in fmi3FreeInstance. */
    unsigned char *raw = (unsigned char *)calloc(1, instance_bytes(instanceName));
    if (raw == NULL) {
        refuse_instance(instanceEnvironment, logMessage, fn, "out of memory");
        return NULL;
    }
    instance_t *in = instance_in(raw, instanceName);
    in->log_message = logMessage;
    in->env = instanceEnvironment;
    in->logging = loggingOn;
    if (!instance_start(in, fn)) {
        free(raw);
        return NULL;
    }
    say(in, fmi3OK, "logAll", "%s: instance %s, design %s, dt = %.17g s", fn, in->name, API(_DESIGN_ID), AOFC_FMU_DT);
    return in;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    refuse_instance(instanceEnvironment, logMessage, "fmi3InstantiateModelExchange",
                    "not supported: this FMU is co-simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    refuse_instance(instanceEnvironment, logMessage, "fmi3InstantiateScheduledExecution",
                    "not supported: this FMU is co-simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c) {
    if (c == NULL) return;
    free(((instance_t *)c)->raw);
}

/* ---- initialisation, termination, reset */

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    CHECK_INSTANCE(c, "fmi3EnterInitializationMode");
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (in->phase != PH_INSTANTIATED)
        return fail(in, "fmi3EnterInitializationMode", "only after fmi3InstantiateCoSimulation or fmi3Reset");
    if (!isfinite(startTime)) return fail(in, "fmi3EnterInitializationMode", "startTime: must be finite");
    in->io.time = startTime;
    in->phase = PH_INIT;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    CHECK_INSTANCE(c, "fmi3ExitInitializationMode");
    if (in->phase != PH_INIT) return fail(in, "fmi3ExitInitializationMode", "only in initialization mode");
    in->phase = PH_STEP; /* no event mode: straight to step mode */
    return fmi3OK;
}

fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    CHECK_INSTANCE(c, "fmi3EnterStepMode");
    /* Without event mode, fmi3ExitInitializationMode already enters step mode: accepted there as a no-op. */
    if (in->phase != PH_STEP) return fail(in, "fmi3EnterStepMode", "only after fmi3ExitInitializationMode");
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    CHECK_INSTANCE(c, "fmi3Terminate");
    in->phase = PH_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
    if (c == NULL) return fmi3Error;
    return instance_reset((instance_t *)c);
}

/* ---- values (scalars only: nValues must equal nValueReferences) */

static fmi3Status check_arrays(instance_t *in, const char *fn, const void *vr, size_t nvr, const void *values,
                               size_t nValues) {
    if (nvr > 0 && (vr == NULL || values == NULL)) return fail(in, fn, "NULL array");
    if (nValues != nvr) return fail(in, fn, "nValues must equal nValueReferences (every variable is a scalar)");
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    CHECK_INSTANCE(c, "fmi3GetFloat64");
    if (check_arrays(in, "fmi3GetFloat64", vr, nvr, values, nValues) != fmi3OK) return fmi3Error;
    return get_reals(in, "fmi3GetFloat64", "Float64", vr, nvr, 1, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
    CHECK_INSTANCE(c, "fmi3SetFloat64");
    if (check_arrays(in, "fmi3SetFloat64", vr, nvr, values, nValues) != fmi3OK) return fmi3Error;
    return set_reals(in, "fmi3SetFloat64", "Float64", vr, nvr, values);
}

fmi3Status fmi3GetUInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt32 values[],
                         size_t nValues) {
    CHECK_INSTANCE(c, "fmi3GetUInt32");
    if (check_arrays(in, "fmi3GetUInt32", vr, nvr, values, nValues) != fmi3OK) return fmi3Error;
    for (size_t i = 0; i < nvr; ++i) {
        if (!status_vr(in, "fmi3GetUInt32", "UInt32", vr[i])) return fmi3Error;
        values[i] = (fmi3UInt32)FMU_STATUS_OF(in, vr[i]);
    }
    return fmi3OK;
}

fmi3Status fmi3SetUInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt32 values[],
                         size_t nValues) {
    CHECK_INSTANCE(c, "fmi3SetUInt32");
    (void)vr;
    (void)values;
    (void)nValues;
    return nvr == 0 ? fmi3OK : fail(in, "fmi3SetUInt32", "the FMU has no UInt32 input (status is an output)");
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues) {
    CHECK_INSTANCE(c, "fmi3GetBoolean");
    if (check_arrays(in, "fmi3GetBoolean", vr, nvr, values, nValues) != fmi3OK) return fmi3Error;
    return get_booleans(in, "fmi3GetBoolean", vr, nvr, values);
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues) {
    CHECK_INSTANCE(c, "fmi3SetBoolean");
    if (check_arrays(in, "fmi3SetBoolean", vr, nvr, values, nValues) != fmi3OK) return fmi3Error;
    return set_booleans(in, "fmi3SetBoolean", vr, nvr, values);
}

/* The types the FMU has no variable of: nothing to get or set (an empty call is fine). */
#define NO_VARIABLES(T, CONST) \
    fmi3Status fmi3Get##T(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3##T values[], \
                          size_t nValues) { \
        CHECK_INSTANCE(c, "fmi3Get" #T); \
        (void)vr; \
        (void)values; \
        (void)nValues; \
        return nvr == 0 ? fmi3OK : fail(in, "fmi3Get" #T, "the FMU has no " #T " variable"); \
    } \
    fmi3Status fmi3Set##T(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, CONST fmi3##T values[], \
                          size_t nValues) { \
        CHECK_INSTANCE(c, "fmi3Set" #T); \
        (void)vr; \
        (void)values; \
        (void)nValues; \
        return nvr == 0 ? fmi3OK : fail(in, "fmi3Set" #T, "the FMU has no " #T " variable"); \
    }
NO_VARIABLES(Float32, const)
NO_VARIABLES(Int8, const)
NO_VARIABLES(UInt8, const)
NO_VARIABLES(Int16, const)
NO_VARIABLES(UInt16, const)
NO_VARIABLES(Int32, const)
NO_VARIABLES(Int64, const)
NO_VARIABLES(UInt64, const)
NO_VARIABLES(String, const)
#undef NO_VARIABLES

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) {
    CHECK_INSTANCE(c, "fmi3GetBinary");
    (void)vr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return nvr == 0 ? fmi3OK : fail(in, "fmi3GetBinary", "the FMU has no Binary variable");
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    CHECK_INSTANCE(c, "fmi3SetBinary");
    (void)vr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return nvr == 0 ? fmi3OK : fail(in, "fmi3SetBinary", "the FMU has no Binary variable");
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)vr;
    (void)nvr;
    (void)values;
    NOT_SUPPORTED(c, "fmi3GetClock", "clocks (the FMU has none)");
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)vr;
    (void)nvr;
    (void)values;
    NOT_SUPPORTED(c, "fmi3SetClock", "clocks (the FMU has none)");
}

/* ---- dependencies */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference;
    (void)nDependencies;
    NOT_SUPPORTED(c, "fmi3GetNumberOfVariableDependencies",
                  "providesPerElementDependencies=false (see ModelStructure)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    NOT_SUPPORTED(c, "fmi3GetVariableDependencies", "providesPerElementDependencies=false (see ModelStructure)");
}

/* ---- FMU state: the core's checkpoint and the wrapper's io_t */

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *FMUState) {
    CHECK_INSTANCE(c, "fmi3GetFMUState");
    return get_state(in, "fmi3GetFMUState", FMUState, "FMUState is NULL");
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState) {
    CHECK_INSTANCE(c, "fmi3SetFMUState");
    return set_state(in, "fmi3SetFMUState", FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *FMUState) {
    if (c == NULL) return fmi3Error;
    if (FMUState == NULL || *FMUState == NULL) return fmi3OK;
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t *size) {
    CHECK_INSTANCE(c, "fmi3SerializedFMUStateSize");
    (void)FMUState;
    if (size == NULL) return fail(in, "fmi3SerializedFMUStateSize", "size is NULL");
    *size = sizeof(fmu_state_t);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    CHECK_INSTANCE(c, "fmi3SerializeFMUState");
    return serialize_state(in, "fmi3SerializeFMUState", FMUState, (unsigned char *)serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    CHECK_INSTANCE(c, "fmi3DeserializeFMUState");
    return deserialize_state(in, "fmi3DeserializeFMUState", (const unsigned char *)serializedState, size, FMUState);
}

/* ---- derivatives, configuration, clocks, events, model exchange, scheduled execution: none */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    NOT_SUPPORTED(c, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives=false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    NOT_SUPPORTED(c, "fmi3GetAdjointDerivative", "providesAdjointDerivatives=false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) {
    NOT_SUPPORTED(c, "fmi3EnterConfigurationMode", "the FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) {
    NOT_SUPPORTED(c, "fmi3ExitConfigurationMode", "the FMU has no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    (void)vr;
    (void)nvr;
    (void)intervals;
    (void)qualifiers;
    NOT_SUPPORTED(c, "fmi3GetIntervalDecimal", "clocks (the FMU has none)");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr;
    (void)nvr;
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    NOT_SUPPORTED(c, "fmi3GetIntervalFraction", "clocks (the FMU has none)");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[]) {
    (void)vr;
    (void)nvr;
    (void)shifts;
    NOT_SUPPORTED(c, "fmi3GetShiftDecimal", "clocks (the FMU has none)");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[]) {
    (void)vr;
    (void)nvr;
    (void)counters;
    (void)resolutions;
    NOT_SUPPORTED(c, "fmi3GetShiftFraction", "clocks (the FMU has none)");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[]) {
    (void)vr;
    (void)nvr;
    (void)intervals;
    NOT_SUPPORTED(c, "fmi3SetIntervalDecimal", "clocks (the FMU has none)");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr;
    (void)nvr;
    (void)counters;
    (void)resolutions;
    NOT_SUPPORTED(c, "fmi3SetIntervalFraction", "clocks (the FMU has none)");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 shifts[]) {
    (void)vr;
    (void)nvr;
    (void)shifts;
    NOT_SUPPORTED(c, "fmi3SetShiftDecimal", "clocks (the FMU has none)");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) {
    (void)vr;
    (void)nvr;
    (void)counters;
    (void)resolutions;
    NOT_SUPPORTED(c, "fmi3SetShiftFraction", "clocks (the FMU has none)");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) {
    NOT_SUPPORTED(c, "fmi3EvaluateDiscreteStates", "providesEvaluateDiscreteStates=false");
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    NOT_SUPPORTED(c, "fmi3EnterEventMode", "event mode (hasEventMode=false)");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate;
    (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined;
    (void)nextEventTime;
    NOT_SUPPORTED(c, "fmi3UpdateDiscreteStates", "event mode (hasEventMode=false)");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) {
    NOT_SUPPORTED(c, "fmi3EnterContinuousTimeMode", "model exchange (co-simulation only)");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    NOT_SUPPORTED(c, "fmi3CompletedIntegratorStep", "model exchange (co-simulation only)");
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) {
    (void)time;
    NOT_SUPPORTED(c, "fmi3SetTime", "model exchange (co-simulation only)");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 continuousStates[], size_t nContinuousStates) {
    (void)continuousStates;
    (void)nContinuousStates;
    NOT_SUPPORTED(c, "fmi3SetContinuousStates", "model exchange (co-simulation only)");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 derivatives[], size_t nContinuousStates) {
    (void)derivatives;
    (void)nContinuousStates;
    NOT_SUPPORTED(c, "fmi3GetContinuousStateDerivatives", "model exchange (co-simulation only)");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    (void)eventIndicators;
    (void)nEventIndicators;
    NOT_SUPPORTED(c, "fmi3GetEventIndicators", "model exchange (co-simulation only)");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    (void)continuousStates;
    (void)nContinuousStates;
    NOT_SUPPORTED(c, "fmi3GetContinuousStates", "model exchange (co-simulation only)");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[], size_t nContinuousStates) {
    (void)nominals;
    (void)nContinuousStates;
    NOT_SUPPORTED(c, "fmi3GetNominalsOfContinuousStates", "model exchange (co-simulation only)");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *nEventIndicators) {
    (void)nEventIndicators;
    NOT_SUPPORTED(c, "fmi3GetNumberOfEventIndicators", "model exchange (co-simulation only)");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *nContinuousStates) {
    (void)nContinuousStates;
    NOT_SUPPORTED(c, "fmi3GetNumberOfContinuousStates", "model exchange (co-simulation only)");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clockReference, fmi3Float64 activationTime) {
    (void)clockReference;
    (void)activationTime;
    NOT_SUPPORTED(c, "fmi3ActivateModelPartition", "scheduled execution (co-simulation only)");
}

/* ---- co-simulation */

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    CHECK_INSTANCE(c, "fmi3GetOutputDerivatives");
    (void)vr;
    (void)orders;
    (void)values;
    (void)nValues;
    return nvr == 0 ? fmi3OK : fail(in, "fmi3GetOutputDerivatives", "not supported: maxOutputDerivativeOrder=0");
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    CHECK_INSTANCE(c, "fmi3DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    io_t *io = &in->io;
    /* Whatever happens: no event, no request to stop, no early return. */
    if (eventHandlingNeeded != NULL) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation != NULL) *terminateSimulation = fmi3False;
    if (earlyReturn != NULL) *earlyReturn = fmi3False;
    if (lastSuccessfulTime != NULL) *lastSuccessfulTime = io->time;
    if (in->phase != PH_STEP) return fail(in, "fmi3DoStep", "only in step mode (after fmi3ExitInitializationMode)");
    const fmi3Status st = do_step(in, "fmi3DoStep", currentCommunicationPoint, communicationStepSize);
    if (lastSuccessfulTime != NULL) *lastSuccessfulTime = io->time;
    return st;
}
