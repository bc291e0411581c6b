// Test double: a clock the test sets and advances.
#pragma once

#include "psocal/hal/clock.hpp"

namespace psocal::hal {

class ClockStub final : public Clock {
 public:
  std::uint64_t now_us() const override { return now; }
  void advance_ms(std::uint64_t ms) { now += ms * 1000u; }
  std::uint64_t now = 1000000;  ///< Starts at 1 s so that "0" never means "now".
};

}  // namespace psocal::hal
