#include "psocal/firmware/temperature_monitor.hpp"

namespace psocal::firmware {
namespace {

template <typename A, typename B>
constexpr bool same_value(A a, B b) {
  return static_cast<unsigned>(a) == static_cast<unsigned>(b);
}
static_assert(same_value(hal::TemperatureStatus::kOk, protocol::TemperatureState::kOk) &&
                  same_value(hal::TemperatureStatus::kUnavailable,
                             protocol::TemperatureState::kUnavailable) &&
                  same_value(hal::TemperatureStatus::kIoError,
                             protocol::TemperatureState::kIoError) &&
                  same_value(hal::TemperatureStatus::kOutOfRange,
                             protocol::TemperatureState::kOutOfRange),
              "the HAL's temperature status and the frame's state must agree");

}  // namespace

void TemperatureRange::extend(float celsius) {
  if (!known()) {
    min_c = max_c = celsius;
  } else if (celsius < min_c) {
    min_c = celsius;
  } else if (celsius > max_c) {
    max_c = celsius;
  }
}

bool TemperatureMonitor::poll(std::uint64_t now_us, std::uint32_t period_ms) {
  if (sensor_ == nullptr || period_ms == 0) return false;
  if (read_once_ && now_us < next_read_us_) return false;
  read_once_ = true;
  next_read_us_ = now_us + static_cast<std::uint64_t>(period_ms) * 1000u;
  std::int32_t reading = 0;
  status_ = sensor_->read(reading);
  if (status_ == hal::TemperatureStatus::kOk) millicelsius_ = reading;
  return true;
}

protocol::TemperatureFrame TemperatureMonitor::frame(const TemperatureRange& calibration) const {
  protocol::TemperatureFrame f;
  // The HAL's and the protocol's status values are the same numbers (see messages.hpp).
  f.state = static_cast<protocol::TemperatureState>(status_);
  if (valid()) f.temperature_c = static_cast<double>(celsius());
  if (calibration.known()) {
    f.flags |= protocol::kTemperatureRangeKnown;
    f.range_min_c = static_cast<double>(calibration.min_c);
    f.range_max_c = static_cast<double>(calibration.max_c);
    if (valid() && calibration.outside(celsius())) f.flags |= protocol::kTemperatureOutsideRange;
  }
  return f;
}

}  // namespace psocal::firmware
