/* fmu_common.h for an FMU of several channels: the same functions (the instance, the inputs and
   outputs, logging, the Float64 / Boolean variables, the FMU state, one step) over the N-channel C
   API that aofc_rt.c_api.generate_channels writes (NAME.h over NAME_ch0.h ... NAME_chN-1.h). The
   wrappers include it instead of fmu_common.h when aofc_fmu_config.h defines AOFC_FMU_CHANNELS;
   the macros they define are fmu_common.h's (see there).

   Channel i's variables have the value references AOFC_FMU_VR_STRIDE * (i + 1) + the single-channel
   FMU's (y_com 1, y 2, ybar_k 2 + k, nn_engaged 90, the telemetry from 100); FMI 3's time is 0. Each
   channel's bounds (for a restored state's held outputs) are aofc_fmu_config.h's _EACH arrays. A
   channel's rejected sample, engagement and status are its own, as in NAME.h. */
#ifndef AOFC_FMU_CHANNELS_H
#define AOFC_FMU_CHANNELS_H

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define AOFC_CAT_(a, b) a##b
#define AOFC_CAT(a, b) AOFC_CAT_(a, b)
#define API(x) AOFC_CAT(AOFC_FMU_NAME, x)
#define N_CH API(_N_CHANNELS)
#define N_YBAR API(_N_YBAR) /* every channel's, channel after channel */
#define YBAR_LEN (N_YBAR > 0 ? N_YBAR : 1)
#define STORAGE_ALIGN API(_ch0_STORAGE_ALIGN) /* every channel's (NAME.c checks it) */

typedef API(_t) ctl_t;
typedef API(_telemetry_t) tel_t;
typedef API(_checkpoint_t) ckpt_t;

enum phase { PH_INSTANTIATED, PH_INIT, PH_STEP, PH_TERMINATED, PH_ERROR };

/* What the FMU holds besides the controller: the inputs, the outputs of the last step and the
   NN switch as the master last set it and as it was last applied (engage acts on a change only,
   so the core's own safe state, which disengages the NN, is not undone by a held input). */
typedef struct {
    double y_com[N_CH], y[N_CH], ybar[YBAR_LEN];
    double u_cmd[N_CH];
    tel_t tel[N_CH];
    double time;
    FMU_BOOLEAN nn_engaged[N_CH], nn_applied[N_CH];
} io_t;

static const int n_ybar_of[N_CH] = API(_N_YBAR_EACH);
static const int ybar_offset_of[N_CH] = API(_YBAR_OFFSET_EACH);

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

/* An FMU state: every channel's checkpoint (NAME_save/NAME_restore) and the wrapper's io_t. */
typedef struct {
    uint32_t magic;
    uint32_t bytes;
    char design_id[16];
    ckpt_t ckpt;
    io_t io;
} fmu_state_t;

#include "fmu_log.h"

/* The instance inside raw (aligned for the controller), its name after it; NULL if not aligned
   storage of sizeof(instance_t) + STORAGE_ALIGN + strlen(name) + 1 bytes. */
static instance_t *instance_in(unsigned char *raw, const char *name) {
    const size_t align = STORAGE_ALIGN;
    instance_t *in = (instance_t *)(raw + (align - (uintptr_t)raw % align) % align);
    memset(in, 0, sizeof *in);
    in->raw = raw;
    in->name = (char *)in + sizeof *in;
    memcpy(in->name, name, strlen(name) + 1);
    return in;
}

static size_t instance_bytes(const char *name) { return sizeof(instance_t) + STORAGE_ALIGN + strlen(name) + 1; }

static void io_start(io_t *io, const ctl_t *ctl) {
    static const FMU_BOOLEAN nn_default[N_CH] = AOFC_FMU_NN_DEFAULT_EACH;
    memset(io, 0, sizeof *io);
    for (int k = 0; k < N_CH; ++k) {
        io->y_com[k] = AOFC_FMU_Y_COM_START;
        io->y[k] = AOFC_FMU_Y_START;
        io->u_cmd[k] = 0.0;
        API(_telemetry)(ctl, k, &io->tel[k]);
        io->nn_engaged[k] = io->nn_applied[k] = nn_default[k];
    }
    for (int i = 0; i < YBAR_LEN; ++i) io->ybar[i] = 0.0;
    io->time = 0.0;
}

