/* Replays a recorded input stream through the generated C API of several channels
   (tests/python/test_export_channels.py).
   Build: gcc -std=c99 -Wall -Wextra -Wpedantic -Werror -DAOFC_NAME=NAME '-DAOFC_HEADER="NAME.h"'
          replay_channels.c NAME.c NAME_ch0.o ... (each NAME_chI.cpp compiled with g++)
   Usage: replay_channels INPUT OUTPUT. INPUT: records (native byte order) of a uint32 op and its payload:
     1 STEP y_com[N] y[N] ybar[N_YBAR] (doubles, converted to NAME_real)
     7 STEP with NULL arrays: uint32 mask (1 y_com, 2 y, 4 ybar, 8 u NULL), then STEP's payload
     2 ENGAGE int32 channel, int32 on   3 SAVE (into the slot)   6 RESET
     4 RESTORE the slot into fresh storage (init, restore, then step that one from here on)
     5 RESTORE raw NAME_checkpoint_t bytes into the current storage
   OUTPUT: uint32 sizeof NAME_t, checkpoint, telemetry and real, N and N_YBAR; then per STEP u[N]
   (doubles; 0 for a step with NULL u) and per channel its status, raw NAME_telemetry_t, the frame's
   length and bytes (seq = step number); per SAVE an int32 code and the raw NAME_checkpoint_t; per
   op 4 the int32 init and restore codes (and the failed channel); per op 5 an int32 code.
   Before the stream it checks the API's guards (NULL pointers, misaligned storage, storage init
   never saw, channel -2 and N, a short frame buffer) and exits 3 naming the one that fails. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include AOFC_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define F(x) CAT(AOFC_NAME, x)
#define N F(_N_CHANNELS)
#define NYB F(_N_YBAR)

typedef F(_t) ctl_t;
typedef F(_real) real_t;
typedef F(_checkpoint_t) checkpoint_t;
typedef F(_telemetry_t) telemetry_t;

static ctl_t storage[2], never_init, guard; /* static storage: zero, as a flight program's .bss */
static union {
    ctl_t ctl;
    unsigned char bytes[sizeof(ctl_t) + 16];
} raw;
static checkpoint_t slot, data, k;
static const int n_ybar[N] = F(_N_YBAR_EACH);
static const int ybar_offset[N] = F(_YBAR_OFFSET_EACH);

static int fail(const char *what) {
    fprintf(stderr, "replay_channels: guard failed: %s\n", what);
    return 3;
}

/* *t as telemetry of no controller (its bytes were 0x55 before the call): status NOT_INITIALISED,
   the fields 0. */
static int zero_telemetry(const telemetry_t *t) {
    return t->status == F(_STATUS_NOT_INITIALISED) && t->e == 0 && t->v == 0 && t->u_cmd == 0 && t->u_hat == 0 &&
           t->nn_gain == 0 && t->Delta_h_hat == 0 && t->eps == 0;
}

