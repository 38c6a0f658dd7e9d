/* Replays a recorded input stream through the generated C API (tests/python/test_export.py).
   Build: gcc -std=c11 -Wall -Wextra -Werror -DAOFC_NAME=NAME '-DAOFC_HEADER="NAME.h"' replay.c NAME.o
   Usage: replay INPUT OUTPUT. INPUT: records (native byte order) of a uint32 op and its payload:
     1 STEP y_com y ybar[N_YBAR] (doubles, converted to NAME_real)   2 ENGAGE int32 on
     3 SAVE (into a slot)   4 RESTORE the slot   5 RESTORE raw NAME_checkpoint_t bytes   6 RESET
   OUTPUT: uint32 sizeof checkpoint, telemetry, real, STORAGE_BYTES and the controller (probe.cpp,
   linked with -DAOFC_PROBE; else 0); then per STEP the command
   (double), the status, the raw NAME_telemetry_t, the frame's length and bytes (seq = step
   number); per SAVE an int32 code and the raw NAME_checkpoint_t; per RESTORE an int32 code.
   Before the stream it checks the API's guards (NULL pointers, storage init never saw, a short
   frame buffer) and exits 3 if one fails. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include AOFC_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define F(x) CAT(AOFC_NAME, x)

typedef F(_t) ctl_t;
typedef F(_real) real_t;
typedef F(_checkpoint_t) checkpoint_t;
typedef F(_telemetry_t) telemetry_t;

#ifdef AOFC_PROBE
unsigned long aofc_probe_controller_bytes(void);
#else
static unsigned long aofc_probe_controller_bytes(void) { return 0; }
#endif

static ctl_t ctl, never_init; /* static storage: zero, as a flight program's .bss */
static checkpoint_t slot, data;

static int fail(const char *what) {
    fprintf(stderr, "replay: guard failed: %s\n", what);
    return 3;
}

static int guards(void) {
    real_t ybar[F(_N_YBAR) + 1] = {0};
    telemetry_t t;
    checkpoint_t k;
    unsigned char frame[F(_FRAME_BYTES)];
    if (F(_init)(NULL) != F(_E_NULL_POINTER)) return fail("init(NULL)");
    if (F(_step)(NULL, 0, 0, ybar) != 0) return fail("step(NULL)");
    if (F(_status)(NULL) != F(_STATUS_NOT_INITIALISED)) return fail("status(NULL)");
    F(_telemetry)(NULL, &t);
    if (t.status != F(_STATUS_NOT_INITIALISED)) return fail("telemetry(NULL)");
    F(_telemetry)(&ctl, NULL);
    F(_engage)(NULL, 1);
    F(_reset)(NULL);
    if (F(_save)(NULL, &k) != F(_E_NULL_POINTER) || F(_save)(&ctl, NULL) != F(_E_NULL_POINTER)) return fail("save(NULL)");
    if (F(_restore)(NULL, &k) != F(_E_NULL_POINTER) || F(_restore)(&ctl, NULL) != F(_E_NULL_POINTER))
        return fail("restore(NULL)");
    if (F(_frame)(NULL, 0, frame, sizeof frame) != 0) return fail("frame(NULL)");
    /* Storage init never saw: refused without being read as a controller. */
    if (F(_step)(&never_init, 0, 0, ybar) != 0 || F(_status)(&never_init) != F(_STATUS_NOT_INITIALISED))
        return fail("step before init");
    if (F(_save)(&never_init, &k) != F(_E_NOT_INITIALISED) || F(_restore)(&never_init, &k) != F(_E_NOT_INITIALISED))
        return fail("save/restore before init");
    if (F(_frame)(&never_init, 0, frame, sizeof frame) != 0) return fail("frame before init");
    if (F(_init)(&ctl) != F(_OK)) return fail("init");
    if (F(_frame)(&ctl, 0, frame, sizeof frame - 1) != 0 || F(_frame)(&ctl, 0, NULL, sizeof frame) != 0)
        return fail("frame into a short buffer");
    if (F(_frame)(&ctl, 0, frame, sizeof frame) != F(_FRAME_BYTES)) return fail("frame");
    return 0;
}

static void put(FILE *out, const void *p, size_t n) {
    if (fwrite(p, 1, n, out) != n) {
        fprintf(stderr, "replay: write failed\n");
        exit(2);
    }
}

static void put_u32(FILE *out, uint32_t x) { put(out, &x, sizeof x); }
static void put_i32(FILE *out, int32_t x) { put(out, &x, sizeof x); }

static int get(FILE *in, void *p, size_t n) { return fread(p, 1, n, in) == n; }

int main(int argc, char **argv) {
    FILE *in, *out;
    uint32_t op, seq = 0;
    int rc = guards();
    if (rc != 0) return rc;
    if (argc != 3) {
        fprintf(stderr, "usage: replay INPUT OUTPUT\n");
        return 2;
    }
    in = fopen(argv[1], "rb");
    out = fopen(argv[2], "wb");
    if (in == NULL || out == NULL) {
        fprintf(stderr, "replay: cannot open %s or %s\n", argv[1], argv[2]);
        return 2;
    }
    if (F(_init)(&ctl) != F(_OK)) return fail("init");
    put_u32(out, (uint32_t)sizeof(checkpoint_t));
    put_u32(out, (uint32_t)sizeof(telemetry_t));
    put_u32(out, (uint32_t)sizeof(real_t));
    put_u32(out, (uint32_t)F(_STORAGE_BYTES));
    put_u32(out, (uint32_t)aofc_probe_controller_bytes());
    while (get(in, &op, sizeof op)) {
        if (op == 1) {
            double v[2 + F(_N_YBAR)];
            real_t ybar[F(_N_YBAR) + 1];
            telemetry_t t;
            unsigned char frame[F(_FRAME_BYTES)];
            real_t u;
            size_t n;
            int i;
            if (!get(in, v, sizeof v)) return 2;
            for (i = 0; i < F(_N_YBAR); ++i) ybar[i] = (real_t)v[2 + i];
            u = F(_step)(&ctl, (real_t)v[0], (real_t)v[1], ybar);
            memset(&t, 0, sizeof t); /* padding bytes too: the file is compared byte for byte */
            F(_telemetry)(&ctl, &t);
            n = F(_frame)(&ctl, seq++, frame, sizeof frame);
            {
                double ud = (double)u;
                put(out, &ud, sizeof ud);
            }
            put_u32(out, F(_status)(&ctl));
            put(out, &t, sizeof t);
            put_u32(out, (uint32_t)n);
            put(out, frame, n);
        } else if (op == 2) {
            int32_t on;
            if (!get(in, &on, sizeof on)) return 2;
            F(_engage)(&ctl, on);
        } else if (op == 3) {
            memset(&slot, 0, sizeof slot);
            put_i32(out, F(_save)(&ctl, &slot));
            put(out, &slot, sizeof slot);
        } else if (op == 4) {
            put_i32(out, F(_restore)(&ctl, &slot));
        } else if (op == 5) {
            if (!get(in, &data, sizeof data)) return 2;
            put_i32(out, F(_restore)(&ctl, &data));
        } else if (op == 6) {
            F(_reset)(&ctl);
        } else {
            fprintf(stderr, "replay: unknown op %u\n", (unsigned)op);
            return 2;
        }
    }
    return fclose(out) == 0 ? 0 : 2;
}
