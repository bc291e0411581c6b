// Test double: a temperature sensor the test sets, counting its reads.
#pragma once

#include "psocal/hal/temperature_sensor.hpp"

namespace psocal::hal {

class TemperatureStub final : public TemperatureSensor {
 public:
  TemperatureStatus read(std::int32_t& out) override {
    ++reads;
    if (status == TemperatureStatus::kOk) out = millicelsius;
    return status;
  }
  std::int32_t millicelsius = 25000;                  ///< What a kOk read returns.
  TemperatureStatus status = TemperatureStatus::kOk;  ///< What read() returns.
  std::uint32_t reads = 0;                            ///< read() calls so far.
};

}  // namespace psocal::hal
