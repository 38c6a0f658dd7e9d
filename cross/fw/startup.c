/* Reset and fault handlers of the bare-metal images: FPU on, .data copied, .bss cleared, C++
 * constructors, main, then SYS_EXIT with its status. A fault exits qemu with status 3. */
#include <stdint.h>

#include "semihost.h"

extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _estack[];
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);
int main(void);

void _init(void) {}
void _fini(void) {}

__attribute__((noreturn, used)) static void reset_c(void) {
    for (uint32_t *s = _sidata, *d = _sdata; d < _edata;) *d++ = *s++;
    for (uint32_t *d = _sbss; d < _ebss;) *d++ = 0;
    for (void (**f)(void) = __init_array_start; f < __init_array_end; ++f) (*f)();
    sh_exit((uint32_t)main());
}

/* Naked: no code the compiler might place before the FPU is on (CPACR: CP10, CP11 full access). */
__attribute__((naked, noreturn)) void Reset_Handler(void) {
    __asm__ volatile(
        "ldr r0, =0xE000ED88\n"
        "ldr r1, [r0]\n"
        "orr r1, r1, #(0xF << 20)\n"
        "str r1, [r0]\n"
        "dsb\n"
        "isb\n"
        "b reset_c\n");
}

__attribute__((noreturn)) static void fault(void) {
    sh_puts("aofc-fw: FAULT\n");
    sh_exit(3);
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(uintptr_t)_estack, Reset_Handler, fault, fault, fault, fault, fault,
};
