/* The generated C API at the edges of its storage promise (tests/python/test_c_api_storage.py):
   storage aligned below NAME_STORAGE_ALIGN, storage whose magic word is absent or damaged, storage
   that holds an earlier init's bytes, and NULL pointers handed to a live controller.
   Build: gcc -std=c11 -DAOFC_NAME=NAME '-DAOFC_HEADER="NAME.h"' c_api_edges.c NAME.o
   Prints one line per failed check and exits 1, or prints "c_api_edges: ok" and exits 0. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include AOFC_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define F(x) CAT(AOFC_NAME, x)

typedef F(_t) ctl_t;
typedef F(_real) real_t;
typedef F(_checkpoint_t) checkpoint_t;
typedef F(_telemetry_t) telemetry_t;

#define NYB (F(_N_YBAR) > 0 ? F(_N_YBAR) : 1)

static int failures;
#define CHECK(cond, what)                                          \
    do {                                                           \
        if (!(cond)) {                                             \
            fprintf(stderr, "c_api_edges: failed: %s\n", what);    \
            ++failures;                                            \
        }                                                          \
    } while (0)

/* Room for a NAME_t at every offset 0..15 from a 16-byte boundary. */
static _Alignas(16) unsigned char arena[sizeof(ctl_t) + 16];
static _Alignas(16) unsigned char before[sizeof(ctl_t) + 16];
static ctl_t live, twin, copy;

static real_t drive(int k) { return (real_t)(0.2 * sin(0.05 * k)); }

static void steps(ctl_t *c, int from, int n) {
    real_t yb[NYB] = {0};
    for (int k = from; k < from + n; ++k) (void)F(_step)(c, (real_t)0.1, drive(k), yb);
}

/* Everything a caller can observe of a controller: its checkpoint, telemetry and a frame. */
static int same_controller(const ctl_t *a, const ctl_t *b) {
    checkpoint_t ka, kb;
    telemetry_t ta, tb;
    unsigned char fa[F(_FRAME_BYTES)], fb[F(_FRAME_BYTES)];
    memset(&ka, 0, sizeof ka);
    memset(&kb, 0, sizeof kb);
    memset(&ta, 0, sizeof ta);
    memset(&tb, 0, sizeof tb);
    if (F(_save)(a, &ka) != F(_OK) || F(_save)(b, &kb) != F(_OK)) return 0;
    F(_telemetry)(a, &ta);
    F(_telemetry)(b, &tb);
    if (F(_frame)(a, 1u, fa, sizeof fa) != F(_FRAME_BYTES) || F(_frame)(b, 1u, fb, sizeof fb) != F(_FRAME_BYTES))
        return 0;
    return memcmp(&ka, &kb, sizeof ka) == 0 && memcmp(&ta, &tb, sizeof ta) == 0 && memcmp(fa, fb, sizeof fa) == 0;
}

/* Storage that must be refused by every function, and left as it was. */
static void refused(ctl_t *c, int init_code, const char *what) {
    char msg[160];
    real_t yb[NYB] = {0};
    checkpoint_t k;
    telemetry_t t;
    unsigned char fr[F(_FRAME_BYTES)];
    memset(&k, 0, sizeof k);
    memset(&t, 0, sizeof t);
    const int save_code = init_code == F(_E_MISALIGNED) ? F(_E_MISALIGNED) : F(_E_NOT_INITIALISED);
    snprintf(msg, sizeof msg, "%s: step returns 0", what);
    CHECK(F(_step)(c, (real_t)0.1, (real_t)0.05, yb) == 0, msg);
    snprintf(msg, sizeof msg, "%s: status NOT_INITIALISED", what);
    CHECK(F(_status)(c) == F(_STATUS_NOT_INITIALISED), msg);
    F(_telemetry)(c, &t);
    snprintf(msg, sizeof msg, "%s: telemetry NOT_INITIALISED", what);
    CHECK(t.status == F(_STATUS_NOT_INITIALISED) && t.u_cmd == 0, msg);
    F(_engage)(c, 1);
    F(_reset)(c);
    snprintf(msg, sizeof msg, "%s: save refused", what);
    CHECK(F(_save)(c, &k) == save_code, msg);
    snprintf(msg, sizeof msg, "%s: restore refused", what);
    CHECK(F(_restore)(c, &k) == save_code, msg);
    snprintf(msg, sizeof msg, "%s: no frame", what);
    CHECK(F(_frame)(c, 0u, fr, sizeof fr) == 0, msg);
    if (init_code != F(_OK)) {
        snprintf(msg, sizeof msg, "%s: init refused with its code", what);
        CHECK(F(_init)(c) == init_code, msg);
    }
}