static int guards(void) {
    real_t y_com[N], y[N], ybar[NYB + 1], u[N];
    telemetry_t t;
    unsigned char frame[F(_FRAME_BYTES)];
    ctl_t *misaligned = (ctl_t *)(void *)(raw.bytes + 8);
    int failed = 7, i, ch;
    for (i = 0; i < N; ++i) y_com[i] = y[i] = u[i] = (real_t)0;
    for (i = 0; i < N; ++i)
        if (ybar_offset[i] != (i == 0 ? 0 : ybar_offset[i - 1] + n_ybar[i - 1]) || ybar_offset[i] + n_ybar[i] > NYB)
            return fail("ybar offsets");
    for (i = 0; i <= NYB; ++i) ybar[i] = (real_t)0;
    if (F(_init)(NULL, &failed) != F(_E_NULL_POINTER) || failed != -1) return fail("init(NULL)");
    if (F(_init)(NULL, NULL) != F(_E_NULL_POINTER)) return fail("init(NULL, NULL)");
    failed = 7;
    if (F(_init)(misaligned, &failed) != F(_E_MISALIGNED) || failed != -1) return fail("init(misaligned)");
    for (i = 0; i < N; ++i) u[i] = (real_t)1;
    F(_step)(NULL, y_com, y, ybar, u);
    for (i = 0; i < N; ++i)
        if (u[i] != 0) return fail("step(NULL) gives 0");
    F(_step)(misaligned, y_com, y, ybar, u);
    F(_step)(&never_init, y_com, y, ybar, u);
    for (i = 0; i < N; ++i)
        if (u[i] != 0) return fail("step before init gives 0");
    for (ch = -2; ch <= N; ++ch) {
        if (F(_status)(NULL, ch) != F(_STATUS_NOT_INITIALISED)) return fail("status(NULL)");
        if (F(_status)(misaligned, ch) != F(_STATUS_NOT_INITIALISED)) return fail("status(misaligned)");
        if (F(_status)(&never_init, ch) != F(_STATUS_NOT_INITIALISED)) return fail("status before init");
        memset(&t, 0x55, sizeof t);
        F(_telemetry)(NULL, ch, &t);
        if (!zero_telemetry(&t)) return fail("telemetry(NULL)");
        if (F(_frame)(NULL, ch, 0, frame, sizeof frame) != 0) return fail("frame(NULL)");
        if (F(_frame)(&never_init, ch, 0, frame, sizeof frame) != 0) return fail("frame before init");
        F(_engage)(NULL, ch, 1);
    }
    F(_reset)(NULL);
    if (F(_save)(NULL, &k) != F(_E_NULL_POINTER)) return fail("save(NULL, k)");
    if (F(_save)(&guard, NULL) != F(_E_NULL_POINTER)) return fail("save(c, NULL)");
    if (F(_save)(misaligned, &k) != F(_E_MISALIGNED)) return fail("save(misaligned)");
    if (F(_save)(&never_init, &k) != F(_E_NOT_INITIALISED)) return fail("save before init");
    if (F(_restore)(NULL, &k) != F(_E_NULL_POINTER)) return fail("restore(NULL, k)");
    if (F(_restore)(&guard, NULL) != F(_E_NULL_POINTER)) return fail("restore(c, NULL)");
    if (F(_restore)(misaligned, &k) != F(_E_MISALIGNED)) return fail("restore(misaligned)");

    failed = 7;
    if (F(_init)(&guard, &failed) != F(_OK) || failed != -1) return fail("init");
    if (F(_save)(&guard, &k) != F(_OK)) return fail("save");
    if (F(_restore)(&never_init, &k) != F(_E_NOT_INITIALISED)) return fail("restore before init");
    for (ch = -2; ch <= N; ch += N + 2) { /* -2 and N: out of range */
        if (F(_status)(&guard, ch) != F(_STATUS_NOT_INITIALISED)) return fail("status(channel out of range)");
        memset(&t, 0x55, sizeof t);
        F(_telemetry)(&guard, ch, &t);
        if (!zero_telemetry(&t)) return fail("telemetry(channel out of range)");
        if (F(_frame)(&guard, ch, 0, frame, sizeof frame) != 0) return fail("frame(channel out of range)");
        F(_engage)(&guard, ch, 0); /* nothing */
    }
    for (ch = 0; ch < N; ++ch) {
        F(_telemetry)(&guard, ch, NULL);
        if (F(_frame)(&guard, ch, 0, frame, sizeof frame - 1) != 0 || F(_frame)(&guard, ch, 0, NULL, sizeof frame) != 0)
            return fail("frame into a short buffer");
        if (F(_frame)(&guard, ch, 0, frame, sizeof frame) != F(_FRAME_BYTES)) return fail("frame");
    }
    /* A NULL u: nothing stepped. A NULL y_com, y or ybar: every channel rejects the sample. */
    F(_step)(&guard, y_com, y, ybar, NULL);
    for (ch = 0; ch < N; ++ch)
        if (F(_status)(&guard, ch) != 0) return fail("step with NULL u stepped");
    F(_step)(&guard, NULL, y, ybar, u);
    for (ch = 0; ch < N; ++ch)
        if (!(F(_status)(&guard, ch) & F(_STATUS_BAD_Y_COM))) return fail("NULL y_com not rejected");
    F(_step)(&guard, y_com, NULL, ybar, u);
    for (ch = 0; ch < N; ++ch)
        if (!(F(_status)(&guard, ch) & F(_STATUS_BAD_Y))) return fail("NULL y not rejected");
    F(_step)(&guard, y_com, y, NULL, u);
    for (ch = 0; ch < N; ++ch)
        if (!(F(_status)(&guard, ch) & F(_STATUS_BAD_YBAR)) != (n_ybar[ch] == 0))
            return fail("NULL ybar: rejected where the channel has ybar, not elsewhere");
    F(_reset)(&guard);
    return 0;
}

