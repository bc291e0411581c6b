// Names of the protocol's enumerations for logs and tool output, and frame conversions
// between the HAL's CanFrame and the codec's Frame.
#pragma once

#include "psocal/protocol/hal_frames.hpp"

#include "psocal/hal/can_link.hpp"
#include "psocal/protocol/codec.hpp"

#include <string>

namespace psocal::linux_board {

/// "idle", "collecting", ...; "unknown" for an undefined value.
const char* state_name(protocol::UnitState state);
/// "ok", "not_authorised", ...
const char* ack_code_name(protocol::AckCode code);
/// "start_calibration", "commit", ...
const char* opcode_name(protocol::Opcode opcode);
/// "pass", or the failed checks joined by '+' ("residual_too_high+too_few_poses").
std::string verdict_text(std::uint8_t verdict);
/// The set flag names joined by ',' ("calibration_valid,unlocked"); "" for none.
std::string flags_text(std::uint8_t flags);
/// "Ka11", ..., "Daz", "quality".
const char* result_item_name(protocol::ResultItem item);

using protocol::to_protocol;
/// The link's view of a codec frame (no timestamp).
inline hal::CanFrame to_link(const protocol::Frame& frame) { return protocol::to_hal(frame); }

}  // namespace psocal::linux_board
