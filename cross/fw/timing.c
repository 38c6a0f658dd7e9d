/* One stress stream (cross/traces.py STREAMS) timed step by step through one design's C API:
 * compiled once per design, CROSS_NAME its name, defining cross_time_NAME. Every step of the trace
 * runs with the stack below it painted and is timed in SysTick ticks; a STEP with arg 1 is a
 * lead-in, run but neither timed nor painted; every other operation runs as cross/replay.c runs it. */
#include <stddef.h>
#include <string.h>

#include "measure.h"
#include "replay.h"

#define TIME_FN CROSS_CAT(cross_time, CROSS_NAME)
#define IN_BYTES (8u + sizeof(cross_real) * (2u + API(N_YBAR)))

void TIME_FN(const uint8_t *trace, size_t len, cross_timing *out);

static API(t) controller;
static API(checkpoint_t) slots[CROSS_SLOTS], scratch;

static uint32_t get_u32(const uint8_t *p) {
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

static int32_t records(const uint8_t *trace, size_t len) {
    if (len < 24 || memcmp(trace, "AOFCTRC1", 8) != 0) return -1;
    if (get_u32(trace + 8) != sizeof(cross_real) || get_u32(trace + 12) != API(N_YBAR)) return -1;
    const uint32_t n = get_u32(trace + 16);
    return len < 24u + (size_t)n * IN_BYTES ? -1 : (int32_t)n;
}

void TIME_FN(const uint8_t *trace, size_t len, cross_timing *out) {
    memset(out, 0, sizeof *out);
    const int32_t n = records(trace, len);
    if (n < 0 || API(init)(&controller) != 0) {
        out->error = -1;
        return;
    }
    memset(slots, 0, sizeof slots);
    for (uint32_t k = 0; k < (uint32_t)n; ++k) {
        const uint8_t *p = trace + 24 + (size_t)k * IN_BYTES;
        const uint32_t op = get_u32(p), arg = get_u32(p + 4);
        cross_real y_com, y, ybar[API(N_YBAR)];
        memcpy(&y_com, p + 8, sizeof y_com);
        memcpy(&y, p + 8 + sizeof y_com, sizeof y);
        memcpy(ybar, p + 8 + 2 * sizeof y_com, sizeof ybar);
        if (op == CROSS_STEP && arg == 0u) {
            volatile uint32_t *sp = paint();
            const uint32_t t0 = SYST_CVR;
            (void)API(step)(&controller, y_com, y, ybar);
            const uint32_t d = ticks_since(t0);
            const uint32_t s = used(sp);
            out->ticks += d;
            if (d > out->max_ticks) {
                out->max_ticks = d;
                out->max_index = k;
            }
            if (s > out->max_stack) out->max_stack = s;
            ++out->steps;
            continue;
        }
        switch (op) {
            case CROSS_STEP: (void)API(step)(&controller, y_com, y, ybar); break;
            case CROSS_ENGAGE: API(engage)(&controller, (int)arg); break;
            case CROSS_SAVE: (void)API(save)(&controller, &slots[arg % CROSS_SLOTS]); break;
            case CROSS_RESTORE: (void)API(restore)(&controller, &slots[arg % CROSS_SLOTS]); break;
            case CROSS_RESET: API(reset)(&controller); break;
            case CROSS_RESTORE_MOD: /* cross/traces.py MOD_*, as cross/replay.c edits them */
                scratch = slots[(arg & 0xFFu) % CROSS_SLOTS];
                if ((arg >> 8) == 0u) scratch.W[0] = y_com;
                else if ((arg >> 8) == 1u) scratch.x_rm[0] = y_com;
                else scratch.nn_on = y_com;
                (void)API(restore)(&controller, &scratch);
                break;
            default: out->error = -1; return;
        }
    }
}
