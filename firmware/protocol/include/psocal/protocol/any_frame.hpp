// The one decoder that identifies any psocal frame, for monitors and logs that see every
// frame on the bus (candump descriptions, psocalctl monitor, the simulator's traffic view).
#pragma once

#include "psocal/protocol/codec.hpp"

#include <cstdint>

namespace psocal::protocol {

/// The function a psocal identifier carries (every result item as kResult); false for an
/// identifier no psocal frame uses (any node, 11 bits only).
bool psocal_function(std::uint32_t id, Function& out);

/// Whether some psocal frame type uses identifier `id`.
inline bool is_psocal_id(std::uint32_t id) {
  Function function{};
  return psocal_function(id, function);
}

/// Any psocal frame, decoded: `function` says which member holds it; the others stay default.
struct AnyFrame {
  Function function = Function::kPulse;
  std::uint8_t node = 0;  ///< The node the identifier addresses.
  PulseFrame pulse;
  CommandFrame command;
  AckFrame ack;
  AuthChallengeFrame auth_challenge;
  AuthResponseFrame auth_response;
  StatusFrame status;
  HeartbeatFrame heartbeat;
  ResultFrame result;
  ForceFrame force;
  TemperatureFrame temperature;
  ThermalModelFrame thermal_model;
};

/// Decodes whatever psocal frame `f` is: kWrongFunction for an identifier no psocal frame
/// uses, otherwise that frame type's own decode result. `out` is untouched on error.
DecodeError decode_any(const Frame& f, AnyFrame& out);

}  // namespace psocal::protocol
