/* The FMU state's helpers both wrappers share (fmu_common.h for one channel, fmu_channels.h for
   several): taking a state, checking its header, allocating it, and the byte-level checks a
   restore makes. A fragment, included by each after its fmu_state_t, instance_t, API, say, fail
   and FMU_ALLOC are defined; not a header of its own. */

static FMU_STATUS state_into(instance_t *in, fmu_state_t *s, const char *fn) {
    memset(s, 0, sizeof *s);
    s->magic = FMU_STATE_MAGIC;
    s->bytes = (uint32_t)sizeof *s;
    memcpy(s->design_id, API(_DESIGN_ID), sizeof s->design_id);
    const int rc = API(_save)(&in->ctl, &s->ckpt);
    if (rc != API(_OK)) {
        say(in, FMU_ERROR, "logStatusError", "%s: the core's checkpoint failed (code %d)", fn, rc);
        return FMU_ERROR;
    }
    s->io = in->io;
    return FMU_OK;
}

static int state_valid(const fmu_state_t *s) {
    return s->magic == FMU_STATE_MAGIC && s->bytes == sizeof *s &&
           memcmp(s->design_id, API(_DESIGN_ID), sizeof s->design_id) == 0;
}

/* The two helpers that allocate are always inlined: every allocation then sits in the standard's
   function that asked for it (tests/python/test_fmu.py checks where each calloc comes from). */
#define FMU_ALLOCATES static inline __attribute__((always_inline))

/* fmiXGetFMUstate: *state non-NULL is one this FMU allocated, reused; the null message names the
   argument as the standard spells it. */
FMU_ALLOCATES FMU_STATUS get_state(instance_t *in, const char *fn, void **state, const char *null_message) {
    if (state == NULL) return fail(in, fn, null_message);
    fmu_state_t *s = (fmu_state_t *)*state;
    if (s == NULL) {
        s = (fmu_state_t *)FMU_ALLOC(in, sizeof *s); /* freed in fmiXFreeFMUstate */
        if (s == NULL) return fail(in, fn, FMU_NO_MEMORY);
    }
    const FMU_STATUS st = state_into(in, s, fn);
    if (st != FMU_OK && *state == NULL) {
        FMU_FREE(in, s);
        return st;
    }
    *state = s;
    return st;
}

/* A Boolean as stored: 0 or 1, read as bytes (a C bool holding another value may not be loaded). */
static int boolean_valid(const FMU_BOOLEAN *b) {
    FMU_BOOLEAN_BYTES v;
    memcpy(&v, b, sizeof v);
    return v == 0 || v == 1;
}

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }
