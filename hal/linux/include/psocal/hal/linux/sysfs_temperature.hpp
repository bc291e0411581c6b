// Temperature backend: one sysfs attribute of a hwmon or IIO temperature channel.
//
// hwmon's temp*_input holds millidegrees Celsius; IIO's in_temp*_raw holds raw units with
// millidegrees = (raw + offset) * scale (in_temp*_offset, in_temp*_scale). Each read opens the
// attribute afresh, so a sensor that disappears reads kUnavailable and one that comes back
// reads again, with no state carried between reads.
#pragma once

#include "psocal/hal/temperature_sensor.hpp"

#include <string>

namespace psocal::hal {

struct SysfsTemperatureConfig {
  std::string path;     ///< The attribute, e.g. /sys/class/hwmon/hwmon0/temp1_input.
  double scale = 1.0;   ///< Millidegrees per raw unit (IIO in_temp_scale; 1 for hwmon).
  double offset = 0.0;  ///< Raw units added before scaling (IIO in_temp_offset; 0 for hwmon).
};

class SysfsTemperature final : public TemperatureSensor {
 public:
  explicit SysfsTemperature(SysfsTemperatureConfig config);

  /// kUnavailable when the attribute does not exist; kIoError when it cannot be read or does
  /// not hold one integer; kOutOfRange for an implausible temperature (see plausible()).
  TemperatureStatus read(std::int32_t& millicelsius) override;

 private:
  SysfsTemperatureConfig config_;
};

}  // namespace psocal::hal
