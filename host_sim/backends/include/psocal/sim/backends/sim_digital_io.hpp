// Simulated board lines by role: the status LED (an output whose transitions are recorded
// with their times), the calibrate strap and the service interlock (inputs the simulation
// sets). A line can be removed, as on a board variant without it.
#pragma once

#include "psocal/hal/clock.hpp"
#include "psocal/hal/digital_io.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace psocal::sim {

/// One change of the LED.
struct LedTransition {
  std::uint64_t time_us = 0;  ///< Clock time of the write that changed it.
  bool on = false;
};

class SimDigitalIo final : public hal::DigitalIo {
 public:
  explicit SimDigitalIo(const hal::Clock& clock) : clock_(clock) {}

  /// Drives the LED; kInvalidArgument for an input, kUnavailable for a removed line.
  hal::Result write(hal::LineRole role, bool asserted) override;
  /// Reads any line (the LED reads back its state); kUnavailable for a removed line.
  hal::Result read(hal::LineRole role, bool& asserted) override;

  /// Asserts or releases the calibrate strap.
  void set_strap(bool asserted) { set(hal::LineRole::kCalibrateStrap, asserted); }
  /// Asserts or releases the service interlock.
  void set_interlock(bool asserted) { set(hal::LineRole::kServiceInterlock, asserted); }
  /// Takes a line off the board (or puts it back): calls on it answer kUnavailable.
  void set_present(hal::LineRole role, bool present) { present_[index(role)] = present; }

  /// The LED now.
  bool led() const { return level_[index(hal::LineRole::kStatusLed)]; }
  /// Every change of the LED, oldest first (writes that change nothing are not listed).
  const std::vector<LedTransition>& led_history() const { return led_history_; }
  /// All LED writes, changing or not.
  std::uint32_t led_writes() const { return led_writes_; }

 private:
  static std::size_t index(hal::LineRole role) { return static_cast<std::size_t>(role); }
  void set(hal::LineRole role, bool asserted) { level_[index(role)] = asserted; }

  const hal::Clock& clock_;
  std::array<bool, 3> level_{};
  std::array<bool, 3> present_{{true, true, true}};
  std::vector<LedTransition> led_history_;
  std::uint32_t led_writes_ = 0;
};

}  // namespace psocal::sim
