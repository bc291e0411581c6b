#include "psocal/hal/linux/monotonic_clock.hpp"

#include <time.h>

namespace psocal::hal {

std::uint64_t MonotonicClock::now_us() const {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);  // cannot fail for CLOCK_MONOTONIC
  return static_cast<std::uint64_t>(now.tv_sec) * 1000000u +
         static_cast<std::uint64_t>(now.tv_nsec) / 1000u;
}

}  // namespace psocal::hal
