/* What the FMI 2 and FMI 3 co-simulation wrappers (fmi2_cs.c, fmi3_cs.c) share: the instance, the
   wrapper's inputs and outputs, logging, the Float64 / Boolean variables, the FMU state and one
   step. Each wrapper includes it after its fmiX_decl.h and aofc_fmu_config.h, having defined:

     FMU_FN(x)           the standard's function name as a string ("fmi2" x)
     FMU_STATUS, FMU_OK, FMU_WARNING, FMU_ERROR, FMU_BOOLEAN, FMU_TRUE, FMU_FALSE, FMU_VR
     FMU_BOOLEAN_BYTES   an integer type of FMU_BOOLEAN's size, to read a Boolean's bytes as stored
     FMU_STATE_MAGIC     the FMU state layout's version
     FMU_STATE_NAME      "FMUstate" (FMI 2) or "FMUState" (FMI 3), as the function names spell it
     FMU_INSTANCE_FIELDS the version's own members of instance_t (logger, environment, allocator)
     FMU_HAS_LOGGER(in), FMU_LOG(in, status, category, message)
     FMU_ALLOC(in, n), FMU_FREE(in, p), FMU_NO_MEMORY (the message when FMU_ALLOC gives NULL)

   Every function here is static: each wrapper is one translation unit with the standard's
   functions as its only exported symbols. */
#ifndef AOFC_FMU_COMMON_H
#define AOFC_FMU_COMMON_H

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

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
    FMU_BOOLEAN nn_engaged, nn_applied;
} io_t;

typedef struct {
    ctl_t ctl; /* first: the allocation is aligned for it */
    io_t io;
    int phase;
    FMU_BOOLEAN logging;
    FMU_INSTANCE_FIELDS
    void *raw; /* what the allocation returned (the instance is aligned inside it) */
    char *name;
    char msg[320];
} instance_t;

/* An FMU state: the core's checkpoint (NAME_save/NAME_restore) and the wrapper's io_t. */
typedef struct {
    uint32_t magic;
    uint32_t bytes;
    char design_id[16];
    ckpt_t ckpt;
    io_t io;
} fmu_state_t;

#include "fmu_log.h"

/* The instance inside raw (aligned for the controller), its name after it; NULL if not aligned
   storage of sizeof(instance_t) + API(_STORAGE_ALIGN) + strlen(name) + 1 bytes. */
static instance_t *instance_in(unsigned char *raw, const char *name) {
    const size_t align = API(_STORAGE_ALIGN);
    instance_t *in = (instance_t *)(raw + (align - (uintptr_t)raw % align) % align);
    memset(in, 0, sizeof *in);
    in->raw = raw;
    in->name = (char *)in + sizeof *in;
    memcpy(in->name, name, strlen(name) + 1);
    return in;
}

static size_t instance_bytes(const char *name) { return sizeof(instance_t) + API(_STORAGE_ALIGN) + strlen(name) + 1; }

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

/* The core's init and the wrapper's start values; the logged refusal names fn. */
static int instance_start(instance_t *in, const char *fn) {
    const int rc = API(_init)(&in->ctl);
    if (rc != API(_OK)) {
        say(in, FMU_ERROR, "logStatusError", "%s: the core refused the design (code %d)", fn, rc);
        return 0;
    }
    io_start(&in->io, &in->ctl);
    in->phase = PH_INSTANTIATED;
    return 1;
}

static FMU_STATUS instance_reset(instance_t *in) {
    API(_reset)(&in->ctl);
    io_start(&in->io, &in->ctl);
    in->phase = PH_INSTANTIATED;
    return FMU_OK;
}

/* ---- values: the Float64 inputs and outputs, the Boolean nn_engaged */

static double *real_input(instance_t *in, FMU_VR vr) {
    if (vr == AOFC_FMU_VR_Y_COM) return &in->io.y_com;
    if (vr == AOFC_FMU_VR_Y) return &in->io.y;
    if (vr >= AOFC_FMU_VR_YBAR && vr < AOFC_FMU_VR_YBAR + (FMU_VR)N_YBAR) return &in->io.ybar[vr - AOFC_FMU_VR_YBAR];
    return NULL;
}

