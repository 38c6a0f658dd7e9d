/* FMI 2.0 co-simulation wrapper around the C API that aofc_rt.export generates (NAME.h).
   aofc_rt.fmu compiles it with aofc_fmu_config.h, which names the design (AOFC_FMU_NAME, the
   GUID, the value references, the telemetry list). C11, so no exception can leave it. What it
   shares with the FMI 3 wrapper is in fmu_common.h.

   Rules kept here: every instance lives in memory from the environment's allocateMemory, taken in
   fmi2Instantiate (and an FMU state in fmi2GetFMUstate/fmi2DeSerializeFMUstate, as FMI needs); no
   globals, no heap in fmi2DoStep, nothing written to stdout or stderr: messages go to the
   environment's logger, formatted into the instance's own buffer.

   Timing: fmi2DoStep(t, h) samples the inputs set before it (those at t), runs one controller step
   and holds the results (u_cmd and the telemetry) as the outputs over [t, t + h]; h must be the
   design's sample time. */
#include "fmi2_decl.h"

#include "aofc_fmu_config.h"

#define FMU_FN(x) "fmi2" x
#define FMU_STATUS fmi2Status
#define FMU_OK fmi2OK
#define FMU_WARNING fmi2Warning
#define FMU_ERROR fmi2Error
#define FMU_BOOLEAN fmi2Boolean
#define FMU_TRUE fmi2True
#define FMU_FALSE fmi2False
#define FMU_VR fmi2ValueReference
#define FMU_BOOLEAN_BYTES int /* fmi2Boolean is an int */
#define FMU_STATE_MAGIC 0x31554D46u /* "FMU1": the layout's version */
#define FMU_STATE_NAME "FMUstate"
#define FMU_INSTANCE_FIELDS \
    fmi2CallbackLogger logger; \
    fmi2CallbackFreeMemory free_memory; \
    fmi2CallbackAllocateMemory allocate_memory; \
    fmi2ComponentEnvironment env;
#define FMU_HAS_LOGGER(in) ((in)->logger != NULL)
#define FMU_LOG(in, status, category, message) (in)->logger((in)->env, (in)->name, status, category, message)
#define FMU_ALLOC(in, n) (in)->allocate_memory(1, n)
#define FMU_FREE(in, p) (in)->free_memory(p)
#define FMU_NO_MEMORY "allocateMemory returned NULL"

/* An FMU of several channels (aofc_fmu_config.h defines AOFC_FMU_CHANNELS): fmu_channels.h, the
   same functions over the N-channel C API. */
#ifdef AOFC_FMU_CHANNELS
#include "fmu_channels.h"
#else
#include "fmu_common.h"
#endif

/* ---- inquiry, logging, instantiation */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    if (c == NULL) return fmi2Error;
    instance_t *in = (instance_t *)c;
    (void)nCategories;
    (void)categories; /* every category goes together */
    in->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL || functions->freeMemory == NULL) return NULL;
    instance_t probe; /* a stack instance only to log refusals before any memory exists */
    memset(&probe, 0, sizeof probe);
    probe.logger = functions->logger;
    probe.env = functions->componentEnvironment;
    probe.name = (char *)(instanceName != NULL ? instanceName : "?");
    if (instanceName == NULL || instanceName[0] == '\0') {
        fail(&probe, "fmi2Instantiate", "instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fail(&probe, "fmi2Instantiate", "this FMU supports co-simulation only (fmi2CoSimulation)");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, AOFC_FMU_GUID) != 0) {
        fail(&probe, "fmi2Instantiate", "fmuGUID is not this FMU's (" AOFC_FMU_GUID "): another design's "
             "modelDescription.xml?");
        return NULL;
    }
    unsigned char *raw = (unsigned char *)functions->allocateMemory(instance_bytes(instanceName), 1);
    if (raw == NULL) {
        fail(&probe, "fmi2Instantiate", "allocateMemory returned NULL");
        return NULL;
    }
    instance_t *in = instance_in(raw, instanceName);
    in->logger = functions->logger;
    in->free_memory = functions->freeMemory;
    in->allocate_memory = functions->allocateMemory;
    in->env = functions->componentEnvironment;
    in->logging = loggingOn;
    if (!instance_start(in, "fmi2Instantiate")) {
        in->free_memory(raw);
        return NULL;
    }
    say(in, fmi2OK, "logAll", "fmi2Instantiate: design %s, dt = %.17g s", API(_DESIGN_ID), AOFC_FMU_DT);
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c == NULL) return;
    instance_t *in = (instance_t *)c;
    fmi2CallbackFreeMemory free_memory = in->free_memory;
    void *raw = in->raw;
    free_memory(raw);
}

/* ---- initialisation, termination, reset */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    CHECK_INSTANCE(c, "fmi2SetupExperiment");
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (in->phase != PH_INSTANTIATED) return fail(in, "fmi2SetupExperiment", "only after fmi2Instantiate");
    if (!isfinite(startTime)) return fail(in, "fmi2SetupExperiment", "startTime: must be finite");
    in->io.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2EnterInitializationMode");
    if (in->phase != PH_INSTANTIATED) return fail(in, "fmi2EnterInitializationMode", "only after fmi2Instantiate");
    in->phase = PH_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2ExitInitializationMode");
    if (in->phase != PH_INIT) return fail(in, "fmi2ExitInitializationMode", "only in initialization mode");
    in->phase = PH_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2Terminate");
    in->phase = PH_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    if (c == NULL) return fmi2Error;
    return instance_reset((instance_t *)c);
}

