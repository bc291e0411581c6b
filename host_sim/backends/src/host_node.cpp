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

bool ResultSet::subject(std::uint8_t (&out)[protocol::kAuthSubjectSize]) const {
  protocol::Frame raw[protocol::kResultItems];
  for (std::size_t i = 0; i < protocol::kResultItems; ++i) {
    if (!frames[i]) return false;
    raw[i] = *frames[i];
  }
  protocol::result_subject(raw, out);
  return true;
}

bool auth_response(hal::MessageAuthenticator& key, const protocol::AuthRequest& request,
                   std::uint8_t (&out)[protocol::kResponseBytes]) {
  std::uint8_t message[protocol::kAuthMessageSize];
  protocol::authorisation_message(request, message);
  std::uint8_t mac[hal::kMacSize];
  if (key.mac(message, sizeof message, mac) != hal::Result::kOk) return false;
  std::memcpy(out, mac, sizeof out);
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
  hal::CanFrame frame;
  frame.id = f.id;
  frame.length = f.length;
  std::copy(f.data, f.data + 8, frame.data);
  link_.send(frame);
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
  if (!auth_response(key, request, response.mac)) return std::nullopt;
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
    protocol::Frame f;
    f.id = frame.id;
    f.length = frame.length;
    std::copy(frame.data, frame.data + 8, f.data);
    protocol::AckFrame ack;
    protocol::StatusFrame status;
    protocol::HeartbeatFrame heartbeat;
    protocol::ResultFrame result;
    protocol::AuthChallengeFrame challenge;
    if (protocol::decode(f, ack) == protocol::DecodeError::kOk) {
      acks_[ack.tag] = ack;
    } else if (protocol::decode(f, challenge) == protocol::DecodeError::kOk) {
      const auto asked = requested_.find(challenge.tag);
      if (asked == requested_.end()) continue;  // not ours to answer
      ++asked->second;
      challenges_[challenge.tag] = challenge;
    } else if (protocol::decode(f, status) == protocol::DecodeError::kOk) {
      status_ = status;
    } else if (protocol::decode(f, heartbeat) == protocol::DecodeError::kOk) {
      heartbeat_ = heartbeat;
    } else if (protocol::decode(f, result) == protocol::DecodeError::kOk) {
      results_.items[static_cast<std::size_t>(result.item)] = result;
      results_.frames[static_cast<std::size_t>(result.item)] = f;
    }
  }
}

std::optional<protocol::AckFrame> HostNode::ack(std::uint8_t tag) const {
  const auto found = acks_.find(tag);
  if (found == acks_.end()) return std::nullopt;
  return found->second;
}

}  // namespace psocal::sim
