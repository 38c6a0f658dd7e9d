/* See replay_multi.h. Records are laid out field by field with memcpy, as in cross/replay.c. */
#include "replay_multi.h"

#include <string.h>

#define N_CH API(N_CHANNELS)
#define N_YBAR API(N_YBAR)
#define IN_BYTES (8u + sizeof(cross_real) * (2u * N_CH + N_YBAR))
/* Each channel's NAME_chI_checkpoint_t is reals then two int32 (no padding), and NAME_checkpoint_t
 * is those one after the other: its bytes are the record's checkpoint field as they are (the x86
 * double records equal the Python reference's, which has no padding, byte for byte). */
#define CK_BYTES sizeof(API(checkpoint_t))
#define CH_BYTES (8u + sizeof(cross_real) * 13u)
#define OUT_BYTES (8u + N_CH * CH_BYTES + CK_BYTES)

uint32_t cross_record_bytes(void) { return (uint32_t)OUT_BYTES; }

static uint32_t get_u32(const uint8_t *p) {
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

int32_t cross_trace_records(const uint8_t *trace, size_t len) {
    if (len < 24 || memcmp(trace, "AOFCTRCM", 8) != 0) return -1;
    if (get_u32(trace + 8) != sizeof(cross_real) || get_u32(trace + 12) != N_CH || get_u32(trace + 16) != N_YBAR)
        return -1;
    const uint32_t n = get_u32(trace + 20);
    if (len < 24u + (size_t)n * IN_BYTES) return -1;
    return (int32_t)n;
}

void cross_output_header(uint32_t n, uint8_t out[24]) {
    const uint32_t h[4] = {(uint32_t)sizeof(cross_real), n, (uint32_t)OUT_BYTES, (uint32_t)N_CH};
    memcpy(out, "AOFCOUTM", 8);
    memcpy(out + 8, h, 16);
}

void cross_read_input(const uint8_t *trace, uint32_t index, cross_input *in) {
    const uint8_t *p = trace + 24 + (size_t)index * IN_BYTES;
    in->op = get_u32(p);
    in->arg = get_u32(p + 4);
    p += 8;
    memcpy(in->y_com, p, sizeof(cross_real) * N_CH);
    memcpy(in->y, p + sizeof(cross_real) * N_CH, sizeof(cross_real) * N_CH);
    memcpy(in->ybar, p + 2 * sizeof(cross_real) * N_CH, sizeof(cross_real) * N_YBAR);
}

/* Static: the checkpoints of every channel are the largest objects here and a firmware stack is small. */
static API(checkpoint_t) slots[CROSS_SLOTS], scratch;
static uint8_t record[OUT_BYTES];

int32_t cross_replay(API(t) *c, const uint8_t *trace, size_t len, cross_sink sink, void *ctx) {
    const int32_t n = cross_trace_records(trace, len);
    int failed;
    if (n < 0) return -1;
    if (API(init)(c, &failed) != 0) return -2;
    memset(slots, 0, sizeof slots);
    for (uint32_t k = 0; k < (uint32_t)n; ++k) {
        cross_input in;
        cross_read_input(trace, k, &in);
        int32_t rc = 0;
        cross_real u[N_CH];
        memset(u, 0, sizeof u);
        switch (in.op) {
            case CROSS_STEP: API(step)(c, in.y_com, in.y, in.ybar, u); break;
            case CROSS_ENGAGE: API(engage)(c, (int)(in.arg & 0xFFFFu) - 0x8000, (int)(in.arg >> 16)); break;
            case CROSS_SAVE: rc = API(save)(c, &slots[in.arg % CROSS_SLOTS]); break;
            case CROSS_RESTORE: rc = API(restore)(c, &slots[in.arg % CROSS_SLOTS]); break;
            case CROSS_RESET: API(reset)(c); break;
            case CROSS_RESTORE_MOD: {
                const uint32_t offset = in.arg >> 8;
                if (offset > CK_BYTES - sizeof(cross_real)) return -1;
                scratch = slots[(in.arg & 0xFFu) % CROSS_SLOTS];
                memcpy((uint8_t *)&scratch + offset, &in.y_com[0], sizeof(cross_real));
                rc = API(restore)(c, &scratch);
                break;
            }
            default: return -1;
        }
        memcpy(record, &in.op, 4);
        memcpy(record + 4, &rc, 4);
        for (int i = 0; i < N_CH; ++i) {
            API(telemetry_t) t;
            API(telemetry)(c, i, &t);
            const uint32_t status = API(status)(c, i);
            const cross_real tel[13] = {u[i],    t.e,     t.v_rm, t.v_dc,   t.v_ad,        t.v,  t.v_h,
                                        t.u_cmd, t.u_hat, t.y_rm, t.nn_gain, t.Delta_h_hat, t.eps};
            uint8_t *p = record + 8 + (size_t)i * CH_BYTES;
            memcpy(p, &status, 4);
            memcpy(p + 4, &t.status, 4);
            memcpy(p + 8, tel, sizeof tel);
        }
        if (API(save)(c, &scratch) != 0) return -3;
        memcpy(record + 8 + N_CH * CH_BYTES, &scratch, CK_BYTES);
        sink(ctx, k, record, (uint32_t)OUT_BYTES);
    }
    return n;
}
