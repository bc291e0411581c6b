// Who may change what the unit stores or applies. A command that does (commit, revert, factory
// reset, an auto-committing start, an abort or start that discards a pending result or the
// power-up self-calibration) runs when the service interlock is asserted, or as the effect of
// one valid response to a challenge that was requested for exactly that command.
//
// One response authorises one command: the MAC covers the opcode and its arguments, the unit's
// node id and unit id, the challenge (fresh bytes from hal::EntropySource, never from a seeded
// generator), the record counter the storage was at, and for a commit the result committed.
// Failed responses are rate-limited with a doubling back-off.
#pragma once

#include "psocal/hal/digital_io.hpp"
#include "psocal/hal/entropy_source.hpp"
#include "psocal/hal/message_authenticator.hpp"
#include "psocal/protocol/auth_message.hpp"
#include "psocal/protocol/messages.hpp"

#include <cstdint>

namespace psocal::firmware {

/// Ways to authorise (bit flags).
enum AuthMode : std::uint8_t {
  kAuthInterlock = 1u << 0,  ///< The service interlock line asserted.
  kAuthChallenge = 1u << 1,  ///< A valid response to a fresh challenge.
};

struct AuthConfig {
  std::uint8_t modes = kAuthInterlock | kAuthChallenge;  ///< AuthMode bits allowed.
  std::uint32_t challenge_ms = 10000;                    ///< How long a challenge may be answered.
  std::uint32_t backoff_ms = 1000;  ///< Lock-out after the first failure; doubles after each.
  std::uint32_t max_backoff_ms = 64000;
};

class Authoriser {
 public:
  Authoriser(hal::DigitalIo& io, hal::MessageAuthenticator* mac, hal::EntropySource* entropy)
      : io_(io), mac_(mac), entropy_(entropy) {}
  Authoriser(const Authoriser&) = delete;
  Authoriser& operator=(const Authoriser&) = delete;

  /// Sets the modes and the identity the MAC covers; closes any open challenge.
  void configure(const AuthConfig& config, std::uint8_t node_id, std::uint32_t unit_id);
  /// True when the interlock mode is allowed and the line reads asserted now.
  bool interlocked();
  /// Opens a challenge for `request` (its opcode, args, record counter and subject; the
  /// identity and challenge are filled in here) and writes it to `out`. kBadState without the
  /// challenge mode or a key, kRateLimited during a back-off, kEntropyUnavailable when the
  /// entropy source is missing or fails (no challenge is made up then). A new challenge
  /// replaces an open one.
  protocol::AckCode challenge(std::uint64_t now_us, const protocol::AuthRequest& request,
                              protocol::AuthChallengeFrame& out);
  /// The opcode of the open challenge, or false when none is open.
  bool open(protocol::Opcode& opcode) const;
  /// Checks `response` against the open challenge, which it closes whatever the outcome.
  /// `record_counter` and `subject` are the unit's state now: kStale when they differ from
  /// the challenged ones (nothing is checked or counted then); kNotAuthorised for a wrong MAC
  /// (counted, backs off); kBadState when no challenge is open or it expired; kOk when the
  /// bound command may run, its opcode and args then in `authorised`.
  protocol::AckCode respond(std::uint64_t now_us, const protocol::AuthResponseFrame& response,
                            std::uint32_t record_counter,
                            const std::uint8_t (&subject)[protocol::kAuthSubjectSize],
                            protocol::CommandFrame& authorised);
  /// Failed responses so far; only grows.
  std::uint32_t failures() const { return failures_total_; }

 private:
  hal::DigitalIo& io_;
  hal::MessageAuthenticator* mac_;
  hal::EntropySource* entropy_;
  AuthConfig config_{};
  std::uint8_t node_id_ = 0;
  std::uint32_t unit_id_ = 0;
  bool challenge_open_ = false;
  protocol::AuthRequest request_{};
  std::uint64_t challenge_expires_us_ = 0;
  std::uint64_t locked_out_until_us_ = 0;
  std::uint32_t consecutive_failures_ = 0;
  std::uint32_t failures_total_ = 0;
};

}  // namespace psocal::firmware
