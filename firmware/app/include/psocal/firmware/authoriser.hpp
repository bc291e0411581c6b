// Who may change what the unit measures. Commit, revert and factory reset need the unit to be
// unlocked: by the service interlock line, or by a challenge-response over CAN with the
// device key. Failed responses are rate-limited with a doubling back-off.
#pragma once

#include "psocal/hal/digital_io.hpp"
#include "psocal/hal/message_authenticator.hpp"
#include "psocal/protocol/messages.hpp"

#include <cstdint>

namespace psocal::firmware {

/// Ways to unlock (bit flags).
enum AuthMode : std::uint8_t {
  kAuthInterlock = 1u << 0,  ///< The service interlock line asserted.
  kAuthChallenge = 1u << 1,  ///< A valid response to a fresh challenge.
};

struct AuthConfig {
  std::uint8_t modes = kAuthInterlock | kAuthChallenge;  ///< AuthMode bits allowed.
  std::uint32_t unlock_ms = 60000;     ///< How long a valid response unlocks.
  std::uint32_t challenge_ms = 10000;  ///< How long a challenge may be answered.
  std::uint32_t backoff_ms = 1000;     ///< Lock-out after the first failure; doubles after each.
  std::uint32_t max_backoff_ms = 64000;
};

class Authoriser {
 public:
  Authoriser(hal::DigitalIo& io, hal::MessageAuthenticator* mac) : io_(io), mac_(mac) {}
  Authoriser(const Authoriser&) = delete;
  Authoriser& operator=(const Authoriser&) = delete;

  void configure(const AuthConfig& config, std::uint8_t node_id);
  /// True when a calibration-changing command may run now.
  bool unlocked(std::uint64_t now_us);
  /// Ends an unlock obtained by a response (after the command it was for).
  void relock() { unlocked_until_us_ = 0; }
  /// A new challenge (from `random`), or kBadState / kRateLimited as an ack code.
  protocol::AckCode challenge(std::uint64_t now_us, std::uint32_t random, std::uint32_t& out);
  /// Checks a response to the outstanding challenge.
  protocol::AckCode respond(std::uint64_t now_us, const std::uint8_t (&response)[6]);
  /// Failed responses so far; only grows.
  std::uint32_t failures() const { return failures_total_; }

 private:
  hal::DigitalIo& io_;
  hal::MessageAuthenticator* mac_;
  AuthConfig config_{};
  std::uint8_t node_id_ = 0;
  bool challenge_open_ = false;
  std::uint32_t challenge_ = 0;
  std::uint64_t challenge_expires_us_ = 0;
  std::uint64_t unlocked_until_us_ = 0;
  std::uint64_t locked_out_until_us_ = 0;
  std::uint32_t consecutive_failures_ = 0;
  std::uint32_t failures_total_ = 0;
};

}  // namespace psocal::firmware