static void misaligned(void) {
    for (size_t off = 1; off < F(_STORAGE_ALIGN); ++off) {
        char what[64];
        snprintf(what, sizeof what, "storage at 16n + %u", (unsigned)off);
        memset(arena, 0, sizeof arena);
        ctl_t *c = (ctl_t *)(void *)(arena + off);
        refused(c, F(_E_MISALIGNED), what);
        memcpy(before, arena, sizeof arena);
        /* A live controller's bytes moved to a misaligned address: refused, not read. */
        memcpy(arena + off, &live, sizeof live);
        memcpy(before, arena, sizeof arena);
        refused(c, F(_E_MISALIGNED), what);
        CHECK(memcmp(before, arena, sizeof arena) == 0, "misaligned storage changed");
    }
    /* The same arena aligned: accepted (the refusal is the alignment, not the arena). */
    memset(arena, 0, sizeof arena);
    CHECK(F(_init)((ctl_t *)(void *)arena) == F(_OK), "aligned arena: init");
}

static void magic(void) {
    static ctl_t zero, ones, damaged;
    memset(&ones, 0xFF, sizeof ones);
    refused(&zero, F(_OK), "zeroed storage");
    refused(&ones, F(_OK), "storage of 0xFF bytes");
    for (int byte = 0; byte < 4; ++byte) {
        memcpy(&damaged, &live, sizeof live);
        ((unsigned char *)&damaged)[byte] ^= 0x20u;
        memcpy(before, &damaged, sizeof damaged);
        refused(&damaged, F(_OK), "a live controller's bytes, magic word damaged");
        CHECK(memcmp(before, &damaged, sizeof damaged) == 0, "storage with a damaged magic word changed");
    }
    /* Not detected, as NAME.h says: a byte copy of a live controller is taken for that controller. */
    memcpy(&copy, &live, sizeof live);
    CHECK(same_controller(&copy, &live), "a byte copy acts as the controller it copies");
}

static void null_on_live(void) {
    real_t yb[NYB];
    checkpoint_t k;
    telemetry_t t;
    unsigned char fr[F(_FRAME_BYTES)];
    memset(&k, 0, sizeof k);
    memset(&t, 0, sizeof t);
    CHECK(F(_init)(&twin) == F(_OK), "twin: init");
    steps(&twin, 0, 80);
    CHECK(same_controller(&live, &twin), "live and twin agree before the NULL calls");
    F(_telemetry)(&live, NULL);
    CHECK(F(_save)(&live, NULL) == F(_E_NULL_POINTER), "save(live, NULL)");
    CHECK(F(_restore)(&live, NULL) == F(_E_NULL_POINTER), "restore(live, NULL)");
    CHECK(F(_frame)(&live, 3u, NULL, sizeof fr) == 0, "frame(live, NULL buffer)");
    CHECK(F(_frame)(&live, 3u, fr, sizeof fr - 1) == 0, "frame(live, short buffer)");
    CHECK(F(_init)(NULL) == F(_E_NULL_POINTER), "init(NULL)");
    F(_engage)(NULL, 0);
    F(_reset)(NULL);
    CHECK(F(_step)(NULL, (real_t)0.1, (real_t)0.0, yb) == 0, "step(NULL)");
    CHECK(same_controller(&live, &twin), "NULL pointers next to a live controller changed it");
    /* ybar NULL on a live controller reads as NaN: the sample is rejected as the twin's NaN is. */
    for (int i = 0; i < NYB; ++i) yb[i] = (real_t)NAN;
    const real_t u_null = F(_step)(&live, (real_t)0.1, (real_t)0.02, NULL);
    const real_t u_nan = F(_step)(&twin, (real_t)0.1, (real_t)0.02, yb);
    if (F(_N_YBAR) > 0) {
        CHECK(F(_status)(&live) & F(_STATUS_BAD_YBAR), "step(live, ybar NULL): BAD_YBAR");
        CHECK(memcmp(&u_null, &u_nan, sizeof u_null) == 0, "step(live, ybar NULL) = step(ybar NaN)");
    }
    CHECK(same_controller(&live, &twin), "ybar NULL and ybar NaN leave the same controller");
    steps(&live, 80, 40);
    steps(&twin, 80, 40);
    CHECK(same_controller(&live, &twin), "live and twin agree after 40 more steps");
    F(_telemetry)(&live, &t);
    CHECK(t.status == F(_STATUS_OK) && isfinite(t.u_cmd), "live controller still flying");
}

int main(void) {
    CHECK(F(_init)(&live) == F(_OK), "init");
    steps(&live, 0, 80);
    null_on_live();
    misaligned();
    magic();
    if (failures) return 1;
    printf("c_api_edges: ok\n");
    return 0;
}
