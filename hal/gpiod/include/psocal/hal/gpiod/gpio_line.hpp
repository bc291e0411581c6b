// How one GPIO line is found and requested: by its name, with polarity and bias.
#pragma once

#include <cstdint>
#include <string>

namespace psocal::hal {

enum class GpioBias : std::uint8_t { kAsIs, kDisabled, kPullUp, kPullDown };

struct GpioLineConfig {
  std::string name;         ///< The line's name (gpioinfo shows it); empty: not fitted.
  bool active_low = false;  ///< Asserted is the low level.
  GpioBias bias = GpioBias::kAsIs;
};

/// Consumer label under which every psocal line is requested (gpioinfo shows it).
constexpr const char* kGpioConsumer = "psocal";

/// Parses "as-is", "disabled", "pull-up", "pull-down"; false for anything else.
bool parse_gpio_bias(const std::string& text, GpioBias& out);

}  // namespace psocal::hal
