/* The one semihosting trap of the MPS2 images: a BKPT 0xAB with the operation in r0 and its
 * argument in r1, the result in r0. C and C++ (the startup code and the HAL share it). */
#ifndef PSOCAL_HAL_MPS2_SEMIHOSTING_CALL_H
#define PSOCAL_HAL_MPS2_SEMIHOSTING_CALL_H

#include <stdint.h>

static inline uint32_t psocal_semihosting_call(uint32_t operation, const void* argument) {
  register uint32_t r0 __asm__("r0") = operation;
  register const void* r1 __asm__("r1") = argument;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

#endif
