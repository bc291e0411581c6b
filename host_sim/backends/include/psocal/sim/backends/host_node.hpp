// The host side of the protocol as a bus node: sends commands (each with its own tag), and
// keeps what the unit answered: acks by tag, the newest status and heartbeat, the result
// frames of the newest parameter set, and the challenges answering its own requests.
#pragma once

#include "psocal/hal/can_link.hpp"
#include "psocal/hal/message_authenticator.hpp"
#include "psocal/protocol/auth_message.hpp"
#include "psocal/protocol/codec.hpp"

#include <array>
#include <cstdint>
#include <map>
#include <optional>

namespace psocal::sim {

/// One calibration as the eleven result frames carry it.
struct ResultSet {
  std::array<std::optional<protocol::ResultFrame>, protocol::kResultItems> items{};
  /// True once every item has arrived.
  bool complete() const;
  /// Ka (items 0..5), Da (6..8) and the residual (9) values; NaN for missing items.
  double value(protocol::ResultItem item) const;
  /// The commit subject of these frames as received (see auth_message.hpp); false unless
  /// complete.
  bool subject(std::uint8_t (&out)[protocol::kAuthSubjectSize]) const;
  /// The frames as they arrived, for subject().
  std::array<std::optional<protocol::Frame>, protocol::kResultItems> frames{};
};

class HostNode {
 public:
  HostNode(hal::CanLink& link, std::uint8_t unit_node) : link_(link), node_(unit_node) {}

  /// Sends a command to the unit; returns its tag.
  std::uint8_t send(protocol::Opcode opcode, const std::array<std::uint8_t, 6>& args = {});
  /// Reads every frame waiting on the link.
  void tick();

  /// The ack of the command sent with `tag`, once it has arrived.
  std::optional<protocol::AckFrame> ack(std::uint8_t tag) const;
  /// The challenge answering the kAuthChallenge this node sent with `tag`: none when it did
  /// not send one with that tag, or when more than one arrived for it (someone else on the
  /// bus is answering in the unit's name, so nothing is signed).
  std::optional<protocol::AuthChallengeFrame> challenge(std::uint8_t tag) const;
  /// Sends the response authorising `request` under `key`; returns its tag (the ack of the
  /// command it runs carries it), or nothing when the key cannot sign.
  std::optional<std::uint8_t> respond(const protocol::AuthRequest& request,
                                      hal::MessageAuthenticator& key);
  const std::optional<protocol::StatusFrame>& status() const { return status_; }
  const std::optional<protocol::HeartbeatFrame>& heartbeat() const { return heartbeat_; }
  /// The result frames received since the last clear_results().
  const ResultSet& results() const { return results_; }
  void clear_results() { results_ = ResultSet{}; }

 private:
  hal::CanLink& link_;
  std::uint8_t node_;
  std::uint8_t next_tag_ = 1;
  std::uint8_t take_tag();
  void send_frame(const protocol::Frame& f);

  std::map<std::uint8_t, protocol::AckFrame> acks_;
  std::map<std::uint8_t, int> requested_;  // kAuthChallenge tags sent -> challenges seen
  std::map<std::uint8_t, protocol::AuthChallengeFrame> challenges_;
  std::optional<protocol::StatusFrame> status_;
  std::optional<protocol::HeartbeatFrame> heartbeat_;
  ResultSet results_;
};

}  // namespace psocal::sim
