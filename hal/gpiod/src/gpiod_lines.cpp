#include "gpiod_lines.hpp"

#include <stdexcept>

namespace psocal::hal {

bool parse_gpio_bias(const std::string& text, GpioBias& out) {
  if (text == "as-is") out = GpioBias::kAsIs;
  else if (text == "disabled") out = GpioBias::kDisabled;
  else if (text == "pull-up") out = GpioBias::kPullUp;
  else if (text == "pull-down") out = GpioBias::kPullDown;
  else return false;
  return true;
}

namespace detail {

gpiod::line find_named_line(const std::string& chip, const std::string& name) {
  gpiod::line line = chip.empty() ? gpiod::find_line(name) : gpiod::chip(chip).find_line(name);
  if (!line) {
    throw std::runtime_error("GPIO line '" + name + "' not found" +
                             (chip.empty() ? std::string() : " on " + chip));
  }
  return line;
}

std::bitset<32> request_flags(const GpioLineConfig& config) {
  std::bitset<32> flags;
  if (config.active_low) flags |= gpiod::line_request::FLAG_ACTIVE_LOW;
  switch (config.bias) {
    case GpioBias::kAsIs: break;
    case GpioBias::kDisabled: flags |= gpiod::line_request::FLAG_BIAS_DISABLE; break;
    case GpioBias::kPullUp: flags |= gpiod::line_request::FLAG_BIAS_PULL_UP; break;
    case GpioBias::kPullDown: flags |= gpiod::line_request::FLAG_BIAS_PULL_DOWN; break;
  }
  return flags;
}

}  // namespace detail
}  // namespace psocal::hal
