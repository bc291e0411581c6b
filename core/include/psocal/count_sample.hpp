// The unit of input: what a front-end delivers once per gate interval.
#pragma once

#include <cstdint>

namespace psocal {

/// How a source's counts relate to acceleration.
enum class SampleKind : std::uint8_t {
  /// A pulse counter: counts accumulate over the gate, so a pose is in counts per second.
  kAccumulated,
  /// A sampled output (ADC): each reading is a level, so a pose is in counts.
  kLevel,
};

/// Per-axis counts of one gate interval.
struct CountSample {
  std::int32_t counts[3] = {0, 0, 0};  ///< x, y, z counts of this interval (or levels).
  std::uint32_t interval_us = 0;       ///< Length of the gate interval, microseconds, > 0.
  std::uint32_t sequence = 0;          ///< Increments by one per interval; a jump is a gap.
};

}  // namespace psocal
