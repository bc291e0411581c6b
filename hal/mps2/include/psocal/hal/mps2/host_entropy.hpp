// hal::EntropySource stand-in for the MPS2 boards, which have no random number generator:
// the emulator's host's /dev/urandom, read through semihosting. A board with a TRNG (the
// STM32F4's RNG) reads it here instead, with its health checks. Thread context.
#pragma once

#include "psocal/hal/entropy_source.hpp"

namespace psocal::hal::mps2 {

class HostEntropy final : public EntropySource {
 public:
  /// Opens the host's source; fill() is kUnavailable when that failed.
  bool attach(const char* path = "/dev/urandom");
  Result fill(std::uint8_t* data, std::size_t length) override;

 private:
  int file_ = -1;
};

}  // namespace psocal::hal::mps2
