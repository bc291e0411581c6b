// The unit's view of its temperature: the sensor read at a fixed period, the range a pose set
// was collected over, and the temperature frame that reports both against the calibration.
#pragma once

#include "psocal/hal/temperature_sensor.hpp"
#include "psocal/protocol/messages.hpp"

#include <cstdint>
#include <limits>

namespace psocal::firmware {

/// The lowest and highest of the temperatures seen; both NaN before the first.
struct TemperatureRange {
  float min_c = std::numeric_limits<float>::quiet_NaN();
  float max_c = std::numeric_limits<float>::quiet_NaN();

  /// Forgets every temperature seen.
  void reset() { *this = TemperatureRange{}; }
  /// Widens the range to `celsius`.
  void extend(float celsius);
  /// True once a temperature was seen.
  bool known() const { return min_c == min_c; }  // NaN until then
  /// True when `celsius` lies outside a known range.
  bool outside(float celsius) const { return known() && (celsius < min_c || celsius > max_c); }
};

class TemperatureMonitor {
 public:
  /// `sensor` may be null (no sensor): nothing is read and nothing is reported.
  explicit TemperatureMonitor(hal::TemperatureSensor* sensor) : sensor_(sensor) {}

  /// Reads the sensor once when `period_ms` has passed since the last read (0: never).
  /// True when it read, so the caller reports frame() now.
  bool poll(std::uint64_t now_us, std::uint32_t period_ms);
  /// True when the last read gave a temperature.
  bool valid() const { return status_ == hal::TemperatureStatus::kOk; }
  /// The last temperature read, C (meaningful when valid()).
  float celsius() const { return static_cast<float>(millicelsius_) * 1e-3f; }
  hal::TemperatureStatus status() const { return status_; }
  /// The reading and the active calibration's range, as the temperature frame carries them.
  protocol::TemperatureFrame frame(const TemperatureRange& calibration) const;

 private:
  hal::TemperatureSensor* sensor_;
  hal::TemperatureStatus status_ = hal::TemperatureStatus::kUnavailable;
  std::int32_t millicelsius_ = 0;
  bool read_once_ = false;
  std::uint64_t next_read_us_ = 0;
};

}  // namespace psocal::firmware