/* The core's init and the wrapper's start values; the logged refusal names fn. */
static int instance_start(instance_t *in, const char *fn) {
    int failed = -1;
    const int rc = API(_init)(&in->ctl, &failed);
    if (rc != API(_OK)) {
        say(in, FMU_ERROR, "logStatusError", "%s: the core refused channel %d's design (code %d)", fn, failed, rc);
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

/* ---- values: the Float64 inputs and outputs, the Boolean nn_engaged, of every channel */

/* The channel of a value reference (-1: none) and its single-channel value reference in *local. */
static int channel_of(FMU_VR vr, FMU_VR *local) {
    const FMU_VR k = vr / AOFC_FMU_VR_STRIDE;
    if (k < 1u || k > (FMU_VR)N_CH) return -1;
    *local = vr % AOFC_FMU_VR_STRIDE;
    return (int)(k - 1u);
}

static double *real_input(instance_t *in, FMU_VR vr) {
    FMU_VR r;
    const int k = channel_of(vr, &r);
    if (k < 0) return NULL;
    if (r == AOFC_FMU_VR_Y_COM) return &in->io.y_com[k];
    if (r == AOFC_FMU_VR_Y) return &in->io.y[k];
    if (r >= AOFC_FMU_VR_YBAR && r < AOFC_FMU_VR_YBAR + (FMU_VR)n_ybar_of[k])
        return &in->io.ybar[ybar_offset_of[k] + (int)(r - AOFC_FMU_VR_YBAR)];
    return NULL;
}

/* with_time: FMI 3's independent variable "time" is a variable too. */
static int real_output(const instance_t *in, FMU_VR vr, int with_time, double *out) {
    if (with_time && vr == AOFC_FMU_VR_TIME) {
        *out = in->io.time;
        return 1;
    }
    FMU_VR r;
    const int k = channel_of(vr, &r);
    if (k < 0) return 0;
    if (r == AOFC_FMU_VR_U_CMD) {
        *out = in->io.u_cmd[k];
        return 1;
    }
#define AOFC_FMU_GET(ref, field) \
    if (r == (ref)) { \
        *out = in->io.tel[k].field; \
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
        *p = value[i]; /* any value, NaN included: the channel rejects the sample and says why (status) */
    }
    return FMU_OK;
}

/* The channel whose nn_engaged has value reference vr, or -1. */
static int engaged_channel(FMU_VR vr) {
    FMU_VR r;
    const int k = channel_of(vr, &r);
    return k >= 0 && r == AOFC_FMU_VR_NN_ENGAGED ? k : -1;
}

static FMU_STATUS get_booleans(instance_t *in, const char *fn, const FMU_VR vr[], size_t nvr, FMU_BOOLEAN value[]) {
    for (size_t i = 0; i < nvr; ++i) {
        const int k = engaged_channel(vr[i]);
        if (k < 0) {
            say(in, FMU_ERROR, "logStatusError", "%s: no Boolean variable has value reference %u", fn, vr[i]);
            return FMU_ERROR;
        }
        value[i] = in->io.nn_engaged[k];
    }
    return FMU_OK;
}

static FMU_STATUS set_booleans(instance_t *in, const char *fn, const FMU_VR vr[], size_t nvr,
                               const FMU_BOOLEAN value[]) {
    for (size_t i = 0; i < nvr; ++i) {
        if (engaged_channel(vr[i]) < 0) {
            say(in, FMU_ERROR, "logStatusError", "%s: value reference %u is not a Boolean input", fn, vr[i]);
            return FMU_ERROR;
        }
    }
    for (size_t i = 0; i < nvr; ++i) in->io.nn_engaged[engaged_channel(vr[i])] = value[i] ? FMU_TRUE : FMU_FALSE;
    return FMU_OK;
}

/* The channel whose status word (the Integer or UInt32 output) has value reference vr, or -1. */
static int status_channel(FMU_VR vr) {
    FMU_VR r;
    const int k = channel_of(vr, &r);
    return k >= 0 && r == AOFC_FMU_VR_STATUS ? k : -1;
}

static int status_vr(instance_t *in, const char *fn, const char *type, FMU_VR vr) {
    if (status_channel(vr) >= 0) return 1;
    say(in, FMU_ERROR, "logStatusError", "%s: no %s variable has value reference %u", fn, type, vr);
    return 0;
}
#define FMU_STATUS_OF(in, vr) ((in)->io.tel[status_channel(vr)].status) /* vr: one status_vr accepted */

_Static_assert(sizeof(FMU_BOOLEAN_BYTES) == sizeof(FMU_BOOLEAN), "FMU_BOOLEAN_BYTES");

/* ---- FMU state: every channel's checkpoint and the wrapper's io_t */

#include "fmu_state.h"

/* Why a state's inputs, held outputs, time and NN switches cannot be restored ("field: condition",
   *channel the channel, -1 for the time), or NULL: fmu_common.h's checks, each channel against its
   own design's bounds and its own checkpoint's last valid command. */
static const char *io_refusal(const fmu_state_t *s, int *channel) {
    static const double y_rm_max[N_CH] = AOFC_FMU_Y_RM_MAX_EACH, e_max[N_CH] = AOFC_FMU_E_MAX_EACH;
    static const double v_max[N_CH] = AOFC_FMU_V_MAX_EACH, u_hat_max[N_CH] = AOFC_FMU_U_HAT_MAX_EACH;
    static const double hedge_gain[N_CH] = AOFC_FMU_HEDGE_GAIN_EACH;
    static const int hedge[N_CH] = AOFC_FMU_HEDGE_EACH, filtered[N_CH] = AOFC_FMU_FILTERED_EACH;
    static const int composite[N_CH] = AOFC_FMU_COMPOSITE_EACH;
    const io_t *io = &s->io;
    const double u_last[N_CH] = AOFC_FMU_U_LAST_EACH(&s->ckpt);
    *channel = -1;
    if (!isfinite(io->time)) return "time: must be finite";
    for (int k = 0; k < N_CH; ++k) {
        const tel_t *t = &io->tel[k];
        *channel = k;
        if (!isfinite(io->u_cmd[k])) return "u_cmd: must be finite";
#define AOFC_FMU_FINITE(ref, field) \
    if (!isfinite(t->field)) return #field ": must be finite";
        AOFC_FMU_TELEMETRY(AOFC_FMU_FINITE)
#undef AOFC_FMU_FINITE
        if (!isfinite(t->u_cmd)) return "telemetry u_cmd: must be finite";
        if (!same_bits(io->u_cmd[k], u_last[k])) return "u_cmd: must be the checkpoint's u_last (the last valid command)";
        if (!same_bits(t->u_cmd, u_last[k])) return "telemetry u_cmd: must be the checkpoint's u_last";
        if (!(fabs(t->e) <= e_max[k])) return "e: beyond what a step computes";
        if (!(fabs(t->v) <= v_max[k])) return "v: beyond the bound of an accepted step";
        if (!(t->v == t->v_rm + t->v_dc - t->v_ad)) return "v: must be v_rm + v_dc - v_ad";
        if (!(t->v_h == (hedge[k] ? hedge_gain[k] * (t->u_cmd - t->u_hat) : 0.0)))
            return "v_h: must be the hedge of u_cmd and u_hat";
        if (!(fabs(t->u_hat) <= u_hat_max[k])) return "u_hat: beyond the actuator position limit";
        if (!(fabs(t->y_rm) <= y_rm_max[k])) return "y_rm: beyond the reference model's bound";
        if (!(t->nn_gain >= 0.0 && t->nn_gain <= 1.0)) return "nn_gain: must be in [0, 1]";
        if (!filtered[k] && t->Delta_h_hat != 0.0) return "Delta_h_hat: must be 0 (the design has no filter)";
        if (!composite[k] && t->eps != 0.0) return "eps: must be 0 (the design's law is not the composite one)";
        if ((t->status & ~AOFC_FMU_STATUS_BITS) != 0u) return "status: unknown bits";
        if ((t->status & AOFC_FMU_STATUS_NOT_INITIALISED) != 0u) return "status: NOT_INITIALISED on an initialised FMU";
        if (!boolean_valid(&io->nn_engaged[k])) return "nn_engaged: must be 0 or 1";
        if (!boolean_valid(&io->nn_applied[k])) return "nn_applied: must be 0 or 1";
    }
    *channel = -1;
    return NULL;
}

static void say_refused(instance_t *in, const char *fn, const char *why, int channel) {
    if (channel < 0) say(in, FMU_ERROR, "logStatusError", "%s: state refused, %s", fn, why);
    else say(in, FMU_ERROR, "logStatusError", "%s: state refused, channel %d: %s", fn, channel, why);
}

static FMU_STATUS set_state(instance_t *in, const char *fn, const void *state) {
    const fmu_state_t *s = (const fmu_state_t *)state;
    if (s == NULL || !state_valid(s)) return fail(in, fn, "not an FMU state of this FMU and designs");
    /* Before the core's restore, so that a refusal changes nothing; the memory may have been edited
       since fmiXGetFMUstate or fmiXDeSerializeFMUstate checked it. */
    int channel;
    const char *why = io_refusal(s, &channel);
    if (why != NULL) {
        say_refused(in, fn, why, channel);
        return FMU_ERROR;
    }
    const int rc = API(_restore)(&in->ctl, &s->ckpt); /* all channels or none */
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
    int channel;
    const char *why = io_refusal(&tmp, &channel);
    if (why != NULL) {
        say_refused(in, fn, why, channel);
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

/* The inputs set before it (those at t) sampled, one step of every channel (NAME_step, channel
   order), each channel's results held as its outputs over [t, t + h]; h must be the sample time of
   every channel (nothing changes otherwise). */
static FMU_STATUS do_step(instance_t *in, const char *fn, double t, double h) {
    if (!isfinite(t)) return fail(in, fn, "currentCommunicationPoint: must be finite");
    if (!(fabs(h - AOFC_FMU_DT) <= 1e-9 * AOFC_FMU_DT)) {
        say(in, FMU_ERROR, "logStatusError",
            "%s: communicationStepSize %.17g s is not the designs' sample time %.17g s "
            "(one step per sample, canHandleVariableCommunicationStepSize=false)",
            fn, h, AOFC_FMU_DT);
        return FMU_ERROR;
    }
    io_t *io = &in->io;
    for (int k = 0; k < N_CH; ++k) {
        if (io->nn_engaged[k] != io->nn_applied[k]) {
            API(_engage)(&in->ctl, k, io->nn_engaged[k] ? 1 : 0);
            io->nn_applied[k] = io->nn_engaged[k];
        }
    }
    API(_step)(&in->ctl, io->y_com, io->y, io->ybar, io->u_cmd);
    for (int k = 0; k < N_CH; ++k) {
        /* A rejected sample changes only the channel's status (as in fmu_common.h). */
        tel_t tel;
        API(_telemetry)(&in->ctl, k, &tel);
        if ((tel.status & API(_STATUS_REJECTED)) != 0u) io->tel[k].status = tel.status;
        else io->tel[k] = tel;
        if ((io->tel[k].status & API(_STATUS_REJECTED)) != 0u)
            say(in, FMU_WARNING, "logStatusWarning", "%s: t = %.17g s, channel %d: sample rejected (status 0x%X)", fn,
                t, k, (unsigned)io->tel[k].status);
    }
    io->time = t + h;
    return FMU_OK;
}

#endif
