// Unpredictable bytes for challenges and nonces (getrandom on Linux, the board's TRNG on an
// MCU). Firmware logic never seeds or mixes its own: what it sends an outsider comes from here.
#pragma once

#include "psocal/hal/interface.hpp"
#include "psocal/hal/result.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal::hal {

class EntropySource : public Interface {
 public:
  /// Fills `length` bytes with fresh random bytes; never blocks beyond the call's bound.
  /// kUnavailable when the source is not ready or not fitted, kIoError when it failed (a
  /// health test tripped): the caller then refuses what needs the bytes, it never falls back.
  virtual Result fill(std::uint8_t* data, std::size_t length) = 0;

 protected:
  ~EntropySource() = default;
};

}  // namespace psocal::hal
