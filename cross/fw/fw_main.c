/* Bare-metal replay: the embedded golden traces (cross/traces.py header) replayed through
 * cross/replay.c; each output record's FNV-1a 64 digest checked against x86's, and every record
 * also written to the host over semihosting (compared byte for byte by cross/cross.mk). Then the
 * measurements for docs/deploy.md: instructions per step (SysTick under qemu -icount shift=0,
 * calibrated on a loop of known length) and the stack of each call (painted), on the paper trace
 * and on every stress stream. Exit status: 0 all equal, 1 a mismatch, 2 a replay error, 3 a fault. */
#include <stdint.h>
#include <string.h>

#include "replay.h"
#include "measure.h"
#include "semihost.h"
#include CROSS_GOLDEN /* paper_trace, paper_golden, random_trace, random_golden */
#include CROSS_STRESS /* the other stress inputs, CROSS_STREAMS (cross/traces.py stress-header) */

/* cross/fw/timing.c, compiled once per design the streams run on. */
#define DECLARE_TIMING(stream, input, api) void cross_time_##api(const uint8_t *trace, size_t len, cross_timing *out);
CROSS_STREAMS(DECLARE_TIMING)

extern const uint32_t cross_sizeof_controller; /* fw/sizes.cpp */
static API(t) controller; /* caller-owned, in .bss as a flight program would hold it */

typedef struct {
    const uint64_t *golden;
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
    if (index >= k->n || fnv1a64(rec, nbytes) != k->golden[index]) {
        if (k->first_bad < 0) k->first_bad = (int32_t)index;
        ++k->bad;
    }
    if (k->fill + nbytes > sizeof k->buf) flush(k);
    memcpy(k->buf + k->fill, rec, nbytes);
    k->fill += nbytes;
}

static check_t chk;

static int replay(const char *name, const uint32_t *trace, uint32_t trace_words, const uint64_t *golden,
                  uint32_t n_golden, const char *out_path) {
    chk.golden = golden;
    chk.n = n_golden;
    chk.bad = 0;
    chk.first_bad = -1;
    chk.fill = 0;
    chk.fd = sh_open_write(out_path);
    const int32_t n = cross_trace_records((const uint8_t *)trace, trace_words * 4u);
    uint8_t header[24];
    cross_output_header(n < 0 ? 0u : (uint32_t)n, header);
    if (chk.fd >= 0) sh_write(chk.fd, header, sizeof header);
    const int32_t done = cross_replay(&controller, (const uint8_t *)trace, trace_words * 4u, sink, &chk);
    flush(&chk);
    if (chk.fd >= 0) sh_close(chk.fd);
    sh_puts("aofc-fw: ");
    sh_puts(name);
    if (done < 0 || (uint32_t)done != n_golden || chk.fd == -2) {
        sh_puts(" ERROR replay or host file\n");
        return 2;
    }
    if (chk.bad) {
        sh_kv(" FAIL records differing from x86:", chk.bad);
        sh_kv("aofc-fw: first mismatch at record", (uint32_t)chk.first_bad);
        return 1;
    }
    sh_kv(" PASS records equal to x86 (FNV-1a 64 of each):", (uint32_t)done);
    return 0;
}

/* 2 n + 2 instructions (mov, then subs/bne n times, the last bne not taken, then the loop exit). */
__attribute__((noinline)) static uint32_t calibration_ticks(uint32_t n) {
    const uint32_t t0 = SYST_CVR;
    __asm__ volatile(
        "1: subs %0, %0, #1\n"
        "   bne 1b\n"
        : "+r"(n)
        :
        : "cc");
    return ticks_since(t0);
}

/* Per call kind: the deepest stack seen (paint() runs in this frame). */
static uint32_t stack_init, stack_step, stack_save, stack_restore, stack_other;
static API(checkpoint_t) ck;

__attribute__((noinline)) static void measure_stack(const uint32_t *trace, uint32_t words) {
    const uint8_t *t = (const uint8_t *)trace;
    const int32_t n = cross_trace_records(t, words * 4u);
    volatile uint32_t *sp = paint();
    (void)API(init)(&controller);
    uint32_t u = used(sp);
    if (u > stack_init) stack_init = u;
    for (int32_t k = 0; k < n; ++k) {
        cross_input in;
        cross_read_input(t, (uint32_t)k, &in);
        sp = paint();
        uint32_t *slot = &stack_other;
        switch (in.op) {
            case CROSS_STEP: (void)API(step)(&controller, in.y_com, in.y, in.ybar); slot = &stack_step; break;
            case CROSS_SAVE: (void)API(save)(&controller, &ck); slot = &stack_save; break;
            case CROSS_RESTORE:
            case CROSS_RESTORE_MOD: (void)API(restore)(&controller, &ck); slot = &stack_restore; break;
            case CROSS_ENGAGE: API(engage)(&controller, (int)in.arg); break;
            default: API(reset)(&controller); break;
        }
        u = used(sp);
        if (u > *slot) *slot = u;
    }
}

/* Steps of the paper trace, timed one by one and as a whole (the loop timed around a call that
 * does nothing, subtracted). */
