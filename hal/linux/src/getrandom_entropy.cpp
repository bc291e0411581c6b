#include "psocal/hal/linux/getrandom_entropy.hpp"

#include <cerrno>

#include <sys/random.h>

namespace psocal::hal {

Result GetrandomEntropy::fill(std::uint8_t* data, std::size_t length) {
  std::size_t done = 0;
  while (done < length) {
    const ssize_t n = ::getrandom(data + done, length - done, GRND_NONBLOCK);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno == EAGAIN || errno == ENOSYS ? Result::kUnavailable : Result::kIoError;
    done += static_cast<std::size_t>(n);
  }
  return Result::kOk;
}

}  // namespace psocal::hal
