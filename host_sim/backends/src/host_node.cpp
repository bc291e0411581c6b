#include "psocal/sim/backends/host_node.hpp"

#include "psocal/protocol/any_frame.hpp"
#include "psocal/protocol/auth_response.hpp"
#include "psocal/protocol/hal_frames.hpp"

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

bool ResultSet::subject(std::uint8_t (&out)[protocol::kAuthSubjectSize]) const {
  protocol::Frame raw[protocol::kResultItems];
  for (std::size_t i = 0; i < protocol::kResultItems; ++i) {
    if (!frames[i]) return false;
    raw[i] = *frames[i];
  }
  protocol::result_subject(raw, out);
  return true;
}

std::uint8_t HostNode::take_tag() {
  const std::uint8_t tag = next_tag_++;
  if (next_tag_ == 0) next_tag_ = 1;  // 0 stays unused, so a zeroed frame never matches
  acks_.erase(tag);
  requested_.erase(tag);
  challenges_.erase(tag);
  return tag;
}

void HostNode::send_frame(const protocol::Frame& f) {
  link_.send(protocol::to_hal(f));
}

std::uint8_t HostNode::send(protocol::Opcode opcode, const std::array<std::uint8_t, 6>& args) {
  protocol::CommandFrame command;
  command.opcode = opcode;
  command.tag = take_tag();
  std::copy(args.begin(), args.end(), command.arg);
  if (opcode == protocol::Opcode::kAuthChallenge) requested_[command.tag] = 0;
  send_frame(protocol::encode(command, node_));
  return command.tag;
}

std::optional<std::uint8_t> HostNode::respond(const protocol::AuthRequest& request,
                                              hal::MessageAuthenticator& key) {
  protocol::AuthResponseFrame response;
  if (protocol::auth_response_mac(key, request, response.mac) != hal::Result::kOk) {
    return std::nullopt;
  }
  response.tag = take_tag();
  send_frame(protocol::encode(response, node_));
  return response.tag;
}

std::optional<protocol::AuthChallengeFrame> HostNode::challenge(std::uint8_t tag) const {
  const auto asked = requested_.find(tag);
  if (asked == requested_.end() || asked->second != 1) return std::nullopt;
  return challenges_.at(tag);
}

void HostNode::tick() {
  hal::CanFrame frame;
  while (link_.receive(frame)) {
    if (protocol::node_of(frame.id) != node_) continue;
    const protocol::Frame f = protocol::to_protocol(frame);
    protocol::AnyFrame any;
    if (protocol::decode_any(f, any) != protocol::DecodeError::kOk) continue;
    if (any.function == protocol::Function::kAck) {
      acks_[any.ack.tag] = any.ack;
    } else if (any.function == protocol::Function::kAuthChallenge) {
      const auto asked = requested_.find(any.auth_challenge.tag);
      if (asked == requested_.end()) continue;  // not ours to answer
      ++asked->second;
      challenges_[any.auth_challenge.tag] = any.auth_challenge;
    } else if (any.function == protocol::Function::kStatus) {
      status_ = any.status;
    } else if (any.function == protocol::Function::kHeartbeat) {
      heartbeat_ = any.heartbeat;
    } else if (any.function == protocol::Function::kResult) {
      results_.items[static_cast<std::size_t>(any.result.item)] = any.result;
      results_.frames[static_cast<std::size_t>(any.result.item)] = f;
    }
  }
}

std::optional<protocol::AckFrame> HostNode::ack(std::uint8_t tag) const {
  const auto found = acks_.find(tag);
  if (found == acks_.end()) return std::nullopt;
  return found->second;
}

}  // namespace psocal::sim
