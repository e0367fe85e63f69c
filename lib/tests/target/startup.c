/* Start-up code of the bare-metal test programs on QEMU's mps2-an386
 * (Cortex-M4F): the vector table, a reset handler that enables the FPU,
 * copies .data, clears .bss, opens the semihosting console (newlib's
 * rdimon) and calls main, and the exit through semihosting, so that QEMU's
 * exit status is main's return value. Linked with -nostartfiles (newlib's
 * own crt0 locks up the board: docs/target.md). Memory: mps2-an386.ld. */
#include <stdint.h>
#include <stdio.h>

#include "target.h"

int main(void);
void initialise_monitor_handles(void); /* newlib rdimon: opens stdin/stdout/stderr */

/* Symbols of the linker script. */
extern uint32_t __data_load__, __data_start__, __data_end__, __bss_start__, __bss_end__, __stack_top__,
    __stack_limit__;

/* The stack is painted with this at reset; at exit the words still
 * holding it tell how deep the program went (the test's report). */
#define STACK_PAINT 0xDEADBEEFu

/* ARM semihosting (ARM IHI 0057): SYS_EXIT_EXTENDED takes {reason, code}. */
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

static uint32_t semihost(uint32_t op, const void *arg) {
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

/* Bytes of the stack used since reset: from the top down to the deepest
 * word that no longer holds the paint. */
static uint32_t stack_used(void) {
    const uint32_t *w = &__stack_limit__;
    while (w < &__stack_top__ && *w == STACK_PAINT) {
        ++w;
    }
    return (uint32_t)((uintptr_t)&__stack_top__ - (uintptr_t)w);
}

void target_exit(int code) {
    printf("[  STACK   ] %lu of %lu bytes used (the program, newlib and the library)\n", (unsigned long)stack_used(),
           (unsigned long)((uintptr_t)&__stack_top__ - (uintptr_t)&__stack_limit__));
    fflush(NULL);
    const uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, (uint32_t)code};
    (void)semihost(SYS_EXIT_EXTENDED, block);
    for (;;) {
    }
}

/* Without crt0 nobody provides these; newlib's __libc_init_array calls them. */
void _init(void) {}
void _fini(void) {}

void reset_handler(void) __attribute__((noreturn));
void reset_handler(void) {
    /* CPACR (0xE000ED88): full access to CP10 and CP11, the FPU, before
     * any floating-point instruction */
    volatile uint32_t *const cpacr = (volatile uint32_t *)0xE000ED88u;
    *cpacr |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    for (uint32_t *src = &__data_load__, *dst = &__data_start__; dst < &__data_end__;) {
        *dst++ = *src++;
    }
    for (uint32_t *dst = &__bss_start__; dst < &__bss_end__;) {
        *dst++ = 0u;
    }
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (volatile uint32_t *w = &__stack_limit__; w < sp - 16;) { /* below this frame */
        *w++ = STACK_PAINT;
    }
    initialise_monitor_handles();
    target_exit(main());
}

/* Any other exception (HardFault, a bad access, an FPU instruction with
 * the FPU off) ends the run as failed instead of hanging until the timeout. */
static void fault_handler(void) {
    uint32_t ipsr;
    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    fprintf(stderr, "[  ERROR   ] exception %lu (IPSR) on the target\n", (unsigned long)(ipsr & 0x1FFu));
    target_exit(128 + (int)(ipsr & 0x1FFu));
}

/* The vector table: the initial stack pointer, then the handlers (a C
 * function pointer already has the Thumb bit set). 16 system entries and
 * the board's 32 interrupts (QEMU's mps2 AN385/AN386 num-irq). */
typedef void (*vector_t)(void);
__attribute__((section(".vectors"), used)) static const vector_t vectors[16 + 32] = {
    (vector_t)(uintptr_t)&__stack_top__, reset_handler, fault_handler, fault_handler, fault_handler,
    fault_handler, fault_handler, 0, 0, 0, 0, fault_handler, fault_handler, 0, fault_handler, fault_handler,
    fault_handler, fault_handler, fault_handler, fault_handler, fault_handler, fault_handler, fault_handler,
    fault_handler, fault_handler, fault_handler, fault_handler, fault_handler, fault_handler, fault_handler,
    fault_handler, fault_handler, fault_handler, fault_handler, fault_handler, fault_handler, fault_handler,
    fault_handler, fault_handler, fault_handler, fault_handler, fault_handler, fault_handler, fault_handler,
    fault_handler, fault_handler, fault_handler, fault_handler};
