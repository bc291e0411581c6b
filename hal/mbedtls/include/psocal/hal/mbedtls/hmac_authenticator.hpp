// MessageAuthenticator backend: HMAC-SHA-256 from mbedTLS with a per-device key.
#pragma once

#include "psocal/hal/message_authenticator.hpp"

#include <array>
#include <cstddef>

namespace psocal::hal {

class HmacAuthenticator final : public MessageAuthenticator {
 public:
  static constexpr std::size_t kMaxKey = 64;

  /// Takes a copy of the key; a key longer than kMaxKey or empty leaves the backend keyless.
  HmacAuthenticator(const std::uint8_t* key, std::size_t length);
  ~HmacAuthenticator();
  Result mac(const std::uint8_t* message, std::size_t length,
             std::uint8_t (&out)[kMacSize]) override;

 private:
  std::array<std::uint8_t, kMaxKey> key_{};
  std::size_t length_ = 0;
};

}  // namespace psocal::hal
