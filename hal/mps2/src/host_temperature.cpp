#include "psocal/hal/mps2/host_temperature.hpp"

#include "psocal/hal/decimal_text.hpp"
#include "psocal/hal/mps2/semihosting.hpp"

namespace psocal::hal::mps2 {
namespace {

constexpr std::size_t kMaxFileBytes = 24;  // one integer line; anything longer is not one

}  // namespace

TemperatureStatus HostTemperature::read(std::int32_t& millicelsius) {
  if (path_ == nullptr) return TemperatureStatus::kUnavailable;
  const int file = semihosting::open(path_, semihosting::OpenMode::kReadBinary);
  if (file < 0) return TemperatureStatus::kUnavailable;
  char text[kMaxFileBytes];
  const std::size_t n = semihosting::read(file, text, kMaxFileBytes);
  semihosting::close(file);
  std::int64_t value = 0;
  if (n == kMaxFileBytes || !parse_decimal_line(text, n, value)) {
    return TemperatureStatus::kIoError;
  }
  if (!plausible(static_cast<double>(value))) return TemperatureStatus::kOutOfRange;
  millicelsius = static_cast<std::int32_t>(value);
  return TemperatureStatus::kOk;
}

}  // namespace psocal::hal::mps2