/* ---- values */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    CHECK_INSTANCE(c, "fmi2GetReal");
    if (nvr > 0 && (vr == NULL || value == NULL)) return fail(in, "fmi2GetReal", "NULL array");
    return get_reals(in, "fmi2GetReal", "Real", vr, nvr, 0, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    CHECK_INSTANCE(c, "fmi2SetReal");
    if (nvr > 0 && (vr == NULL || value == NULL)) return fail(in, "fmi2SetReal", "NULL array");
    return set_reals(in, "fmi2SetReal", "Real", vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    CHECK_INSTANCE(c, "fmi2GetInteger");
    if (nvr > 0 && (vr == NULL || value == NULL)) return fail(in, "fmi2GetInteger", "NULL array");
    for (size_t i = 0; i < nvr; ++i) {
        if (!status_vr(in, "fmi2GetInteger", "Integer", vr[i])) return fmi2Error;
        value[i] = (fmi2Integer)FMU_STATUS_OF(in, vr[i]); /* 11 bits: fits */
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    CHECK_INSTANCE(c, "fmi2SetInteger");
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : fail(in, "fmi2SetInteger", "the FMU has no Integer input");
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    CHECK_INSTANCE(c, "fmi2GetBoolean");
    if (nvr > 0 && (vr == NULL || value == NULL)) return fail(in, "fmi2GetBoolean", "NULL array");
    return get_booleans(in, "fmi2GetBoolean", vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    CHECK_INSTANCE(c, "fmi2SetBoolean");
    if (nvr > 0 && (vr == NULL || value == NULL)) return fail(in, "fmi2SetBoolean", "NULL array");
    return set_booleans(in, "fmi2SetBoolean", vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    CHECK_INSTANCE(c, "fmi2GetString");
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : fail(in, "fmi2GetString", "the FMU has no String variable");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    CHECK_INSTANCE(c, "fmi2SetString");
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : fail(in, "fmi2SetString", "the FMU has no String variable");
}

/* ---- FMU state: the core's checkpoint and the wrapper's io_t */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK_INSTANCE(c, "fmi2GetFMUstate");
    return get_state(in, "fmi2GetFMUstate", FMUstate, "FMUstate is NULL");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK_INSTANCE(c, "fmi2SetFMUstate");
    return set_state(in, "fmi2SetFMUstate", FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    if (c == NULL) return fmi2Error;
    instance_t *in = (instance_t *)c;
    if (FMUstate == NULL || *FMUstate == NULL) return fmi2OK;
    in->free_memory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    CHECK_INSTANCE(c, "fmi2SerializedFMUstateSize");
    (void)FMUstate;
    if (size == NULL) return fail(in, "fmi2SerializedFMUstateSize", "size is NULL");
    *size = sizeof(fmu_state_t);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    CHECK_INSTANCE(c, "fmi2SerializeFMUstate");
    return serialize_state(in, "fmi2SerializeFMUstate", FMUstate, (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    CHECK_INSTANCE(c, "fmi2DeSerializeFMUstate");
    return deserialize_state(in, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size, FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    CHECK_INSTANCE(c, "fmi2GetDirectionalDerivative");
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return fail(in, "fmi2GetDirectionalDerivative", "not provided (providesDirectionalDerivative=false)");
}

/* ---- co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    CHECK_INSTANCE(c, "fmi2SetRealInputDerivatives");
    (void)vr;
    (void)order;
    (void)value;
    return nvr == 0 ? fmi2OK : fail(in, "fmi2SetRealInputDerivatives", "canInterpolateInputs=false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    CHECK_INSTANCE(c, "fmi2GetRealOutputDerivatives");
    (void)vr;
    (void)order;
    (void)value;
    return nvr == 0 ? fmi2OK : fail(in, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder=0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    CHECK_INSTANCE(c, "fmi2DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (in->phase != PH_STEP) return fail(in, "fmi2DoStep", "only after fmi2ExitInitializationMode");
    return do_step(in, "fmi2DoStep", currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK_INSTANCE(c, "fmi2CancelStep");
    return fail(in, "fmi2CancelStep", "fmi2DoStep never returns fmi2Pending");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    CHECK_INSTANCE(c, "fmi2GetStatus");
    (void)s;
    (void)value;
    return fail(in, "fmi2GetStatus", "no asynchronous step: nothing to report");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK_INSTANCE(c, "fmi2GetRealStatus");
    if (s == fmi2LastSuccessfulTime && value != NULL) {
        *value = in->io.time;
        return fmi2OK;
    }
    return fail(in, "fmi2GetRealStatus", "only fmi2LastSuccessfulTime");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    CHECK_INSTANCE(c, "fmi2GetIntegerStatus");
    (void)s;
    (void)value;
    return fail(in, "fmi2GetIntegerStatus", "no Integer status");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK_INSTANCE(c, "fmi2GetBooleanStatus");
    if (s == fmi2Terminated && value != NULL) {
        *value = fmi2False; /* the controller never asks to stop */
        return fmi2OK;
    }
    return fail(in, "fmi2GetBooleanStatus", "only fmi2Terminated");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    CHECK_INSTANCE(c, "fmi2GetStringStatus");
    (void)s;
    (void)value;
    return fail(in, "fmi2GetStringStatus", "no String status");
}
