// EntropySource backend for Linux: the kernel's CSPRNG through getrandom(2), which blocks
// only until the pool is first initialised at boot (GRND_NONBLOCK: kUnavailable until then).
#pragma once

#include "psocal/hal/entropy_source.hpp"

namespace psocal::hal {

class GetrandomEntropy final : public EntropySource {
 public:
  GetrandomEntropy() = default;
  /// kOk with `length` fresh bytes; kUnavailable before the kernel pool is initialised (or
  /// without getrandom), kIoError on any other failure. Never falls back to anything.
  Result fill(std::uint8_t* data, std::size_t length) override;
};

}  // namespace psocal::hal
