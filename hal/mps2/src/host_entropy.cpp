#include "psocal/hal/mps2/host_entropy.hpp"

#include "psocal/hal/mps2/semihosting.hpp"

namespace psocal::hal::mps2 {

bool HostEntropy::attach(const char* path) {
  file_ = semihosting::open(path, semihosting::OpenMode::kReadBinary);
  return file_ >= 0;
}

Result HostEntropy::fill(std::uint8_t* data, std::size_t length) {
  if (file_ < 0) return Result::kUnavailable;
  return semihosting::read(file_, data, length) == length ? Result::kOk : Result::kIoError;
}

}  // namespace psocal::hal::mps2
