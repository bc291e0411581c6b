// Digital lines by the role they play on the board, so firmware never names a pin.
#pragma once

#include "psocal/hal/interface.hpp"
#include "psocal/hal/result.hpp"

#include <cstdint>

namespace psocal::hal {

enum class LineRole : std::uint8_t {
  kStatusLed,         ///< Output: calibration state for a person looking at the unit.
  kCalibrateStrap,    ///< Input: asserted at boot requests a self-calibration.
  kServiceInterlock,  ///< Input: asserted unlocks commands that change the calibration.
};

/// "status_led", "calibrate_strap", "service_interlock".
constexpr const char* to_string(LineRole role) {
  switch (role) {
    case LineRole::kStatusLed: return "status_led";
    case LineRole::kCalibrateStrap: return "calibrate_strap";
    case LineRole::kServiceInterlock: return "service_interlock";
  }
  return "unknown";
}

class DigitalIo : public Interface {
 public:
  /// Drives an output line (asserted = true, whatever the line's polarity).
  /// kInvalidArgument for an input role; kUnavailable when the line is not there.
  virtual Result write(LineRole role, bool asserted) = 0;
  /// Reads a line. kUnavailable when the line is not there.
  virtual Result read(LineRole role, bool& asserted) = 0;

 protected:
  ~DigitalIo() = default;
};

}  // namespace psocal::hal
