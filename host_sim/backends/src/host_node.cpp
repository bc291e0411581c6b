#include "psocal/sim/backends/host_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace psocal::sim {

bool ResultSet::complete() const {
  return std::all_of(items.begin(), items.end(), [](const auto& item) { return item.has_value(); });
}

double ResultSet::value(protocol::ResultItem item) const {
  const auto& r = items[static_cast<std::size_t>(item)];
  return r ? r->value : std::numeric_limits<double>::quiet_NaN();
}

bool auth_response(hal::MessageAuthenticator& key, std::uint8_t node, std::uint32_t challenge,
                   std::uint8_t (&out)[6]) {
  static constexpr char kLabel[] = "psocal-auth";
  std::uint8_t message[sizeof kLabel - 1 + 1 + 4];
  std::memcpy(message, kLabel, sizeof kLabel - 1);
  message[sizeof kLabel - 1] = node;
  for (int i = 0; i < 4; ++i) {
    message[sizeof kLabel + static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>(challenge >> (8 * i));
  }
  std::uint8_t mac[hal::kMacSize];
  if (key.mac(message, sizeof message, mac) != hal::Result::kOk) return false;
  std::memcpy(out, mac, sizeof out);
  return true;
}

std::uint8_t HostNode::send(protocol::Opcode opcode, const std::array<std::uint8_t, 6>& args) {
  protocol::CommandFrame command;
  command.opcode = opcode;
  command.tag = next_tag_++;
  if (next_tag_ == 0) next_tag_ = 1;  // 0 stays unused, so a zeroed frame never matches
  std::copy(args.begin(), args.end(), command.arg);
  acks_.erase(command.tag);
  const protocol::Frame f = protocol::encode(command, node_);
  hal::CanFrame frame;
  frame.id = f.id;
  frame.length = f.length;
  std::copy(f.data, f.data + 8, frame.data);
  link_.send(frame);
  return command.tag;
}

void HostNode::tick() {
  hal::CanFrame frame;
  while (link_.receive(frame)) {
    if (protocol::node_of(frame.id) != node_) continue;
    protocol::Frame f;
    f.id = frame.id;
    f.length = frame.length;
    std::copy(frame.data, frame.data + 8, f.data);
    protocol::AckFrame ack;
    protocol::StatusFrame status;
    protocol::HeartbeatFrame heartbeat;
    protocol::ResultFrame result;
    if (protocol::decode(f, ack) == protocol::DecodeError::kOk) {
      acks_[ack.tag] = ack;
    } else if (protocol::decode(f, status) == protocol::DecodeError::kOk) {
      status_ = status;
    } else if (protocol::decode(f, heartbeat) == protocol::DecodeError::kOk) {
      heartbeat_ = heartbeat;
    } else if (protocol::decode(f, result) == protocol::DecodeError::kOk) {
      results_.items[static_cast<std::size_t>(result.item)] = result;
    }
  }
}

std::optional<protocol::AckFrame> HostNode::ack(std::uint8_t tag) const {
  const auto found = acks_.find(tag);
  if (found == acks_.end()) return std::nullopt;
  return found->second;
}

}  // namespace psocal::sim
