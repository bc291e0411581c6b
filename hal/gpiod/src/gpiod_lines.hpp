// Shared by the gpiod backends: finding a named line and the request flags of its config.
#pragma once

#include "psocal/hal/gpiod/gpio_line.hpp"

#include <gpiod.hpp>

#include <bitset>
#include <string>

namespace psocal::hal::detail {

/// The line called `name` on `chip` (every chip when `chip` is empty); throws when absent.
gpiod::line find_named_line(const std::string& chip, const std::string& name);
/// libgpiod request flags for a line's polarity and bias.
std::bitset<32> request_flags(const GpioLineConfig& config);

}  // namespace psocal::hal::detail
