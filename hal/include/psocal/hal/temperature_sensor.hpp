// The sensor's temperature: a die or board sensor near the accelerometer.
#pragma once

#include "psocal/hal/interface.hpp"

#include <cstdint>

namespace psocal::hal {

/// What one read of a temperature sensor found.
enum class TemperatureStatus : std::uint8_t {
  kOk = 0,           ///< `millicelsius` holds the temperature now.
  kUnavailable = 1,  ///< No sensor there (not configured, file or device missing).
  kIoError = 2,      ///< The sensor failed the read, or what it returned does not parse.
  kOutOfRange = 3,   ///< A reading beyond the sensor's plausible range (-80..+200 C).
};

constexpr const char* to_string(TemperatureStatus s) {
  switch (s) {
    case TemperatureStatus::kOk: return "ok";
    case TemperatureStatus::kUnavailable: return "unavailable";
    case TemperatureStatus::kIoError: return "io_error";
    case TemperatureStatus::kOutOfRange: return "out_of_range";
  }
  return "unknown";
}

/// Readings outside [kMinPlausibleMillicelsius, kMaxPlausibleMillicelsius] are kOutOfRange.
constexpr std::int32_t kMinPlausibleMillicelsius = -80000;
constexpr std::int32_t kMaxPlausibleMillicelsius = 200000;

class TemperatureSensor : public Interface {
 public:
  /// Bounded (one register or one small file read): the temperature in thousandths of a
  /// degree Celsius. `millicelsius` is written only when the result is kOk.
  virtual TemperatureStatus read(std::int32_t& millicelsius) = 0;

 protected:
  ~TemperatureSensor() = default;
};

/// Whether a reading (millidegrees, before rounding) lies in the plausible range; false for
/// NaN. Every backend answers kOutOfRange for what fails this.
constexpr bool plausible(double millicelsius) {
  return millicelsius >= kMinPlausibleMillicelsius && millicelsius <= kMaxPlausibleMillicelsius;
}

}  // namespace psocal::hal
