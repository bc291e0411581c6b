// PRIMASK critical sections for the Cortex-M backends (thread context only).
#pragma once

#include <cstdint>

namespace psocal::hal::mps2 {

/// Masks interrupts for its lifetime, restoring the previous mask after.
class InterruptLock {
 public:
  InterruptLock() { __asm__ volatile("mrs %0, primask\n cpsid i" : "=r"(primask_) : : "memory"); }
  ~InterruptLock() { __asm__ volatile("msr primask, %0" : : "r"(primask_) : "memory"); }
  InterruptLock(const InterruptLock&) = delete;
  InterruptLock& operator=(const InterruptLock&) = delete;

 private:
  std::uint32_t primask_ = 0;
};

/// Sleeps until the next interrupt (SysTick or a peripheral).
inline void wait_for_interrupt() { __asm__ volatile("dsb\n wfi" : : : "memory"); }

}  // namespace psocal::hal::mps2
