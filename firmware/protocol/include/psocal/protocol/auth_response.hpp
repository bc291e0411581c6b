// The host's half of the challenge-response: the one computation of the MAC bytes an
// AuthResponseFrame carries, for every host that answers challenges (psocalctl, the
// simulator's host node, the tests). Header-only, in protocol_hal: it needs a HAL
// MessageAuthenticator, which protocol alone does not know.
#pragma once

#include "psocal/hal/message_authenticator.hpp"
#include "psocal/protocol/auth_message.hpp"

#include <cstdint>

namespace psocal::protocol {

/// The response authorising `request` under the key behind `key`: the first kResponseBytes of
/// its MAC over authorisation_message(request). kOk, or the authenticator's error (then `out`
/// is untouched).
inline hal::Result auth_response_mac(hal::MessageAuthenticator& key, const AuthRequest& request,
                                     std::uint8_t (&out)[kResponseBytes]) {
  std::uint8_t message[kAuthMessageSize];
  authorisation_message(request, message);
  std::uint8_t mac[hal::kMacSize];
  const hal::Result result = key.mac(message, sizeof message, mac);
  if (result != hal::Result::kOk) return result;
  for (std::size_t i = 0; i < kResponseBytes; ++i) out[i] = mac[i];
  return result;
}

}  // namespace psocal::protocol
