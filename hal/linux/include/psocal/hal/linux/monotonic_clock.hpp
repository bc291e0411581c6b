// Clock backend: CLOCK_MONOTONIC, which never steps when the wall clock is set.
#pragma once

#include "psocal/hal/clock.hpp"

namespace psocal::hal {

class MonotonicClock final : public Clock {
 public:
  MonotonicClock() = default;
  /// Microseconds of CLOCK_MONOTONIC (time since boot, not counting suspend).
  std::uint64_t now_us() const override;
};

}  // namespace psocal::hal
