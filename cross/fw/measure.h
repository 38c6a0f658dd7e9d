/* What the firmware measures with: SysTick on the processor clock (under qemu -icount shift=0
 * every instruction is 1 ns of virtual time, so ticks x instructions per tick counts them; the
 * scale is calibrated by fw_main.c) and a painted stack (the words below the caller's SP). */
#ifndef CROSS_FW_MEASURE_H
#define CROSS_FW_MEASURE_H

#include <stdint.h>

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

/* SysTick counts down from RVR = 2^24 - 1. */
static inline uint32_t ticks_since(uint32_t start) { return (start - SYST_CVR) & 0xFFFFFFu; }

extern uint32_t _stack_limit[];
#define PAINT 0xA5C3E10Fu
/* Inlined into the frame that makes the call, so that its SP is the callee's entry SP (nothing
 * pushed between the read and the call but the arguments, in registers). */
__attribute__((always_inline)) static inline volatile uint32_t *paint(void) {
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    volatile uint32_t *p = _stack_limit;
    while ((uintptr_t)p < sp) *p++ = PAINT;
    return (volatile uint32_t *)(uintptr_t)sp;
}
__attribute__((always_inline)) static inline uint32_t used(volatile uint32_t *sp) {
    volatile uint32_t *p = _stack_limit;
    while (p < sp && *p == PAINT) ++p;
    return (uint32_t)((uintptr_t)sp - (uintptr_t)p);
}

/* One stress stream's figures (cross/fw/timing.c). */
typedef struct {
    uint32_t steps, ticks, max_ticks, max_index, max_stack;
    int32_t error; /* 0, or -1: the trace does not fit this build */
} cross_timing;

#endif
