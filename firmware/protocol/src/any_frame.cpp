#include "psocal/protocol/any_frame.hpp"

namespace psocal::protocol {

bool psocal_function(std::uint32_t id, Function& out) {
  if (id > 0x7FFu) return false;
  const std::uint8_t function = function_of(id);
  const auto first_result = static_cast<std::uint8_t>(Function::kResult);
  if (function >= first_result && function < first_result + kResultItems) {
    out = Function::kResult;
    return true;
  }
  switch (static_cast<Function>(function)) {
    case Function::kPulse:
    case Function::kCommand:
    case Function::kAck:
    case Function::kAuthChallenge:
    case Function::kAuthResponse:
    case Function::kStatus:
    case Function::kHeartbeat:
    case Function::kForce:
    case Function::kTemperature:
    case Function::kThermalModel: out = static_cast<Function>(function); return true;
    case Function::kResult: break;  // handled above with the other result items
  }
  return false;
}

DecodeError decode_any(const Frame& f, AnyFrame& out) {
  AnyFrame decoded;
  if (!psocal_function(f.id, decoded.function)) return DecodeError::kWrongFunction;
  decoded.node = node_of(f.id);
  DecodeError error = DecodeError::kWrongFunction;
  switch (decoded.function) {
    case Function::kPulse: error = decode(f, decoded.pulse); break;
    case Function::kCommand: error = decode(f, decoded.command); break;
    case Function::kAck: error = decode(f, decoded.ack); break;
    case Function::kAuthChallenge: error = decode(f, decoded.auth_challenge); break;
    case Function::kAuthResponse: error = decode(f, decoded.auth_response); break;
    case Function::kStatus: error = decode(f, decoded.status); break;
    case Function::kHeartbeat: error = decode(f, decoded.heartbeat); break;
    case Function::kResult: error = decode(f, decoded.result); break;
    case Function::kForce: error = decode(f, decoded.force); break;
    case Function::kTemperature: error = decode(f, decoded.temperature); break;
    case Function::kThermalModel: error = decode(f, decoded.thermal_model); break;
  }
  if (error == DecodeError::kOk) out = decoded;
  return error;
}

}  // namespace psocal::protocol
