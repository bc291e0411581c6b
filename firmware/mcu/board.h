/* The mps2-an386 board as the image uses it: semihosting output and exit, the SysTick time
 * base, and the stack's high-water mark. Implemented in startup.c. */
#ifndef PSOCAL_MCU_BOARD_H
#define PSOCAL_MCU_BOARD_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Writes a NUL-terminated string to the debugger's console (SYS_WRITE0). */
void board_write(const char* text);
/* Ends the emulation with `status` as QEMU's exit status (SYS_EXIT_EXTENDED). */
__attribute__((noreturn)) void board_exit(int status);

/* Starts SysTick on the processor clock, free running, counting its wraps. */
void board_timer_start(void);
/* SysTick ticks since board_timer_start(), 64-bit. */
uint64_t board_ticks(void);
/* Ticks taken by a loop of exactly 2 * iterations instructions (subs; bne), to convert
 * ticks into instructions under QEMU's -icount. */
uint64_t board_ticks_of_spin(uint32_t iterations);

/* Bytes of the stack ever used since reset (the stack is painted before main). */
uint32_t board_stack_used(void);
/* Bytes reserved for the stack by the linker script. */
uint32_t board_stack_size(void);

#ifdef __cplusplus
}
#endif

#endif
