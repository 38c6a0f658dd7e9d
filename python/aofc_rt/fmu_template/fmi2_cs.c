/* FMI 2.0 co-simulation wrapper around the C API that aofc_rt.export generates (NAME.h).
   aofc_rt.fmu compiles it with aofc_fmu_config.h, which names the design (AOFC_FMU_NAME, the
   GUID, the value references, the telemetry list). C11, so no exception can leave it.

   Rules kept here: every instance lives in memory from the environment's allocateMemory, taken in
   fmi2Instantiate (and an FMU state in fmi2GetFMUstate/fmi2DeSerializeFMUstate, as FMI needs); no
   globals, no heap in fmi2DoStep, nothing written to stdout or stderr: messages go to the
   environment's logger, formatted into the instance's own buffer.

   Timing: fmi2DoStep(t, h) samples the inputs set before it (those at t), runs one controller step
   and holds the results (u_cmd and the telemetry) as the outputs over [t, t + h]; h must be the
   design's sample time. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

#include "aofc_fmu_config.h"

#define AOFC_CAT_(a, b) a##b
#define AOFC_CAT(a, b) AOFC_CAT_(a, b)
#define API(x) AOFC_CAT(AOFC_FMU_NAME, x)
#define N_YBAR API(_N_YBAR)
#define YBAR_LEN (N_YBAR > 0 ? N_YBAR : 1)

typedef API(_t) ctl_t;
typedef API(_telemetry_t) tel_t;
typedef API(_checkpoint_t) ckpt_t;

enum phase { PH_INSTANTIATED, PH_INIT, PH_STEP, PH_TERMINATED, PH_ERROR };

/* What the FMU holds besides the controller: the inputs, the outputs of the last step and the
   NN switch as the master last set it and as it was last applied (engage acts on a change only,
   so the core's own safe state, which disengages the NN, is not undone by a held input). */
typedef struct {
    double y_com, y, ybar[YBAR_LEN];
    double u_cmd;
    tel_t tel;
    double time;
    fmi2Boolean nn_engaged, nn_applied;
} io_t;

typedef struct {
    ctl_t ctl; /* first: the allocation is aligned for it */
    io_t io;
    int phase;
    fmi2Boolean logging;
    fmi2CallbackLogger logger;
    fmi2CallbackFreeMemory free_memory;
    fmi2CallbackAllocateMemory allocate_memory;
    fmi2ComponentEnvironment env;
    void *raw; /* what allocateMemory returned (the instance is aligned inside it) */
    char *name;
    char msg[320];
} instance_t;

/* An FMU state: the core's checkpoint (NAME_save/NAME_restore) and the wrapper's io_t. */
#define STATE_MAGIC 0x31554D46u /* "FMU1": the layout's version */
typedef struct {
    uint32_t magic;
    uint32_t bytes;
    char design_id[16];
    ckpt_t ckpt;
    io_t io;
} fmu_state_t;

/* ---- logging */

static void say(instance_t *in, fmi2Status status, const char *category, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static void say(instance_t *in, fmi2Status status, const char *category, const char *fmt, ...) {
    /* Errors always reach the logger; the rest only with debug logging on. */
    if (in == NULL || in->logger == NULL || (status < fmi2Error && !in->logging)) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(in->msg, sizeof in->msg, fmt, ap);
    va_end(ap);
    /* Loggers treat the message as a printf format: no '%' may reach them unescaped. */
    for (char *p = in->msg; *p != '\0'; ++p)
        if (*p == '%') *p = '?';
    in->logger(in->env, in->name, status, category, in->msg);
}

static fmi2Status fail(instance_t *in, const char *fn, const char *why) {
    say(in, fmi2Error, "logStatusError", "%s: %s", fn, why);
    return fmi2Error;
}

#define CHECK_INSTANCE(c, fn) \
    if ((c) == NULL) return fmi2Error; \
    instance_t *in = (instance_t *)(c); \
    if (in->phase == PH_ERROR) return fail(in, fn, "the instance is in the error state (call fmi2Reset)")

static void io_start(io_t *io, const ctl_t *ctl) {
    memset(io, 0, sizeof *io);
    io->y_com = AOFC_FMU_Y_COM_START;
    io->y = AOFC_FMU_Y_START;
    for (int i = 0; i < YBAR_LEN; ++i) io->ybar[i] = 0.0;
    io->u_cmd = 0.0;
    API(_telemetry)(ctl, &io->tel);
    io->time = 0.0;
    io->nn_engaged = io->nn_applied = AOFC_FMU_NN_DEFAULT;
}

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
    const size_t align = API(_STORAGE_ALIGN);
    const size_t name_len = strlen(instanceName) + 1;
    unsigned char *raw = (unsigned char *)functions->allocateMemory(sizeof(instance_t) + align + name_len, 1);
    if (raw == NULL) {
        fail(&probe, "fmi2Instantiate", "allocateMemory returned NULL");
        return NULL;
    }
    instance_t *in = (instance_t *)(raw + (align - (uintptr_t)raw % align) % align);
    memset(in, 0, sizeof *in);
    in->raw = raw;
    in->name = (char *)in + sizeof *in;
    memcpy(in->name, instanceName, name_len);
    in->logger = functions->logger;
    in->free_memory = functions->freeMemory;
    in->allocate_memory = functions->allocateMemory;
    in->env = functions->componentEnvironment;
    in->logging = loggingOn;
    const int rc = API(_init)(&in->ctl);
    if (rc != API(_OK)) {
        say(in, fmi2Error, "logStatusError", "fmi2Instantiate: the core refused the design (code %d)", rc);
        in->free_memory(raw);
        return NULL;
    }
    io_start(&in->io, &in->ctl);
    in->phase = PH_INSTANTIATED;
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
    instance_t *in = (instance_t *)c;
    API(_reset)(&in->ctl);
    io_start(&in->io, &in->ctl);
    in->phase = PH_INSTANTIATED;
    return fmi2OK;
}