/* with_time: FMI 3's independent variable "time" is a variable too. */
static int real_output(const instance_t *in, FMU_VR vr, int with_time, double *out) {
    if (with_time && vr == AOFC_FMU_VR_TIME) {
        *out = in->io.time;
        return 1;
    }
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

/* type: the standard's name of the Float64 type ("Real" in FMI 2); arrays checked by the caller. */
static FMU_STATUS get_reals(instance_t *in, const char *fn, const char *type, const FMU_VR vr[], size_t nvr,
                            int with_time, double value[]) {
    for (size_t i = 0; i < nvr; ++i) {
        const double *p = real_input(in, vr[i]);
        if (p != NULL) value[i] = *p;
        else if (!real_output(in, vr[i], with_time, &value[i])) {
            say(in, FMU_ERROR, "logStatusError", "%s: no %s variable has value reference %u", fn, type, vr[i]);
            return FMU_ERROR;
        }
    }
    return FMU_OK;
}

static FMU_STATUS set_reals(instance_t *in, const char *fn, const char *type, const FMU_VR vr[], size_t nvr,
                            const double value[]) {
    for (size_t i = 0; i < nvr; ++i) {
        double *p = real_input(in, vr[i]);
        if (p == NULL) {
            say(in, FMU_ERROR, "logStatusError", "%s: value reference %u is not a %s input", fn, vr[i], type);
            return FMU_ERROR;
        }
        *p = value[i]; /* any value, NaN included: the core rejects the sample and says why (status) */
    }
    return FMU_OK;
}

static FMU_STATUS get_booleans(instance_t *in, const char *fn, const FMU_VR vr[], size_t nvr, FMU_BOOLEAN value[]) {
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] != AOFC_FMU_VR_NN_ENGAGED) {
            say(in, FMU_ERROR, "logStatusError", "%s: no Boolean variable has value reference %u", fn, vr[i]);
            return FMU_ERROR;
        }
        value[i] = in->io.nn_engaged;
    }
    return FMU_OK;
}

static FMU_STATUS set_booleans(instance_t *in, const char *fn, const FMU_VR vr[], size_t nvr,
                               const FMU_BOOLEAN value[]) {
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] != AOFC_FMU_VR_NN_ENGAGED) {
            say(in, FMU_ERROR, "logStatusError", "%s: value reference %u is not a Boolean input", fn, vr[i]);
            return FMU_ERROR;
        }
        in->io.nn_engaged = value[i] ? FMU_TRUE : FMU_FALSE;
    }
    return FMU_OK;
}

/* The status word (the Integer or UInt32 output) for each value reference, else the refusal. */
#define FMU_STATUS_OF(in, vr) ((in)->io.tel.status) /* the status word of a value reference status_vr accepted */
static int status_vr(instance_t *in, const char *fn, const char *type, FMU_VR vr) {
    if (vr == AOFC_FMU_VR_STATUS) return 1;
    say(in, FMU_ERROR, "logStatusError", "%s: no %s variable has value reference %u", fn, type, vr);
    return 0;
}

_Static_assert(sizeof(FMU_BOOLEAN_BYTES) == sizeof(FMU_BOOLEAN), "FMU_BOOLEAN_BYTES");

/* ---- FMU state: the core's checkpoint and the wrapper's io_t */

#include "fmu_state.h"

/* Why a state's inputs, held outputs, time and NN switch cannot be restored ("field: condition"),
   or NULL. The held outputs must be what a step leaves: finite, u_cmd the checkpoint's last valid
   command, the telemetry within the bounds and identities of the step that computed it (v and v_h
   recomputed as the core does, -ffp-contract=off), known status bits. Inputs may hold any value. */
static const char *io_refusal(const fmu_state_t *s) {
    const io_t *io = &s->io;
    const tel_t *t = &io->tel;
    if (!isfinite(io->u_cmd)) return "u_cmd: must be finite";
#define AOFC_FMU_FINITE(ref, field) \
    if (!isfinite(t->field)) return #field ": must be finite";
    AOFC_FMU_TELEMETRY(AOFC_FMU_FINITE)
#undef AOFC_FMU_FINITE
    if (!isfinite(t->u_cmd)) return "telemetry u_cmd: must be finite";
    if (!isfinite(io->time)) return "time: must be finite";
    if (!same_bits(io->u_cmd, s->ckpt.u_last)) return "u_cmd: must be the checkpoint's u_last (the last valid command)";
    if (!same_bits(t->u_cmd, s->ckpt.u_last)) return "telemetry u_cmd: must be the checkpoint's u_last";
    if (!(fabs(t->e) <= AOFC_FMU_E_MAX)) return "e: beyond what a step computes";
    if (!(fabs(t->v) <= AOFC_FMU_V_MAX)) return "v: beyond the bound of an accepted step";
    if (!(t->v == t->v_rm + t->v_dc - t->v_ad)) return "v: must be v_rm + v_dc - v_ad";
    if (!(t->v_h == (AOFC_FMU_HEDGE ? AOFC_FMU_HEDGE_GAIN * (t->u_cmd - t->u_hat) : 0.0)))
        return "v_h: must be the hedge of u_cmd and u_hat";
    if (!(fabs(t->u_hat) <= AOFC_FMU_U_HAT_MAX)) return "u_hat: beyond the actuator position limit";
    if (!(fabs(t->y_rm) <= AOFC_FMU_Y_RM_MAX)) return "y_rm: beyond the reference model's bound";
    if (!(t->nn_gain >= 0.0 && t->nn_gain <= 1.0)) return "nn_gain: must be in [0, 1]";
    if (!AOFC_FMU_FILTERED && t->Delta_h_hat != 0.0) return "Delta_h_hat: must be 0 (the design has no filter)";
    if (!AOFC_FMU_COMPOSITE && t->eps != 0.0) return "eps: must be 0 (the design's law is not the composite one)";
    if ((t->status & ~AOFC_FMU_STATUS_BITS) != 0u) return "status: unknown bits";
    if ((t->status & AOFC_FMU_STATUS_NOT_INITIALISED) != 0u) return "status: NOT_INITIALISED on an initialised FMU";
    if (!boolean_valid(&io->nn_engaged)) return "nn_engaged: must be 0 or 1";
    if (!boolean_valid(&io->nn_applied)) return "nn_applied: must be 0 or 1";
    return NULL;
}