static void put(FILE *out, const void *p, size_t n) {
    if (fwrite(p, 1, n, out) != n) {
        fprintf(stderr, "replay_channels: write failed\n");
        exit(2);
    }
}

static void put_u32(FILE *out, uint32_t x) { put(out, &x, sizeof x); }
static void put_i32(FILE *out, int32_t x) { put(out, &x, sizeof x); }

static int get(FILE *in, void *p, size_t n) { return fread(p, 1, n, in) == n; }

int main(int argc, char **argv) {
    FILE *in, *out;
    uint32_t op, seq = 0;
    int rc = guards(), cur = 0, failed;
    if (rc != 0) return rc;
    if (argc != 3) {
        fprintf(stderr, "usage: replay_channels INPUT OUTPUT\n");
        return 2;
    }
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (in == NULL || out == NULL) {
        fprintf(stderr, "replay_channels: cannot open %s or %s\n", argv[1], argv[2]);
        return 2;
    }
    if (F(_init)(&storage[0], &failed) != F(_OK)) return fail("init");
    put_u32(out, (uint32_t)sizeof(ctl_t));
    put_u32(out, (uint32_t)sizeof(checkpoint_t));
    put_u32(out, (uint32_t)sizeof(telemetry_t));
    put_u32(out, (uint32_t)sizeof(real_t));
    put_u32(out, (uint32_t)N);
    put_u32(out, (uint32_t)NYB);
    while (get(in, &op, sizeof op)) {
        if (op == 1 || op == 7) {
            uint32_t mask = 0;
            double v[2 * N + NYB];
            real_t y_com[N], y[N], ybar[NYB + 1], u[N];
            int i, ch;
            if (op == 7 && !get(in, &mask, sizeof mask)) return 2;
            if (!get(in, v, sizeof v)) return 2;
            for (i = 0; i < N; ++i) {
                y_com[i] = (real_t)v[i];
                y[i] = (real_t)v[N + i];
                u[i] = (real_t)0;
            }
            for (i = 0; i < NYB; ++i) ybar[i] = (real_t)v[2 * N + i];
            F(_step)(&storage[cur], mask & 1u ? NULL : y_com, mask & 2u ? NULL : y, mask & 4u ? NULL : ybar,
                     mask & 8u ? NULL : u);
            for (i = 0; i < N; ++i) {
                double ud = (double)u[i];
                put(out, &ud, sizeof ud);
            }
            for (ch = 0; ch < N; ++ch) {
                telemetry_t t;
                unsigned char frame[F(_FRAME_BYTES)];
                size_t n;
                memset(&t, 0, sizeof t); /* padding bytes too: the file is compared byte for byte */
                F(_telemetry)(&storage[cur], ch, &t);
                n = F(_frame)(&storage[cur], ch, seq, frame, sizeof frame);
                put_u32(out, F(_status)(&storage[cur], ch));
                put(out, &t, sizeof t);
                put_u32(out, (uint32_t)n);
                put(out, frame, n);
            }
            ++seq;
        } else if (op == 2) {
            int32_t a[2];
            if (!get(in, a, sizeof a)) return 2;
            F(_engage)(&storage[cur], a[0], a[1]);
        } else if (op == 3) {
            memset(&slot, 0, sizeof slot);
            put_i32(out, F(_save)(&storage[cur], &slot));
            put(out, &slot, sizeof slot);
        } else if (op == 4) {
            cur = 1 - cur;
            memset(&storage[cur], 0, sizeof storage[cur]);
            put_i32(out, F(_init)(&storage[cur], &failed));
            put_i32(out, failed);
            put_i32(out, F(_restore)(&storage[cur], &slot));
        } else if (op == 5) {
            if (!get(in, &data, sizeof data)) return 2;
            put_i32(out, F(_restore)(&storage[cur], &data));
        } else if (op == 6) {
            F(_reset)(&storage[cur]);
        } else {
            fprintf(stderr, "replay_channels: unknown op %u\n", (unsigned)op);
            return 2;
        }
    }
    return fclose(out) == 0 ? 0 : 2;
}