/* ---- values */

static double *real_input(instance_t *in, fmi2ValueReference vr) {
    if (vr == AOFC_FMU_VR_Y_COM) return &in->io.y_com;
    if (vr == AOFC_FMU_VR_Y) return &in->io.y;
    if (vr >= AOFC_FMU_VR_YBAR && vr < AOFC_FMU_VR_YBAR + (fmi2ValueReference)N_YBAR)
        return &in->io.ybar[vr - AOFC_FMU_VR_YBAR];
    return NULL;
}

static int real_output(const instance_t *in, fmi2ValueReference vr, double *out) {
    if (vr == AOFC_FMU_VR_U_CMD) {
        *out = in->io.u_cmd;
        return 1;
    }
#define AOFC_FMU_GET(ref, field) \
    if (vr == (ref)) { \
        *out = in->io.tel.field; \
        return 1; \
    }
    AOFC_FMU_TELEMETRY(AOFC_FMU_GET)
#undef AOFC_FMU_GET
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    CHECK_INSTANCE(c, "fmi2GetReal");
    if (nvr > 0 && (vr == NULL || value == NULL)) return fail(in, "fmi2GetReal", "NULL array");
    for (size_t i = 0; i < nvr; ++i) {
        const double *p = real_input(in, vr[i]);
        if (p != NULL) value[i] = *p;
        else if (!real_output(in, vr[i], &value[i])) {
            say(in, fmi2Error, "logStatusError", "fmi2GetReal: no Real variable has value reference %u", vr[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    CHECK_INSTANCE(c, "fmi2SetReal");
    if (nvr > 0 && (vr == NULL || value == NULL)) return fail(in, "fmi2SetReal", "NULL array");
    for (size_t i = 0; i < nvr; ++i) {
        double *p = real_input(in, vr[i]);
        if (p == NULL) {
            say(in, fmi2Error, "logStatusError", "fmi2SetReal: value reference %u is not a Real input", vr[i]);
            return fmi2Error;
        }
        *p = value[i]; /* any value, NaN included: the core rejects the sample and says why (status) */
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    CHECK_INSTANCE(c, "fmi2GetInteger");
    if (nvr > 0 && (vr == NULL || value == NULL)) return fail(in, "fmi2GetInteger", "NULL array");
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] != AOFC_FMU_VR_STATUS) {
            say(in, fmi2Error, "logStatusError", "fmi2GetInteger: no Integer variable has value reference %u", vr[i]);
            return fmi2Error;
        }
        value[i] = (fmi2Integer)in->io.tel.status; /* 11 bits: fits */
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
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] != AOFC_FMU_VR_NN_ENGAGED) {
            say(in, fmi2Error, "logStatusError", "fmi2GetBoolean: no Boolean variable has value reference %u", vr[i]);
            return fmi2Error;
        }
        value[i] = in->io.nn_engaged;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    CHECK_INSTANCE(c, "fmi2SetBoolean");
    if (nvr > 0 && (vr == NULL || value == NULL)) return fail(in, "fmi2SetBoolean", "NULL array");
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] != AOFC_FMU_VR_NN_ENGAGED) {
            say(in, fmi2Error, "logStatusError", "fmi2SetBoolean: value reference %u is not a Boolean input", vr[i]);
            return fmi2Error;
        }
        in->io.nn_engaged = value[i] ? fmi2True : fmi2False;
    }
    return fmi2OK;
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

