#include "psocal/linux/protocol_text.hpp"

namespace psocal::linux_board {

const char* state_name(protocol::UnitState state) {
  using protocol::UnitState;
  switch (state) {
    case UnitState::kBoot: return "boot";
    case UnitState::kIdle: return "idle";
    case UnitState::kCollecting: return "collecting";
    case UnitState::kSolving: return "solving";
    case UnitState::kAwaitingCommit: return "awaiting_commit";
    case UnitState::kStoring: return "storing";
    case UnitState::kFault: return "fault";
  }
  return "unknown";
}

const char* ack_code_name(protocol::AckCode code) {
  using protocol::AckCode;
  switch (code) {
    case AckCode::kOk: return "ok";
    case AckCode::kBusy: return "busy";
    case AckCode::kBadState: return "bad_state";
    case AckCode::kBadArgument: return "bad_argument";
    case AckCode::kNotAuthorised: return "not_authorised";
    case AckCode::kUnknownCommand: return "unknown_command";
    case AckCode::kBadLength: return "bad_length";
    case AckCode::kRateLimited: return "rate_limited";
    case AckCode::kStorageError: return "storage_error";
    case AckCode::kNoCalibration: return "no_calibration";
    case AckCode::kEntropyUnavailable: return "entropy_unavailable";
    case AckCode::kStale: return "stale";
  }
  return "unknown";
}

const char* opcode_name(protocol::Opcode opcode) {
  using protocol::Opcode;
  switch (opcode) {
    case Opcode::kStartCalibration: return "start_calibration";
    case Opcode::kAbort: return "abort";
    case Opcode::kStatusRequest: return "status_request";
    case Opcode::kReadParameters: return "read_parameters";
    case Opcode::kCommit: return "commit";
    case Opcode::kRevert: return "revert";
    case Opcode::kFactoryReset: return "factory_reset";
    case Opcode::kAuthChallenge: return "auth_challenge";
  }
  return "unknown";
}

std::string verdict_text(std::uint8_t verdict) {
  if (verdict == 0) return "pass";
  static const char* const kChecks[] = {"residual_too_high", "parameter_out_of_bounds",
                                        "poorly_conditioned", "too_few_poses"};
  std::string out;
  for (unsigned bit = 0; bit < 8; ++bit) {
    if (!(verdict & (1u << bit))) continue;
    if (!out.empty()) out += '+';
    out += bit < 4 ? kChecks[bit] : "bit" + std::to_string(bit);
  }
  return out;
}

std::string flags_text(std::uint8_t flags) {
  static const char* const kFlags[] = {"calibration_valid", "suspect", "unlocked",
                                       "candidate_ready", "result_pending"};
  std::string out;
  for (unsigned bit = 0; bit < 5; ++bit) {
    if (!(flags & (1u << bit))) continue;
    if (!out.empty()) out += ',';
    out += kFlags[bit];
  }
  return out;
}

const char* result_item_name(protocol::ResultItem item) {
  static const char* const kItems[] = {"Ka11", "Ka12", "Ka13", "Ka22", "Ka23",
                                       "Ka33", "Dax",  "Day",  "Daz",  "quality", "certificate"};
  const auto index = static_cast<std::size_t>(item);
  return index < protocol::kResultItems ? kItems[index] : "unknown";
}

}  // namespace psocal::linux_board