static FMU_STATUS set_state(instance_t *in, const char *fn, const void *state) {
    const fmu_state_t *s = (const fmu_state_t *)state;
    if (s == NULL || !state_valid(s)) return fail(in, fn, "not an FMU state of this FMU and design");
    /* Before the core's restore, so that a refusal changes nothing; the memory may have been edited
       since fmiXGetFMUstate or fmiXDeSerializeFMUstate checked it. */
    const char *why = io_refusal(s);
    if (why != NULL) {
        say(in, FMU_ERROR, "logStatusError", "%s: state refused, %s", fn, why);
        return FMU_ERROR;
    }
    const int rc = API(_restore)(&in->ctl, &s->ckpt);
    if (rc != API(_OK)) {
        say(in, FMU_ERROR, "logStatusError", "%s: the core refused the checkpoint (code %d)", fn, rc);
        return FMU_ERROR; /* nothing changed */
    }
    in->io = s->io;
    return FMU_OK;
}

static FMU_STATUS serialize_state(instance_t *in, const char *fn, const void *state, unsigned char out[], size_t size) {
    const fmu_state_t *s = (const fmu_state_t *)state;
    if (s == NULL || !state_valid(s)) return fail(in, fn, "not an FMU state of this FMU");
    if (out == NULL || size < sizeof *s)
        return fail(in, fn, "the buffer is NULL or smaller than " FMU_FN("Serialized" FMU_STATE_NAME "Size"));
    memcpy(out, s, sizeof *s);
    return FMU_OK;
}

FMU_ALLOCATES FMU_STATUS deserialize_state(instance_t *in, const char *fn, const unsigned char bytes[], size_t size,
                                           void **state) {
    if (bytes == NULL || state == NULL) return fail(in, fn, "NULL pointer");
    fmu_state_t tmp;
    if (size != sizeof tmp) return fail(in, fn, "the size is not this FMU's state size");
    memcpy(&tmp, bytes, sizeof tmp);
    if (!state_valid(&tmp)) return fail(in, fn, "not a state of this FMU (layout or design id differs)");
    const char *why = io_refusal(&tmp);
    if (why != NULL) {
        say(in, FMU_ERROR, "logStatusError", "%s: state refused, %s", fn, why);
        return FMU_ERROR;
    }
    fmu_state_t *s = (fmu_state_t *)*state;
    if (s == NULL) {
        s = (fmu_state_t *)FMU_ALLOC(in, sizeof *s); /* freed in fmiXFreeFMUstate */
        if (s == NULL) return fail(in, fn, FMU_NO_MEMORY);
    }
    *s = tmp; /* the checkpoint's values are checked by the core in fmiXSetFMUstate */
    *state = s;
    return FMU_OK;
}

/* ---- one step */

/* The inputs set before it (those at t) sampled, one controller step, its results held as the
   outputs over [t, t + h]; h must be the design's sample time (nothing changes otherwise). */
static FMU_STATUS do_step(instance_t *in, const char *fn, double t, double h) {
    /* The time is held (and in every FMU state): finite, as a restored state's must be. */
    if (!isfinite(t)) return fail(in, fn, "currentCommunicationPoint: must be finite");
    /* The tolerance is the one aofc_rt.sim.run allows plant.dt. */
    if (!(fabs(h - AOFC_FMU_DT) <= 1e-9 * AOFC_FMU_DT)) {
        say(in, FMU_ERROR, "logStatusError",
            "%s: communicationStepSize %.17g s is not the design's sample time %.17g s "
            "(one step per sample, canHandleVariableCommunicationStepSize=false)",
            fn, h, AOFC_FMU_DT);
        return FMU_ERROR;
    }
    io_t *io = &in->io;
    if (io->nn_engaged != io->nn_applied) {
        API(_engage)(&in->ctl, io->nn_engaged ? 1 : 0);
        io->nn_applied = io->nn_engaged;
    }
    io->u_cmd = API(_step)(&in->ctl, io->y_com, io->y, io->ybar);
    /* A rejected sample changes only the status (the core keeps its last step's signals): the held
       telemetry stays, which after a restore is the state's, not the core's from before it. */
    tel_t tel;
    API(_telemetry)(&in->ctl, &tel);
    if ((tel.status & API(_STATUS_REJECTED)) != 0u) io->tel.status = tel.status;
    else io->tel = tel;
    io->time = t + h;
    if ((io->tel.status & API(_STATUS_REJECTED)) != 0u)
        say(in, FMU_WARNING, "logStatusWarning", "%s: t = %.17g s, sample rejected (status 0x%X)", fn, t,
            (unsigned)io->tel.status);
    return FMU_OK;
}

#endif
