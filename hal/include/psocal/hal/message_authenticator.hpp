// Keyed message authentication with the device's own key (HMAC-SHA-256). The key never
// leaves the backend, so firmware logic never holds it.
#pragma once

#include "psocal/hal/interface.hpp"
#include "psocal/hal/result.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal::hal {

constexpr std::size_t kMacSize = 32;

class MessageAuthenticator : public Interface {
 public:
  /// HMAC-SHA-256 of `length` bytes under the device key. kUnavailable without a key.
  virtual Result mac(const std::uint8_t* message, std::size_t length,
                     std::uint8_t (&out)[kMacSize]) = 0;

 protected:
  ~MessageAuthenticator() = default;
};

}  // namespace psocal::hal
