// hal::TemperatureSensor stand-in for the MPS2 boards, whose emulated chip has no temperature
// sensor: a text file of millidegrees Celsius on the emulator's host (one integer, as a hwmon
// attribute holds), read through semihosting at every read, so a rig sets the "chip"
// temperature by rewriting the file. A board with a sensor reads it here instead (the
// STM32F4's ADC1 channel 16: T = (V_sense - V_25) / avg_slope + 25 C). Thread context.
#pragma once

#include "psocal/hal/temperature_sensor.hpp"

namespace psocal::hal::mps2 {

class HostTemperature final : public TemperatureSensor {
 public:
  /// `path`: the host file, held (not copied); must outlive this. Null: no sensor.
  explicit HostTemperature(const char* path) : path_(path) {}
  /// kUnavailable without a path or when the file cannot be opened; kIoError when it does
  /// not hold one integer line; kOutOfRange beyond the plausible range.
  TemperatureStatus read(std::int32_t& millicelsius) override;

 private:
  const char* path_;
};

}  // namespace psocal::hal::mps2