static cross_real sink_u;
__attribute__((noinline)) static cross_real no_step(API(t) *c, cross_real a, cross_real b, const cross_real *yb) {
    (void)c;
    __asm__ volatile("" ::: "memory");
    return a + b + yb[0];
}

typedef cross_real (*step_fn)(API(t) *, cross_real, cross_real, const cross_real *);

__attribute__((noinline)) static uint32_t time_steps(step_fn f, const uint32_t *trace, uint32_t words,
                                                     uint32_t *max_ticks, uint32_t *steps) {
    const uint8_t *t = (const uint8_t *)trace;
    const int32_t n = cross_trace_records(t, words * 4u);
    (void)API(init)(&controller);
    *max_ticks = 0;
    *steps = 0;
    uint32_t total = 0;
    for (int32_t k = 0; k < n; ++k) {
        cross_input in;
        cross_read_input(t, (uint32_t)k, &in);
        if (in.op != CROSS_STEP) continue;
        const uint32_t t0 = SYST_CVR;
        sink_u = f(&controller, in.y_com, in.y, in.ybar);
        const uint32_t d = ticks_since(t0);
        total += d;
        if (d > *max_ticks) *max_ticks = d;
        ++*steps;
    }
    return total;
}

/* Every stress stream, each step timed and its stack painted: the worst cases bound the step. */
typedef struct {
    const char *name;
    const uint32_t *trace;
    uint32_t bytes;
    void (*run)(const uint8_t *, size_t, cross_timing *);
} stream_t;
#define STREAM(stream, input, api) {#stream, input##_trace, (uint32_t)sizeof input##_trace, cross_time_##api},
static const stream_t streams[] = {CROSS_STREAMS(STREAM)};

static int time_streams(void) {
    int rc = 0;
    for (uint32_t i = 0; i < sizeof streams / sizeof streams[0]; ++i) {
        cross_timing r;
        streams[i].run((const uint8_t *)streams[i].trace, streams[i].bytes, &r);
        sh_puts("aofc-fw: stream ");
        sh_puts(streams[i].name);
        if (r.error != 0 || r.steps == 0) {
            sh_puts(" ERROR the trace does not fit this build\n");
            rc = 2;
            continue;
        }
        static const char *const keys[] = {" steps", " ticks", " max ticks", " max at record", " max stack"};
        const uint32_t values[] = {r.steps, r.ticks, r.max_ticks, r.max_index, r.max_stack};
        for (uint32_t k = 0; k < 5u; ++k) {
            if (k) {
                sh_puts("aofc-fw: stream ");
                sh_puts(streams[i].name);
            }
            sh_kv(keys[k], values[k]);
        }
    }
    return rc;
}

int main(void) {
    int rc = replay("paper", paper_trace, sizeof paper_trace / 4u, paper_golden,
                    sizeof paper_golden / sizeof paper_golden[0], "paper.out");
    const int rc2 = replay("random", random_trace, sizeof random_trace / 4u, random_golden,
                           sizeof random_golden / sizeof random_golden[0], "random.out");
    if (rc2 > rc) rc = rc2;

    sh_kv("aofc-fw: sizeof(NAME_t)", (uint32_t)sizeof(API(t)));
    sh_kv("aofc-fw: sizeof(NAME_checkpoint_t)", (uint32_t)sizeof(API(checkpoint_t)));
    sh_kv("aofc-fw: sizeof(aofc::Controller)", cross_sizeof_controller);

    measure_stack(paper_trace, sizeof paper_trace / 4u);
    measure_stack(random_trace, sizeof random_trace / 4u);
    sh_kv("aofc-fw: stack bytes init", stack_init);
    sh_kv("aofc-fw: stack bytes step", stack_step);
    sh_kv("aofc-fw: stack bytes save", stack_save);
    sh_kv("aofc-fw: stack bytes restore", stack_restore);
    sh_kv("aofc-fw: stack bytes engage/reset", stack_other);

    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0;
    SYST_CSR = 5u; /* enabled, processor clock, no interrupt */
    const uint32_t cal_n = 1000000u;
    sh_kv("aofc-fw: calibration instructions", 2u * cal_n + 2u);
    sh_kv("aofc-fw: calibration ticks", calibration_ticks(cal_n));
    uint32_t max_ticks, steps, max0, steps0;
    const uint32_t ticks = time_steps(API(step), paper_trace, sizeof paper_trace / 4u, &max_ticks, &steps);
    const uint32_t ticks0 = time_steps(no_step, paper_trace, sizeof paper_trace / 4u, &max0, &steps0);
    sh_kv("aofc-fw: timed steps", steps);
    sh_kv("aofc-fw: ticks of the steps", ticks);
    sh_kv("aofc-fw: ticks of the empty calls", ticks0);
    sh_kv("aofc-fw: max ticks of one step", max_ticks);
    sh_kv("aofc-fw: max ticks of one empty call", max0);
    const int rc3 = time_streams();
    if (rc3 > rc) rc = rc3;
    sh_kv("aofc-fw: status", (uint32_t)rc);
    return rc;
}
