#include "psocal/firmware/authoriser.hpp"

namespace psocal::firmware {

using protocol::AckCode;

void Authoriser::configure(const AuthConfig& config, std::uint8_t node_id) {
  config_ = config;
  node_id_ = node_id;
  challenge_open_ = false;
  unlocked_until_us_ = 0;
  locked_out_until_us_ = 0;
  consecutive_failures_ = 0;
}

bool Authoriser::unlocked(std::uint64_t now_us) {
  if (config_.modes & kAuthInterlock) {
    bool asserted = false;
    if (io_.read(hal::LineRole::kServiceInterlock, asserted) == hal::Result::kOk && asserted) {
      return true;
    }
  }
  return (config_.modes & kAuthChallenge) && now_us < unlocked_until_us_;
}

AckCode Authoriser::challenge(std::uint64_t now_us, std::uint32_t random, std::uint32_t& out) {
  if (!(config_.modes & kAuthChallenge) || mac_ == nullptr) return AckCode::kBadState;
  if (now_us < locked_out_until_us_) return AckCode::kRateLimited;
  challenge_ = random;
  challenge_open_ = true;
  challenge_expires_us_ = now_us + std::uint64_t{config_.challenge_ms} * 1000u;
  out = challenge_;
  return AckCode::kOk;
}

AckCode Authoriser::respond(std::uint64_t now_us, const std::uint8_t (&response)[6]) {
  if (!(config_.modes & kAuthChallenge) || mac_ == nullptr) return AckCode::kBadState;
  if (now_us < locked_out_until_us_) return AckCode::kRateLimited;
  if (!challenge_open_ || now_us >= challenge_expires_us_) {
    challenge_open_ = false;
    return AckCode::kBadState;
  }
  challenge_open_ = false;  // single use, right or wrong
  static constexpr char kLabel[] = "psocal-auth";
  std::uint8_t message[sizeof kLabel - 1 + 1 + 4];
  for (std::size_t i = 0; i < sizeof kLabel - 1; ++i) message[i] = static_cast<std::uint8_t>(kLabel[i]);
  message[11] = node_id_;
  for (int i = 0; i < 4; ++i) message[12 + i] = static_cast<std::uint8_t>(challenge_ >> (8 * i));
  std::uint8_t expected[hal::kMacSize];
  if (mac_->mac(message, sizeof message, expected) != hal::Result::kOk) return AckCode::kBadState;
  std::uint8_t difference = 0;  // constant time: no early exit on the first wrong byte
  for (int i = 0; i < 6; ++i) difference = static_cast<std::uint8_t>(difference | (expected[i] ^ response[i]));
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
  unlocked_until_us_ = now_us + std::uint64_t{config_.unlock_ms} * 1000u;
  return AckCode::kOk;
}

}  // namespace psocal::firmware
