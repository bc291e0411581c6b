// The one-integer text files temperature backends read (sysfs attributes, host files).
#pragma once

#include <cstddef>
#include <cstdint>

namespace psocal::hal {

/// Parses `length` bytes holding one decimal integer: an optional '-', 1 to 18 digits and
/// an optional final '\n', nothing else. False (and `value` untouched) for anything else.
constexpr bool parse_decimal_line(const char* text, std::size_t length, std::int64_t& value) {
  if (length > 0 && text[length - 1] == '\n') --length;
  std::size_t i = 0;
  const bool negative = length > 0 && text[0] == '-';
  if (negative) ++i;
  const std::size_t digits = length - i;
  if (digits == 0 || digits > 18) return false;  // 18 digits cannot overflow int64
  std::int64_t magnitude = 0;
  for (; i < length; ++i) {
    if (text[i] < '0' || text[i] > '9') return false;
    magnitude = magnitude * 10 + (text[i] - '0');
  }
  value = negative ? -magnitude : magnitude;
  return true;
}

}  // namespace psocal::hal
