/* See replay.h. Records are laid out field by field with memcpy: no padding, no alignment, the
 * same bytes on every little-endian target. */
#include "replay.h"

#include <stddef.h>
#include <string.h>

#define N_YBAR API(N_YBAR)
#define IN_BYTES (8u + sizeof(cross_real) * (2u + N_YBAR))
/* NAME_checkpoint_t is reals, then two int32: its bytes have no padding, so they are the record's
 * checkpoint field as they are. */
#define CK_BYTES sizeof(API(checkpoint_t))
_Static_assert(offsetof(API(checkpoint_t), nn_spacing) % sizeof(cross_real) == 0 &&
                   CK_BYTES == offsetof(API(checkpoint_t), nn_spacing) + 8u,
               "NAME_checkpoint_t: reals then two int32, no padding");
#define OUT_BYTES (16u + sizeof(cross_real) * 13u + CK_BYTES)

/* RESTORE_MOD's edits (cross/traces.py MOD_*): one value of a saved checkpoint. */
static void modify(API(checkpoint_t) *k, uint32_t field, cross_real v) {
    if (field == 0) k->W[0] = v;
    else if (field == 1) k->x_rm[0] = v;
    else k->nn_on = v;
}

uint32_t cross_record_bytes(void) { return (uint32_t)OUT_BYTES; }

static uint32_t get_u32(const uint8_t *p) {
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

int32_t cross_trace_records(const uint8_t *trace, size_t len) {
    if (len < 24 || memcmp(trace, "AOFCTRC1", 8) != 0) return -1;
    if (get_u32(trace + 8) != sizeof(cross_real) || get_u32(trace + 12) != N_YBAR) return -1;
    const uint32_t n = get_u32(trace + 16);
    if (len < 24u + (size_t)n * IN_BYTES) return -1;
    return (int32_t)n;
}

void cross_output_header(uint32_t n, uint8_t out[24]) {
    const uint32_t h[4] = {(uint32_t)sizeof(cross_real), n, (uint32_t)OUT_BYTES, 0};
    memcpy(out, "AOFCOUT1", 8);
    memcpy(out + 8, h, 16);
}

void cross_read_input(const uint8_t *trace, uint32_t index, cross_input *in) {
    const uint8_t *p = trace + 24 + (size_t)index * IN_BYTES;
    in->op = get_u32(p);
    in->arg = get_u32(p + 4);
    memcpy(&in->y_com, p + 8, sizeof(cross_real));
    memcpy(&in->y, p + 8 + sizeof(cross_real), sizeof(cross_real));
    memcpy(in->ybar, p + 8 + 2 * sizeof(cross_real), sizeof(cross_real) * N_YBAR);
}

/* Static: the checkpoints are the largest objects here and a firmware stack is small. */
static API(checkpoint_t) slots[CROSS_SLOTS], scratch;
static uint8_t record[OUT_BYTES];

int32_t cross_replay(API(t) *c, const uint8_t *trace, size_t len, cross_sink sink, void *ctx) {
    const int32_t n = cross_trace_records(trace, len);
    if (n < 0) return -1;
    if (API(init)(c) != 0) return -2;
    memset(slots, 0, sizeof slots);
    for (uint32_t k = 0; k < (uint32_t)n; ++k) {
        cross_input in;
        cross_read_input(trace, k, &in);
        int32_t rc = 0;
        cross_real u = 0;
        switch (in.op) {
            case CROSS_STEP: u = API(step)(c, in.y_com, in.y, in.ybar); break;
            case CROSS_ENGAGE: API(engage)(c, (int)in.arg); break;
            case CROSS_SAVE: rc = API(save)(c, &slots[in.arg % CROSS_SLOTS]); break;
            case CROSS_RESTORE: rc = API(restore)(c, &slots[in.arg % CROSS_SLOTS]); break;
            case CROSS_RESET: API(reset)(c); break;
            case CROSS_RESTORE_MOD:
                scratch = slots[(in.arg & 0xFFu) % CROSS_SLOTS];
                modify(&scratch, in.arg >> 8, in.y_com);
                rc = API(restore)(c, &scratch);
                break;
            default: return -1;
        }
        API(telemetry_t) t;
        API(telemetry)(c, &t);
        const uint32_t status = API(status)(c);
        const cross_real tel[13] = {u,       t.e,    t.v_rm,    t.v_dc,  t.v_ad,      t.v,  t.v_h,
                                    t.u_cmd, t.u_hat, t.y_rm, t.nn_gain, t.Delta_h_hat, t.eps};
        memcpy(record, &in.op, 4);
        memcpy(record + 4, &rc, 4);
        memcpy(record + 8, &status, 4);
        memcpy(record + 12, &t.status, 4);
        memcpy(record + 16, tel, sizeof tel);
        if (API(save)(c, &scratch) != 0) return -3;
        memcpy(record + 16 + sizeof tel, &scratch, CK_BYTES);
        sink(ctx, k, record, (uint32_t)OUT_BYTES);
    }
    return n;
}
