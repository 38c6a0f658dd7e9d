/* Bare-metal replay of the channels' trace (cross/traces.py write-channels) through
 * cross/replay_multi.c, as fw_main.c replays one channel's: each output record's FNV-1a 64 digest
 * checked against x86's, every record also written to the host over semihosting (compared byte
 * for byte by cross/cross.mk). Then sizeof and the painted stack of NAME_step and NAME_restore (its
 * spare controller is on the stack) for docs/deploy.md. Exit status: 0 all equal, 1 a mismatch,
 * 2 a replay error, 3 a fault. */
#include <stdint.h>
#include <string.h>

#include "replay_multi.h"
#include "measure.h"
#include "semihost.h"
#include CROSS_GOLDEN /* channels_trace, channels_golden */

static API(t) controller; /* caller-owned, in .bss as a flight program would hold it */

typedef struct {
    uint32_t n, bad;
    int32_t first_bad, fd;
    uint32_t fill;
    uint8_t buf[4096];
} check_t;

static uint64_t fnv1a64(const uint8_t *p, uint32_t n) {
    uint64_t h = 0xCBF29CE484222325ull;
    for (uint32_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001B3ull;
    return h;
}

static void flush(check_t *k) {
    if (k->fd >= 0 && k->fill && sh_write(k->fd, k->buf, k->fill) != 0) k->fd = -2;
    k->fill = 0;
}

static void sink(void *ctx, uint32_t index, const uint8_t *rec, uint32_t nbytes) {
    check_t *k = (check_t *)ctx;
    if (index >= k->n || fnv1a64(rec, nbytes) != channels_golden[index]) {
        if (k->first_bad < 0) k->first_bad = (int32_t)index;
        ++k->bad;
    }
    if (k->fill + nbytes > sizeof k->buf) flush(k);
    if (nbytes > sizeof k->buf) { /* a record larger than the buffer goes out on its own */
        if (k->fd >= 0 && sh_write(k->fd, rec, nbytes) != 0) k->fd = -2;
        return;
    }
    memcpy(k->buf + k->fill, rec, nbytes);
    k->fill += nbytes;
}

static check_t chk;

static int replay(void) {
    const uint8_t *trace = (const uint8_t *)channels_trace;
    const uint32_t len = (uint32_t)sizeof channels_trace;
    chk.n = (uint32_t)(sizeof channels_golden / sizeof channels_golden[0]);
    chk.first_bad = -1;
    chk.fd = sh_open_write("channels.out");
    const int32_t n = cross_trace_records(trace, len);
    uint8_t header[24];
    cross_output_header(n < 0 ? 0u : (uint32_t)n, header);
    if (chk.fd >= 0) sh_write(chk.fd, header, sizeof header);
    const int32_t done = cross_replay(&controller, trace, len, sink, &chk);
    flush(&chk);
    if (chk.fd >= 0) sh_close(chk.fd);
    if (done < 0 || (uint32_t)done != chk.n || chk.fd == -2) {
        sh_puts("aofc-fw: channels ERROR replay or host file\n");
        return 2;
    }
    if (chk.bad) {
        sh_kv("aofc-fw: channels FAIL records differing from x86:", chk.bad);
        sh_kv("aofc-fw: first mismatch at record", (uint32_t)chk.first_bad);
        return 1;
    }
    sh_kv("aofc-fw: channels PASS records equal to x86 (FNV-1a 64 of each):", (uint32_t)done);
    return 0;
}

/* The deepest stack of NAME_step and of NAME_restore over the trace (paint() in this frame). A
 * restore is of a checkpoint just saved, so that it runs every channel's checks and takes them. */
static uint32_t stack_step, stack_restore;
static API(checkpoint_t) ck;

__attribute__((noinline)) static void measure_stack(void) {
    const uint8_t *t = (const uint8_t *)channels_trace;
    const int32_t n = cross_trace_records(t, sizeof channels_trace);
    int failed;
    (void)API(init)(&controller, &failed);
    for (int32_t k = 0; k < n; ++k) {
        cross_input in;
        cross_real u[API(N_CHANNELS)];
        cross_read_input(t, (uint32_t)k, &in);
        volatile uint32_t *sp;
        uint32_t used_now;
        switch (in.op) {
            case CROSS_STEP:
                sp = paint();
                API(step)(&controller, in.y_com, in.y, in.ybar, u);
                used_now = used(sp);
                if (used_now > stack_step) stack_step = used_now;
                break;
            case CROSS_RESTORE:
            case CROSS_RESTORE_MOD:
                (void)API(save)(&controller, &ck);
                sp = paint();
                (void)API(restore)(&controller, &ck);
                used_now = used(sp);
                if (used_now > stack_restore) stack_restore = used_now;
                break;
            case CROSS_ENGAGE: API(engage)(&controller, (int)(in.arg & 0xFFFFu) - 0x8000, (int)(in.arg >> 16)); break;
            case CROSS_RESET: API(reset)(&controller); break;
            default: break;
        }
    }
}

int main(void) {
    const int rc = replay();
    sh_kv("aofc-fw: sizeof(NAME_t)", (uint32_t)sizeof(API(t)));
    sh_kv("aofc-fw: sizeof(NAME_checkpoint_t)", (uint32_t)sizeof(API(checkpoint_t)));
    measure_stack();
    sh_kv("aofc-fw: stack bytes step", stack_step);
    sh_kv("aofc-fw: stack bytes restore", stack_restore);
    sh_kv("aofc-fw: status", (uint32_t)rc);
    return rc;
}
