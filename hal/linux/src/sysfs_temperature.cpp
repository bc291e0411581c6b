#include "psocal/hal/linux/sysfs_temperature.hpp"

#include "psocal/hal/decimal_text.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <utility>

namespace psocal::hal {
namespace {

/// An attribute is one short line; anything longer is not a temperature.
constexpr std::size_t kMaxAttributeBytes = 32;

}  // namespace

SysfsTemperature::SysfsTemperature(SysfsTemperatureConfig config) : config_(std::move(config)) {}

TemperatureStatus SysfsTemperature::read(std::int32_t& millicelsius) {
  const int fd = ::open(config_.path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    return errno == ENOENT || errno == ENODEV ? TemperatureStatus::kUnavailable
                                              : TemperatureStatus::kIoError;
  }
  char text[kMaxAttributeBytes];
  ssize_t n;
  do {
    n = ::read(fd, text, kMaxAttributeBytes);
  } while (n < 0 && errno == EINTR);
  ::close(fd);
  if (n <= 0 || static_cast<std::size_t>(n) == kMaxAttributeBytes) {
    return TemperatureStatus::kIoError;
  }
  std::int64_t raw = 0;
  if (!parse_decimal_line(text, static_cast<std::size_t>(n), raw)) {
    return TemperatureStatus::kIoError;
  }
  const double value = (static_cast<double>(raw) + config_.offset) * config_.scale;
  if (!plausible(value)) return TemperatureStatus::kOutOfRange;
  millicelsius = static_cast<std::int32_t>(std::lround(value));
  return TemperatureStatus::kOk;
}

}  // namespace psocal::hal
