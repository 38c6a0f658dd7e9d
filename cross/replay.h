/* Replays a trace (cross/traces.py) on one controller through the generated C API; the same code
 * on every target, so that the output records can be compared byte for byte. C99, no heap. */
#ifndef CROSS_REPLAY_H
#define CROSS_REPLAY_H

#include <stddef.h>
#include <stdint.h>

#include CROSS_HEADER /* the generated NAME.h, e.g. -DCROSS_HEADER='"r50.h"' -DCROSS_NAME=r50 */

#define CROSS_CAT2(a, b) a##_##b
#define CROSS_CAT(a, b) CROSS_CAT2(a, b)
#define API(x) CROSS_CAT(CROSS_NAME, x)

typedef API(real) cross_real;

/* Operations of a trace record (cross/traces.py has the same numbers). */
enum { CROSS_STEP, CROSS_ENGAGE, CROSS_SAVE, CROSS_RESTORE, CROSS_RESET, CROSS_RESTORE_MOD };
enum { CROSS_SLOTS = 4 };

/* Called once per output record; index counts records from 0. */
typedef void (*cross_sink)(void *ctx, uint32_t index, const uint8_t *record, uint32_t nbytes);

/* Bytes of one output record for this build's design and scalar. */
uint32_t cross_record_bytes(void);
/* The records of a trace, or -1 if its header does not fit this build (magic, scalar, n_ybar). */
int32_t cross_trace_records(const uint8_t *trace, size_t len);
/* Writes the output file's 24-byte header for n records into out. */
void cross_output_header(uint32_t n, uint8_t out[24]);
/* Replays the trace on c (initialised here); returns the number of records, or a negative value:
 * -1 bad trace, -2 NAME_init refused the parameters. */
int32_t cross_replay(API(t) *c, const uint8_t *trace, size_t len, cross_sink sink, void *ctx);

/* One trace record's fields, for programs that drive the controller themselves. */
typedef struct {
    uint32_t op, arg;
    cross_real y_com, y, ybar[API(N_YBAR)];
} cross_input;
void cross_read_input(const uint8_t *trace, uint32_t index, cross_input *in);

#endif
