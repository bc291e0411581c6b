// The host side of the protocol as a bus node: sends commands (each with its own tag), and
// keeps what the unit answered: acks by tag, the newest status and heartbeat, and the result
// frames of the newest parameter set.
#pragma once

#include "psocal/hal/can_link.hpp"
#include "psocal/hal/message_authenticator.hpp"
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
};

/// The six-byte response to `challenge` for unit `node` under the key behind `key`: the first
/// bytes of HMAC-SHA-256 over "psocal-auth" || node || challenge (little-endian). False when
/// the authenticator has no key.
bool auth_response(hal::MessageAuthenticator& key, std::uint8_t node, std::uint32_t challenge,
                   std::uint8_t (&out)[6]);

class HostNode {
 public:
  HostNode(hal::CanLink& link, std::uint8_t unit_node) : link_(link), node_(unit_node) {}

  /// Sends a command to the unit; returns its tag.
  std::uint8_t send(protocol::Opcode opcode, const std::array<std::uint8_t, 6>& args = {});
  /// Reads every frame waiting on the link.
  void tick();

  /// The ack of the command sent with `tag`, once it has arrived.
  std::optional<protocol::AckFrame> ack(std::uint8_t tag) const;
  const std::optional<protocol::StatusFrame>& status() const { return status_; }
  const std::optional<protocol::HeartbeatFrame>& heartbeat() const { return heartbeat_; }
  /// The result frames received since the last clear_results().
  const ResultSet& results() const { return results_; }
  void clear_results() { results_ = ResultSet{}; }

 private:
  hal::CanLink& link_;
  std::uint8_t node_;
  std::uint8_t next_tag_ = 1;
  std::map<std::uint8_t, protocol::AckFrame> acks_;
  std::optional<protocol::StatusFrame> status_;
  std::optional<protocol::HeartbeatFrame> heartbeat_;
  ResultSet results_;
};

}  // namespace psocal::sim