static fmi2Status state_into(instance_t *in, fmu_state_t *s, const char *fn) {
    memset(s, 0, sizeof *s);
    s->magic = STATE_MAGIC;
    s->bytes = (uint32_t)sizeof *s;
    memcpy(s->design_id, API(_DESIGN_ID), sizeof s->design_id);
    const int rc = API(_save)(&in->ctl, &s->ckpt);
    if (rc != API(_OK)) {
        say(in, fmi2Error, "logStatusError", "%s: the core's checkpoint failed (code %d)", fn, rc);
        return fmi2Error;
    }
    s->io = in->io;
    return fmi2OK;
}

static int state_valid(const fmu_state_t *s) {
    return s->magic == STATE_MAGIC && s->bytes == sizeof *s &&
           memcmp(s->design_id, API(_DESIGN_ID), sizeof s->design_id) == 0;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK_INSTANCE(c, "fmi2GetFMUstate");
    if (FMUstate == NULL) return fail(in, "fmi2GetFMUstate", "FMUstate is NULL");
    fmu_state_t *s = (fmu_state_t *)*FMUstate; /* non-NULL: one this FMU allocated, reused */
    if (s == NULL) {
        s = (fmu_state_t *)in->allocate_memory(1, sizeof *s);
        if (s == NULL) return fail(in, "fmi2GetFMUstate", "allocateMemory returned NULL");
    }
    const fmi2Status st = state_into(in, s, "fmi2GetFMUstate");
    if (st != fmi2OK && *FMUstate == NULL) {
        in->free_memory(s);
        return st;
    }
    *FMUstate = s;
    return st;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK_INSTANCE(c, "fmi2SetFMUstate");
    const fmu_state_t *s = (const fmu_state_t *)FMUstate;
    if (s == NULL || !state_valid(s)) return fail(in, "fmi2SetFMUstate", "not an FMU state of this FMU and design");
    const int rc = API(_restore)(&in->ctl, &s->ckpt);
    if (rc != API(_OK)) {
        say(in, fmi2Error, "logStatusError", "fmi2SetFMUstate: the core refused the checkpoint (code %d)", rc);
        return fmi2Error; /* nothing changed */
    }
    in->io = s->io;
    return fmi2OK;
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
    const fmu_state_t *s = (const fmu_state_t *)FMUstate;
    if (s == NULL || !state_valid(s)) return fail(in, "fmi2SerializeFMUstate", "not an FMU state of this FMU");
    if (serializedState == NULL || size < sizeof *s)
        return fail(in, "fmi2SerializeFMUstate", "the buffer is NULL or smaller than fmi2SerializedFMUstateSize");
    memcpy(serializedState, s, sizeof *s);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    CHECK_INSTANCE(c, "fmi2DeSerializeFMUstate");
    if (serializedState == NULL || FMUstate == NULL) return fail(in, "fmi2DeSerializeFMUstate", "NULL pointer");
    fmu_state_t tmp;
    if (size != sizeof tmp) return fail(in, "fmi2DeSerializeFMUstate", "the size is not this FMU's state size");
    memcpy(&tmp, serializedState, sizeof tmp);
    if (!state_valid(&tmp))
        return fail(in, "fmi2DeSerializeFMUstate", "not a state of this FMU (layout or design id differs)");
    fmu_state_t *s = (fmu_state_t *)*FMUstate;
    if (s == NULL) {
        s = (fmu_state_t *)in->allocate_memory(1, sizeof *s);
        if (s == NULL) return fail(in, "fmi2DeSerializeFMUstate", "allocateMemory returned NULL");
    }
    *s = tmp; /* the checkpoint's values are checked by the core in fmi2SetFMUstate */
    *FMUstate = s;
    return fmi2OK;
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
    /* One controller sample per step; the tolerance is the one aofc_rt.sim.run allows plant.dt. */
    if (!(fabs(communicationStepSize - AOFC_FMU_DT) <= 1e-9 * AOFC_FMU_DT)) {
        say(in, fmi2Error, "logStatusError",
            "fmi2DoStep: communicationStepSize %.17g s is not the design's sample time %.17g s "
            "(one step per sample, canHandleVariableCommunicationStepSize=false)",
            communicationStepSize, AOFC_FMU_DT);
        return fmi2Error; /* nothing changed */
    }
    io_t *io = &in->io;
    if (io->nn_engaged != io->nn_applied) {
        API(_engage)(&in->ctl, io->nn_engaged ? 1 : 0);
        io->nn_applied = io->nn_engaged;
    }
    io->u_cmd = API(_step)(&in->ctl, io->y_com, io->y, io->ybar);
    API(_telemetry)(&in->ctl, &io->tel);
    io->time = currentCommunicationPoint + communicationStepSize;
    if ((io->tel.status & API(_STATUS_REJECTED)) != 0u)
        say(in, fmi2Warning, "logStatusWarning", "fmi2DoStep: t = %.17g s, sample rejected (status 0x%X)",
            currentCommunicationPoint, (unsigned)io->tel.status);
    return fmi2OK;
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
