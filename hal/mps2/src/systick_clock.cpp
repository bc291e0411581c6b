#include "psocal/hal/mps2/systick_clock.hpp"

#include "interrupts.hpp"

namespace psocal::hal::mps2 {
namespace {

volatile std::uint32_t& reg(std::uintptr_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

constexpr std::uintptr_t kSysTickCsr = 0xE000E010u;
constexpr std::uintptr_t kSysTickRvr = 0xE000E014u;
constexpr std::uintptr_t kSysTickCvr = 0xE000E018u;
constexpr std::uintptr_t kIcsr = 0xE000ED04u;
constexpr std::uint32_t kIcsrPendStSet = 1u << 26;
constexpr std::uint32_t kCsrEnableInterruptProcessorClock = 0x7u;

}  // namespace

SysTickClock::SysTickClock(std::uint32_t cpu_hz)
    : ticks_per_us_(cpu_hz / 1000000u == 0 ? 1u : cpu_hz / 1000000u),
      reload_(ticks_per_us_ * 1000u - 1u) {}

void SysTickClock::start() {
  reg(kSysTickCsr) = 0;
  reg(kSysTickRvr) = reload_;
  reg(kSysTickCvr) = 0;
  wraps_.store(0, std::memory_order_relaxed);
  reg(kSysTickCsr) = kCsrEnableInterruptProcessorClock;
}

std::uint64_t SysTickClock::ticks() const {
  std::uint32_t wraps = 0;
  std::uint32_t value = 0;
  {
    // With the interrupt held off, a pending SysTick is a wrap not yet counted: count it and
    // read the counter again, so the value is surely from after that wrap.
    const InterruptLock lock;
    wraps = wraps_.load(std::memory_order_acquire);
    value = reg(kSysTickCvr);
    if ((reg(kIcsr) & kIcsrPendStSet) != 0u) {
      ++wraps;
      value = reg(kSysTickCvr);
    }
  }
  // The 32-bit wrap count itself wraps after 49 days at 1 kHz: extend it to 64 bits.
  if (wraps < last_wraps_) ++wrap_epochs_;
  last_wraps_ = wraps;
  const std::uint64_t all_wraps = (static_cast<std::uint64_t>(wrap_epochs_) << 32) | wraps;
  // The counter runs reload .. 1, 0; the wrap (the interrupt) comes as it reaches 0, so 0 is
  // the first tick of the period just counted, reload the second, 1 the last.
  const std::uint32_t in_period = value == 0u ? 0u : reload_ + 1u - value;
  std::uint64_t now = all_wraps * (reload_ + 1u) + in_period;
  if (now < last_ticks_) now = last_ticks_;  // never backwards
  last_ticks_ = now;
  return now;
}

std::uint64_t SysTickClock::now_us() const { return ticks() / ticks_per_us_; }

}  // namespace psocal::hal::mps2
