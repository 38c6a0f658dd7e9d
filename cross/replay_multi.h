/* Replays a trace of the N-channel C API (cross/traces.py, "channels") through NAME.h of several
 * channels; the same code on every target, as cross/replay.c for one channel. The interface has
 * replay.h's names, so cross/linux_main.c drives either. C99, no heap. */
#ifndef CROSS_REPLAY_MULTI_H
#define CROSS_REPLAY_MULTI_H

#include <stddef.h>
#include <stdint.h>

#include CROSS_HEADER /* the generated NAME.h of several channels, -DCROSS_NAME=NAME */

#define CROSS_CAT2(a, b) a##_##b
#define CROSS_CAT(a, b) CROSS_CAT2(a, b)
#define API(x) CROSS_CAT(CROSS_NAME, x)

typedef API(real) cross_real;

/* Operations of a trace record (cross/traces.py has the same numbers). ENGAGE: arg = (channel +
 * 0x8000) | on << 16, so channel -1 (every channel) and channels outside [0, N) fit. RESTORE_MOD:
 * arg = slot | offset << 8, the checkpoint in slot with the real at byte offset set to y_com[0]. */
enum { CROSS_STEP, CROSS_ENGAGE, CROSS_SAVE, CROSS_RESTORE, CROSS_RESET, CROSS_RESTORE_MOD };
enum { CROSS_SLOTS = 4 };

typedef void (*cross_sink)(void *ctx, uint32_t index, const uint8_t *record, uint32_t nbytes);

uint32_t cross_record_bytes(void);
/* The records of a trace, or -1 if its header does not fit this build (magic, scalar, N, n_ybar). */
int32_t cross_trace_records(const uint8_t *trace, size_t len);
void cross_output_header(uint32_t n, uint8_t out[24]);
/* Replays the trace on c (initialised here); the number of records, or -1 bad trace, -2 NAME_init
 * refused a channel, -3 NAME_save failed. */
int32_t cross_replay(API(t) *c, const uint8_t *trace, size_t len, cross_sink sink, void *ctx);

typedef struct {
    uint32_t op, arg;
    cross_real y_com[API(N_CHANNELS)], y[API(N_CHANNELS)], ybar[API(N_YBAR) > 0 ? API(N_YBAR) : 1];
} cross_input;
void cross_read_input(const uint8_t *trace, uint32_t index, cross_input *in);

#endif
