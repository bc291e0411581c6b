// The accelerometer front-end: per-axis counts, one sample per gate interval.
#pragma once

#include "psocal/hal/interface.hpp"

#include <cstdint>

namespace psocal::hal {

/// Per-axis counts of one gate interval, as the front-end delivers them.
struct PulseSample {
  std::int32_t counts[3] = {0, 0, 0};  ///< x, y, z counts of the interval (or ADC levels).
  std::uint32_t interval_us = 0;       ///< Length of the gate interval, microseconds.
  std::uint32_t sequence = 0;          ///< Increments by one per interval; a jump is a gap.
};

/// How a source's counts relate to acceleration.
enum class PulseKind : std::uint8_t {
  kAccumulated,  ///< Pulse counter: counts accumulate over the gate.
  kLevel,        ///< Sampled output (ADC): each reading is a level.
};

/// "accumulated", "level" (as psocald's configuration spells them).
constexpr const char* to_string(PulseKind kind) {
  switch (kind) {
    case PulseKind::kAccumulated: return "accumulated";
    case PulseKind::kLevel: return "level";
  }
  return "unknown";
}

/// What one poll of a source found.
enum class PulseRead : std::uint8_t {
  kNone,     ///< No sample ready.
  kSample,   ///< `out` holds the next sample.
  kOverrun,  ///< Samples were lost in the source; `out` holds the next one after the loss.
};

/// "none", "sample", "overrun".
constexpr const char* to_string(PulseRead read) {
  switch (read) {
    case PulseRead::kNone: return "none";
    case PulseRead::kSample: return "sample";
    case PulseRead::kOverrun: return "overrun";
  }
  return "unknown";
}

class PulseSource : public Interface {
 public:
  /// Non-blocking: the next sample if one is ready.
  virtual PulseRead poll(PulseSample& out) = 0;
  /// Whether counts accumulate over the gate (pulse counter) or are levels (ADC).
  virtual PulseKind kind() const = 0;

 protected:
  ~PulseSource() = default;
};

}  // namespace psocal::hal
