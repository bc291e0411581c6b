// hal::Clock from the Cortex-M SysTick timer on the processor clock: a 24-bit down counter
// reloaded every millisecond, its wraps counted by the SysTick interrupt into 64 bits, so the
// clock never wraps in practice (584,000 years). Reads are wrap-safe: a wrap whose interrupt
// is still pending is counted, and the result never goes backwards.
//
// on_tick() runs in the SysTick handler; everything else in thread context.
#pragma once

#include "psocal/hal/clock.hpp"

#include <atomic>
#include <cstdint>

namespace psocal::hal::mps2 {

class SysTickClock final : public Clock {
 public:
  /// `cpu_hz`: the processor clock (25 MHz on the MPS2 FPGA images); a multiple of 1 MHz.
  explicit SysTickClock(std::uint32_t cpu_hz);
  /// Starts the counter and its interrupt (one per millisecond).
  void start();

  std::uint64_t now_us() const override;
  /// Processor clock ticks since start(), wrap-safe as now_us().
  std::uint64_t ticks() const;
  std::uint32_t ticks_per_us() const { return ticks_per_us_; }

  void on_tick() {
    wraps_.store(wraps_.load(std::memory_order_relaxed) + 1u, std::memory_order_release);
  }

 private:
  std::uint32_t ticks_per_us_;
  std::uint32_t reload_;
  std::atomic<std::uint32_t> wraps_{0};
  mutable std::uint32_t last_wraps_ = 0;
  mutable std::uint32_t wrap_epochs_ = 0;
  mutable std::uint64_t last_ticks_ = 0;
};

}  // namespace psocal::hal::mps2
