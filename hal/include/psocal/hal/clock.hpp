// A monotonic clock.
#pragma once

#include "psocal/hal/interface.hpp"

#include <cstdint>

namespace psocal::hal {

class Clock : public Interface {
 public:
  /// Microseconds since an arbitrary origin; never goes backwards.
  virtual std::uint64_t now_us() const = 0;

 protected:
  ~Clock() = default;
};

}  // namespace psocal::hal
