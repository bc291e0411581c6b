// Encodes and decodes every psocal frame (no heap, no exceptions). The layouts are little-
// endian (Intel) bit fields, as dbc/psocal.dbc describes them.
#pragma once

#include "psocal/protocol/messages.hpp"

#include <cstdint>

namespace psocal::protocol {

/// A classic CAN frame as the codec sees it.
struct Frame {
  std::uint32_t id = 0;     ///< 11-bit identifier.
  std::uint8_t length = 0;  ///< 0..8.
  std::uint8_t data[8] = {};
};

/// Why a frame did not decode.
enum class DecodeError : std::uint8_t {
  kOk = 0,
  kWrongFunction,  ///< The identifier is not this frame type's (any node; the caller filters
                   ///< nodes with node_of), or not an 11-bit identifier.
  kBadLength,      ///< Not the frame type's length.
  kOutOfRange,     ///< A field holds a value the protocol does not define.
};

/// "ok", "wrong_function", "bad_length", "out_of_range".
constexpr const char* to_string(DecodeError error) {
  switch (error) {
    case DecodeError::kOk: return "ok";
    case DecodeError::kWrongFunction: return "wrong_function";
    case DecodeError::kBadLength: return "bad_length";
    case DecodeError::kOutOfRange: return "out_of_range";
  }
  return "unknown";
}

/// Identifier of `function` for `node` (node <= kMaxNodeId).
constexpr std::uint32_t frame_id(Function function, std::uint8_t node) {
  return (static_cast<std::uint32_t>(function) << 4) | (node & 0x0Fu);
}
/// Identifier of the result frame carrying `item` for `node` (function kResult + item).
constexpr std::uint32_t result_frame_id(ResultItem item, std::uint8_t node) {
  return ((static_cast<std::uint32_t>(Function::kResult) + static_cast<std::uint32_t>(item)) << 4) |
         (node & 0x0Fu);
}
/// The node an identifier addresses.
constexpr std::uint8_t node_of(std::uint32_t id) { return static_cast<std::uint8_t>(id & 0x0Fu); }
/// The function an identifier carries.
constexpr std::uint8_t function_of(std::uint32_t id) {
  return static_cast<std::uint8_t>((id >> 4) & 0x7Fu);
}

// Each encode returns the complete frame (identifier, length 8, data) for `node`: numbers
// beyond a field's range are clamped to it, scaled values are rounded to the nearest step
// (NaN encodes as 0, a NaN sigma as its largest value) and enumerations are written raw, so
// an undefined one reaches the bus as a frame every decoder refuses. Each decode checks the
// identifier's function, then the length, then the ranges, and leaves `out` untouched on
// error. Reserved bits are written 0 and ignored when read.
Frame encode(const PulseFrame& m, std::uint8_t node);
Frame encode(const CommandFrame& m, std::uint8_t node);
Frame encode(const AckFrame& m, std::uint8_t node);
Frame encode(const AuthChallengeFrame& m, std::uint8_t node);
Frame encode(const AuthResponseFrame& m, std::uint8_t node);
Frame encode(const StatusFrame& m, std::uint8_t node);
Frame encode(const HeartbeatFrame& m, std::uint8_t node);
Frame encode(const ResultFrame& m, std::uint8_t node);
Frame encode(const ForceFrame& m, std::uint8_t node);
Frame encode(const TemperatureFrame& m, std::uint8_t node);
Frame encode(const ThermalModelFrame& m, std::uint8_t node);

DecodeError decode(const Frame& f, PulseFrame& out);
DecodeError decode(const Frame& f, CommandFrame& out);
DecodeError decode(const Frame& f, AckFrame& out);
DecodeError decode(const Frame& f, AuthChallengeFrame& out);
DecodeError decode(const Frame& f, AuthResponseFrame& out);
DecodeError decode(const Frame& f, StatusFrame& out);
DecodeError decode(const Frame& f, HeartbeatFrame& out);
DecodeError decode(const Frame& f, ResultFrame& out);
DecodeError decode(const Frame& f, ForceFrame& out);
DecodeError decode(const Frame& f, TemperatureFrame& out);
DecodeError decode(const Frame& f, ThermalModelFrame& out);

}  // namespace psocal::protocol
