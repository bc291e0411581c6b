#include "psocal/host/host_client.hpp"

#include "psocal/protocol/auth_response.hpp"
#include "psocal/protocol/hal_frames.hpp"

#include <algorithm>
#include <limits>

namespace psocal::host {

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

HostClient::HostClient(hal::CanLink& link, std::uint8_t unit_node, std::uint8_t first_tag)
    : link_(link), node_(unit_node), next_tag_(first_tag == 0 ? 1 : first_tag) {}

std::uint8_t HostClient::take_tag() {
  const std::uint8_t tag = next_tag_++;
  if (next_tag_ == 0) next_tag_ = 1;  // 0 stays unused, so a zeroed frame never matches
  acks_.erase(tag);
  requested_.erase(tag);
  challenges_.erase(tag);
  return tag;
}

void HostClient::send_frame(const protocol::Frame& f) {
  link_.send(protocol::to_hal(f));  // a busy link queues it; the caller's loop flushes
}

std::uint8_t HostClient::send(protocol::Opcode opcode, const std::array<std::uint8_t, 6>& args) {
  protocol::CommandFrame command;
  command.opcode = opcode;
  command.tag = take_tag();
  std::copy(args.begin(), args.end(), command.arg);
  if (opcode == protocol::Opcode::kAuthChallenge) requested_[command.tag] = 0;
  send_frame(protocol::encode(command, node_));
  return command.tag;
}

std::optional<std::uint8_t> HostClient::respond(const protocol::AuthRequest& request,
                                                hal::MessageAuthenticator& key) {
  protocol::AuthResponseFrame response;
  if (protocol::auth_response_mac(key, request, response.mac) != hal::Result::kOk) {
    return std::nullopt;
  }
  response.tag = take_tag();
  send_frame(protocol::encode(response, node_));
  return response.tag;
}

int HostClient::challenges_for(std::uint8_t tag) const {
  const auto asked = requested_.find(tag);
  return asked == requested_.end() ? 0 : asked->second;
}

std::optional<protocol::AuthChallengeFrame> HostClient::challenge(std::uint8_t tag) const {
  if (challenges_for(tag) != 1) return std::nullopt;
  return challenges_.at(tag);
}

void HostClient::tick() {
  hal::CanFrame frame;
  while (link_.receive(frame)) take(frame);
}

std::optional<protocol::AnyFrame> HostClient::take(const hal::CanFrame& frame) {
  if (protocol::node_of(frame.id) != node_) return std::nullopt;
  const protocol::Frame f = protocol::to_protocol(frame);
  protocol::AnyFrame any;
  if (protocol::decode_any(f, any) != protocol::DecodeError::kOk) return std::nullopt;
  switch (any.function) {
    case protocol::Function::kAck: acks_[any.ack.tag] = any.ack; break;
    case protocol::Function::kAuthChallenge: {
      const auto asked = requested_.find(any.auth_challenge.tag);
      if (asked == requested_.end()) break;  // not ours to answer
      ++asked->second;
      challenges_[any.auth_challenge.tag] = any.auth_challenge;
      break;
    }
    case protocol::Function::kStatus:
      status_ = any.status;
      ++statuses_received_;
      break;
    case protocol::Function::kHeartbeat: heartbeat_ = any.heartbeat; break;
    case protocol::Function::kTemperature:
      temperature_ = any.temperature;
      ++temperatures_received_;
      break;
    case protocol::Function::kResult:
      results_.items[static_cast<std::size_t>(any.result.item)] = any.result;
      results_.frames[static_cast<std::size_t>(any.result.item)] = f;
      break;
    default: break;  // frames the host sends, or ones it has no use for
  }
  return any;
}

std::optional<protocol::AckFrame> HostClient::ack(std::uint8_t tag) const {
  const auto found = acks_.find(tag);
  if (found == acks_.end()) return std::nullopt;
  return found->second;
}

std::optional<protocol::AckFrame> HostClient::wait_ack(AnswerWait& wait, std::uint8_t tag,
                                                       protocol::Opcode opcode, const char* what) {
  const auto answered = [&] {
    const auto a = ack(tag);
    return a && a->opcode == opcode;
  };
  if (!wait.until(answered, what)) return std::nullopt;
  return ack(tag);
}

std::optional<protocol::AckFrame> HostClient::command(AnswerWait& wait, protocol::Opcode opcode,
                                                      const std::array<std::uint8_t, 6>& args) {
  return wait_ack(wait, send(opcode, args), opcode, "an ack");
}

AuthOutcome HostClient::authorise(AnswerWait& wait, protocol::Opcode opcode, std::uint8_t arg0,
                                  std::uint32_t unit_id, hal::MessageAuthenticator& key) {
  protocol::AuthRequest request;
  request.node_id = node_;
  request.unit_id = unit_id;
  request.opcode = opcode;
  request.args[0] = arg0;
  if (opcode == protocol::Opcode::kCommit && !results_.subject(request.subject)) {
    return {AuthStep::kNoResultToBind, {}};
  }
  const std::uint8_t tag =
      send(protocol::Opcode::kAuthChallenge, {static_cast<std::uint8_t>(opcode), arg0, 0, 0, 0, 0});
  const auto granted = wait_ack(wait, tag, protocol::Opcode::kAuthChallenge, "the challenge's ack");
  if (!granted) return {AuthStep::kChallengeUnanswered, {}};
  if (granted->code != protocol::AckCode::kOk) return {AuthStep::kChallengeRefused, *granted};
  const int challenges = challenges_for(tag);
  if (challenges != 1) {
    return {challenges == 0 ? AuthStep::kNoChallenge : AuthStep::kManyChallenges, {}};
  }
  const protocol::AuthChallengeFrame& challenge = challenges_.at(tag);
  request.record_counter = granted->detail;
  std::copy(challenge.challenge, challenge.challenge + protocol::kChallengeBytes,
            request.challenge);
  const auto response_tag = respond(request, key);
  if (!response_tag) return {AuthStep::kKeyCannotSign, {}};
  const auto done = wait_ack(wait, *response_tag, opcode, "the response's ack");
  if (!done) return {AuthStep::kResponseUnanswered, {}};
  return {AuthStep::kRan, *done};
}

}  // namespace psocal::host
