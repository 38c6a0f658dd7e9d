/* ARM semihosting (bkpt 0xAB), what qemu -semihosting serves: text out, host files, exit. */
#ifndef CROSS_SEMIHOST_H
#define CROSS_SEMIHOST_H
#include <stdint.h>

static inline int32_t semihost(uint32_t op, const void *arg) {
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return (int32_t)r0;
}

static inline void sh_puts(const char *s) { semihost(0x04, s); } /* SYS_WRITE0 */

static inline int32_t sh_open_write(const char *path) { /* SYS_OPEN, mode 5 = "wb" */
    uint32_t len = 0;
    while (path[len]) ++len;
    const uint32_t a[3] = {(uint32_t)(uintptr_t)path, 5u, len};
    return semihost(0x01, a);
}

static inline int32_t sh_write(int32_t fd, const void *buf, uint32_t n) { /* SYS_WRITE: bytes not written */
    const uint32_t a[3] = {(uint32_t)fd, (uint32_t)(uintptr_t)buf, n};
    return semihost(0x05, a);
}

static inline void sh_close(int32_t fd) {
    const uint32_t a[1] = {(uint32_t)fd};
    semihost(0x02, a);
}

__attribute__((noreturn)) static inline void sh_exit(uint32_t status) { /* SYS_EXIT_EXTENDED */
    const uint32_t a[2] = {0x20026u /* ADP_Stopped_ApplicationExit */, status};
    semihost(0x20, a);
    for (;;) {
    }
}

/* Decimal text of v into buf (at least 12 bytes); returns buf. */
static inline char *sh_utoa(uint32_t v, char *buf) {
    char t[12];
    int n = 0;
    do {
        t[n++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v);
    for (int i = 0; i < n; ++i) buf[i] = t[n - 1 - i];
    buf[n] = '\0';
    return buf;
}

/* "key value\n" */
static inline void sh_kv(const char *key, uint32_t v) {
    char b[12];
    sh_puts(key);
    sh_puts(" ");
    sh_puts(sh_utoa(v, b));
    sh_puts("\n");
}
#endif
