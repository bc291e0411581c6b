// Simulated temperature sensor: the sensor temperature of a TemperatureProfile at the
// simulation's time, quantised as a real sensor's register is, with fault knobs.
#pragma once

#include "psocal/hal/clock.hpp"
#include "psocal/hal/temperature_sensor.hpp"
#include "psocal/sim/thermal.hpp"

#include <cstdint>

namespace psocal::sim {

class SimTemperatureSensor final : public hal::TemperatureSensor {
 public:
  /// `profile` is held, not copied. Time 0 of the profile is `power_on_us` on `clock`.
  SimTemperatureSensor(const hal::Clock& clock, const TemperatureProfile& profile,
                       std::uint64_t power_on_us);

  /// The profile's sensor temperature now, rounded to resolution_mc; `fault` when set.
  hal::TemperatureStatus read(std::int32_t& millicelsius) override;

  std::int32_t resolution_mc = 62;  ///< Register step, millidegrees (>= 1; a 1/16 K sensor).
  std::int32_t offset_mc = 0;       ///< Sensor error added to every reading.
  hal::TemperatureStatus fault = hal::TemperatureStatus::kOk;  ///< Forced result when not kOk.
  std::uint32_t reads = 0;                                     ///< read() calls; only grows.

 private:
  const hal::Clock& clock_;
  const TemperatureProfile& profile_;
  std::uint64_t power_on_us_;
};

}  // namespace psocal::sim
