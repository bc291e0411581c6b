#include "psocal/sim/backends/sim_temperature.hpp"

#include <cmath>

namespace psocal::sim {

SimTemperatureSensor::SimTemperatureSensor(const hal::Clock& clock,
                                           const TemperatureProfile& profile,
                                           std::uint64_t power_on_us)
    : clock_(clock), profile_(profile), power_on_us_(power_on_us) {}

hal::TemperatureStatus SimTemperatureSensor::read(std::int32_t& millicelsius) {
  ++reads;
  if (fault != hal::TemperatureStatus::kOk) return fault;
  const double t_s = static_cast<double>(clock_.now_us() - power_on_us_) * 1e-6;
  const double step = resolution_mc < 1 ? 1.0 : static_cast<double>(resolution_mc);
  const double mc = std::round(profile_.sensor_c(t_s) * 1000.0 / step) * step + offset_mc;
  if (!hal::plausible(mc)) return hal::TemperatureStatus::kOutOfRange;
  millicelsius = static_cast<std::int32_t>(mc);
  return hal::TemperatureStatus::kOk;
}

}  // namespace psocal::sim
