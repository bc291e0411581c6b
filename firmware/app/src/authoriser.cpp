#include "psocal/firmware/authoriser.hpp"

namespace psocal::firmware {

using protocol::AckCode;

void Authoriser::configure(const AuthConfig& config, std::uint8_t node_id, std::uint32_t unit_id) {
  config_ = config;
  node_id_ = node_id;
  unit_id_ = unit_id;
  challenge_open_ = false;
  locked_out_until_us_ = 0;
  consecutive_failures_ = 0;
}

bool Authoriser::interlocked() {
  if (!(config_.modes & kAuthInterlock)) return false;
  bool asserted = false;
  return io_.read(hal::LineRole::kServiceInterlock, asserted) == hal::Result::kOk && asserted;
}

AckCode Authoriser::challenge(std::uint64_t now_us, const protocol::AuthRequest& request,
                              protocol::AuthChallengeFrame& out) {
  if (!(config_.modes & kAuthChallenge) || mac_ == nullptr) return AckCode::kBadState;
  if (now_us < locked_out_until_us_) return AckCode::kRateLimited;
  challenge_open_ = false;  // the old one is gone whatever happens next
  protocol::AuthRequest r = request;
  r.node_id = node_id_;
  r.unit_id = unit_id_;
  if (entropy_ == nullptr ||
      entropy_->fill(r.challenge, protocol::kChallengeBytes) != hal::Result::kOk) {
    return AckCode::kEntropyUnavailable;
  }
  request_ = r;
  challenge_open_ = true;
  challenge_expires_us_ = now_us + std::uint64_t{config_.challenge_ms} * 1000u;
  for (std::size_t i = 0; i < protocol::kChallengeBytes; ++i) out.challenge[i] = r.challenge[i];
  return AckCode::kOk;
}

bool Authoriser::open(protocol::Opcode& opcode) const {
  if (!challenge_open_) return false;
  opcode = request_.opcode;
  return true;
}

AckCode Authoriser::respond(std::uint64_t now_us, const protocol::AuthResponseFrame& response,
                            std::uint32_t record_counter,
                            const std::uint8_t (&subject)[protocol::kAuthSubjectSize],
                            protocol::CommandFrame& authorised) {
  if (!(config_.modes & kAuthChallenge) || mac_ == nullptr) return AckCode::kBadState;
  if (now_us < locked_out_until_us_) return AckCode::kRateLimited;
  const bool was_open = challenge_open_;
  challenge_open_ = false;  // single use, right or wrong
  if (!was_open || now_us >= challenge_expires_us_) return AckCode::kBadState;
  bool same = record_counter == request_.record_counter;
  for (std::size_t i = 0; i < protocol::kAuthSubjectSize; ++i) {
    same = same && subject[i] == request_.subject[i];
  }
  if (!same) return AckCode::kStale;
  std::uint8_t message[protocol::kAuthMessageSize];
  protocol::authorisation_message(request_, message);
  std::uint8_t expected[hal::kMacSize];
  if (mac_->mac(message, sizeof message, expected) != hal::Result::kOk) return AckCode::kBadState;
  std::uint8_t difference = 0;  // constant time: no early exit on the first wrong byte
  for (std::size_t i = 0; i < protocol::kResponseBytes; ++i) {
    difference = static_cast<std::uint8_t>(difference | (expected[i] ^ response.mac[i]));
  }
  if (difference != 0) {
    ++failures_total_;
    const std::uint32_t shift = consecutive_failures_ < 16 ? consecutive_failures_ : 16;
    std::uint64_t backoff = std::uint64_t{config_.backoff_ms} << shift;
    if (backoff > config_.max_backoff_ms) backoff = config_.max_backoff_ms;
    ++consecutive_failures_;
    locked_out_until_us_ = now_us + backoff * 1000u;
    return AckCode::kNotAuthorised;
  }
  consecutive_failures_ = 0;
  authorised = protocol::CommandFrame{};
  authorised.opcode = request_.opcode;
  authorised.tag = response.tag;
  for (std::size_t i = 0; i < protocol::kAuthArgBytes; ++i) authorised.arg[i] = request_.args[i];
  return AckCode::kOk;
}

}  // namespace psocal::firmware
