// Bus traffic in the formats of Linux can-utils: candump's screen format, and its log format
// (candump -l), which canplayer replays; plus a short decoding of psocal frames.
#pragma once

#include "psocal/hal/can_link.hpp"

#include <cstdint>
#include <optional>
#include <string>

namespace psocal::sim {

/// Epoch seconds that simulated time 0 is logged as, so logs look like real captures.
constexpr std::uint64_t kLogEpochSeconds = 1700000000;

/// candump's screen line: "  vcan0  303   [8]  02 00 00 00 00 00 00 00".
std::string candump_line(const hal::CanFrame& frame, const std::string& interface = "vcan0");

/// candump -l's line for a frame seen at `time_us` after the log epoch:
/// "(1700000000.000000) vcan0 303#0200000000000000".
std::string candump_log_line(const hal::CanFrame& frame, std::uint64_t time_us,
                             const std::string& interface = "vcan0");

/// A frame read back from a candump -l line.
struct LoggedFrame {
  std::uint64_t seconds = 0;       ///< Timestamp, whole seconds.
  std::uint32_t microseconds = 0;  ///< Timestamp, fraction.
  std::string interface;
  hal::CanFrame frame{};
};

/// Parses one candump -l line of a classic frame with a standard identifier; nullopt when
/// the line is not one.
std::optional<LoggedFrame> parse_candump_log_line(const std::string& line);

/// A short account of a psocal frame (protocol::decode_any; protocol::is_psocal_id says
/// whether an identifier is one) ("status: collecting, 3 poses, next: x axis up"), or
/// an empty string when the identifier is not a psocal frame or does not decode.
std::string describe_frame(const hal::CanFrame& frame);

}  // namespace psocal::sim
