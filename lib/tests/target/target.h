/* What the bare-metal test programs' start-up code (startup.c) offers. */
#ifndef SVSDP_TARGET_H
#define SVSDP_TARGET_H

/* Ends the program: QEMU exits with `code` (semihosting SYS_EXIT_EXTENDED,
 * reason ADP_Stopped_ApplicationExit). Flushes stdout and stderr first. */
void target_exit(int code) __attribute__((noreturn));

#endif
