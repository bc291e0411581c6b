/* Startup code of the Cortex-M4F image for QEMU's mps2-an386 machine (ARM MPS2 with the AN386
 * FPGA image): vector table, reset handler (FPU on, .data copied, .bss zeroed, stack painted,
 * constructors run), fault handlers, semihosting and the SysTick time base. */
#include "board.h"
#include "psocal/hal/mps2/semihosting_call.h"

#include <stddef.h>
#include <stdint.h>

/* From mps2_an386.ld. */
extern uint32_t __data_load[], __data_start[], __data_end[], __bss_start[], __bss_end[];
extern uint32_t __stack_limit[], __stack_top[];
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);

int main(void);

/* ---- Semihosting (the trap is psocal_semihosting_call). ---- */

enum {
  kSysWrite0 = 0x04,
  kSysExitExtended = 0x20,
  kAdpStoppedApplicationExit = 0x20026,
};

void board_write(const char* text) { (void)psocal_semihosting_call(kSysWrite0, text); }

void board_exit(int status) {
  const uint32_t block[2] = {kAdpStoppedApplicationExit, (uint32_t)status};
  for (;;) (void)psocal_semihosting_call(kSysExitExtended, block);
}

/* ---- SysTick: 24-bit down counter on the processor clock; its interrupt counts wraps. ---- */

#define SYST_CSR (*(volatile uint32_t*)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t*)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t*)0xE000E018u)
#define SYST_RELOAD 0x00FFFFFFu

static volatile uint32_t g_systick_wraps;

void board_timer_start(void) {
  SYST_CSR = 0;
  SYST_RVR = SYST_RELOAD;
  SYST_CVR = 0;    /* clears the counter; the next tick loads SYST_RELOAD */
  SYST_CSR = 0x5u; /* ENABLE | CLKSOURCE (processor clock) */
  while (SYST_CVR == 0u) {
  }
  g_systick_wraps = 0;
  (void)SYST_CSR;  /* clears COUNTFLAG */
  SYST_CSR = 0x7u; /* ENABLE | TICKINT | CLKSOURCE: count the wraps from here */
}

uint64_t board_ticks(void) {
  uint32_t wraps;
  uint32_t value;
  do {
    wraps = g_systick_wraps;
    value = SYST_CVR;
  } while (wraps != g_systick_wraps);
  return (uint64_t)wraps * (SYST_RELOAD + 1u) + (SYST_RELOAD - value);
}

uint64_t board_ticks_of_spin(uint32_t iterations) {
  const uint64_t start = board_ticks();
  register uint32_t r0 __asm__("r0") = iterations;
  __asm__ volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(r0)
      :
      : "cc");
  return board_ticks() - start;
}

/* Weak: an image with its own time base (the application image's SysTickClock) replaces it. */
__attribute__((weak)) void SysTick_Handler(void) { g_systick_wraps = g_systick_wraps + 1u; }

/* ---- Stack high-water mark: the stack is filled with a pattern before main. ---- */

#define STACK_PAINT 0xC5C5C5C5u

uint32_t board_stack_size(void) {
  return (uint32_t)((uintptr_t)__stack_top - (uintptr_t)__stack_limit);
}

uint32_t board_stack_used(void) {
  const uint32_t* word = __stack_limit;
  while (word < __stack_top && *word == STACK_PAINT) ++word;
  return (uint32_t)((uintptr_t)__stack_top - (uintptr_t)word);
}

/* ---- Reset and faults. ---- */

static void fault(const char* what) {
  board_write(what);
  board_exit(3);
}

void NMI_Handler(void) { fault("psocal mcu: NMI\n"); }
void HardFault_Handler(void) { fault("psocal mcu: HardFault\n"); }
void MemManage_Handler(void) { fault("psocal mcu: MemManage fault\n"); }
void BusFault_Handler(void) { fault("psocal mcu: BusFault\n"); }
void UsageFault_Handler(void) { fault("psocal mcu: UsageFault\n"); }
void Unused_Handler(void) { fault("psocal mcu: unexpected exception\n"); }

/* Runs with the FPU already enabled. Plain C from here on. */
__attribute__((noreturn, used)) void reset_continue(void) {
  uint32_t* dst = __data_start;
  const uint32_t* src = __data_load;
  while (dst < __data_end) *dst++ = *src++;
  for (dst = __bss_start; dst < __bss_end; ++dst) *dst = 0;

  /* Paint the stack below this frame (64 bytes of margin for it). */
  uint32_t here;
  __asm__ volatile("mov %0, sp" : "=r"(here));
  for (dst = __stack_limit; (uintptr_t)dst < here - 64u; ++dst) *dst = STACK_PAINT;

  for (void (**ctor)(void) = __init_array_start; ctor < __init_array_end; ++ctor) (*ctor)();
  board_exit(main());
}

/* The FPU (CP10, CP11) must be on before any floating-point instruction, so this part is
 * assembly: CPACR |= full access to CP10 and CP11, then the barriers the ARM ARM asks for. */
__attribute__((naked, noreturn)) void Reset_Handler(void) {
  __asm__ volatile(
      "ldr r0, =0xE000ED88\n"
      "ldr r1, [r0]\n"
      "orr r1, r1, #0x00F00000\n"
      "str r1, [r0]\n"
      "dsb\n"
      "isb\n"
      "b reset_continue\n");
}

typedef void (*vector_t)(void);

/* The Cortex-M4 exception vectors; the AN386's external interrupts are not used. */
__attribute__((section(".vectors"), used)) const vector_t g_vectors[16] = {
    (vector_t)__stack_top,
    Reset_Handler,
    NMI_Handler,
    HardFault_Handler,
    MemManage_Handler,
    BusFault_Handler,
    UsageFault_Handler,
    0,
    0,
    0,
    0,
    Unused_Handler, /* SVCall */
    Unused_Handler, /* DebugMonitor */
    0,
    Unused_Handler, /* PendSV */
    SysTick_Handler,
};

/* Firmware supplies its own assertion handler: newlib's prints through stdio, which would
 * drag in malloc. Only reachable in builds without NDEBUG. */
__attribute__((noreturn)) void __assert_func(const char* file, int line, const char* function,
                                             const char* expression) {
  (void)file;
  (void)line;
  (void)function;
  (void)expression;
  fault("psocal mcu: assertion failed\n");
  for (;;) {
  }
}
