// Texts of the protocol's bit sets for logs and tool output, and frame conversions
// between the HAL's CanFrame and the codec's Frame.
#pragma once

#include "psocal/protocol/hal_frames.hpp"

#include "psocal/hal/can_link.hpp"
#include "psocal/protocol/codec.hpp"

#include <string>

namespace psocal::linux_board {

/// "pass", or the failed checks joined by '+' ("residual_too_high+too_few_poses").
std::string verdict_text(std::uint8_t verdict);
/// The set flag names joined by ',' ("calibration_valid,unlocked"); "" for none. The names of
/// the enumerations themselves are protocol::to_string's (messages.hpp).
std::string flags_text(std::uint8_t flags);

using protocol::to_protocol;
/// The link's view of a codec frame (no timestamp).
inline hal::CanFrame to_link(const protocol::Frame& frame) { return protocol::to_hal(frame); }

}  // namespace psocal::linux_board
