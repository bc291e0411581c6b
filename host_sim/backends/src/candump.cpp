#include "psocal/sim/backends/candump.hpp"

#include "psocal/protocol/any_frame.hpp"
#include "psocal/schedule.hpp"
#include "psocal/status.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>

#include "psocal/protocol/hal_frames.hpp"

namespace psocal::sim {
namespace {

using protocol::Function;

using protocol::to_protocol;

std::string flags_text(std::uint8_t flags) {
  std::string s;
  for (unsigned bit = 0; bit < 8; ++bit) {
    const char* name = protocol::to_string(static_cast<protocol::StatusFlags>(1u << bit));
    if (!(flags & (1u << bit)) || name == nullptr) continue;
    if (!s.empty()) s += ",";
    s += name;
  }
  return s.empty() ? "-" : s;
}

template <typename... Args>
std::string format(const char* pattern, Args... args) {
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, pattern, args...);
  return buffer;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

}  // namespace

std::string candump_line(const hal::CanFrame& frame, const std::string& interface) {
  std::string line = "  " + interface +
                     format("  %03X   [%u] ", static_cast<unsigned>(frame.id),
                            static_cast<unsigned>(frame.length));
  for (std::uint8_t i = 0; i < frame.length && i < 8; ++i) {
    line += format(" %02X", static_cast<unsigned>(frame.data[i]));
  }
  return line;
}

std::string candump_log_line(const hal::CanFrame& frame, std::uint64_t time_us,
                             const std::string& interface) {
  const unsigned long long seconds = kLogEpochSeconds + time_us / 1000000u;
  const unsigned long micro = static_cast<unsigned long>(time_us % 1000000u);
  std::string line = format("(%llu.%06lu) ", seconds, micro) + interface +
                     format(" %03X#", static_cast<unsigned>(frame.id));
  for (std::uint8_t i = 0; i < frame.length && i < 8; ++i) {
    line += format("%02X", static_cast<unsigned>(frame.data[i]));
  }
  return line;
}

std::optional<LoggedFrame> parse_candump_log_line(const std::string& line) {
  // (seconds.micro) interface id#data
  LoggedFrame out;
  if (line.size() < 4 || line[0] != '(') return std::nullopt;
  const std::size_t dot = line.find('.');
  const std::size_t close = line.find(')');
  if (dot == std::string::npos || close == std::string::npos || dot > close) return std::nullopt;
  const std::string seconds = line.substr(1, dot - 1);
  const std::string micro = line.substr(dot + 1, close - dot - 1);
  auto digits = [](const std::string& s) {
    return !s.empty() &&
           std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
  };
  if (!digits(seconds) || !digits(micro) || micro.size() != 6) return std::nullopt;
  out.seconds = std::strtoull(seconds.c_str(), nullptr, 10);
  out.microseconds = static_cast<std::uint32_t>(std::strtoul(micro.c_str(), nullptr, 10));
  if (close + 1 >= line.size() || line[close + 1] != ' ') return std::nullopt;
  const std::size_t space = line.find(' ', close + 2);
  if (space == std::string::npos) return std::nullopt;
  out.interface = line.substr(close + 2, space - close - 2);
  const std::string frame = line.substr(space + 1);
  const std::size_t hash = frame.find('#');
  if (hash != 3) return std::nullopt;  // standard identifiers are three hex digits
  std::uint32_t id = 0;
  for (std::size_t i = 0; i < hash; ++i) {
    const int v = hex_value(frame[i]);
    if (v < 0) return std::nullopt;
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  const std::string data = frame.substr(hash + 1);
  if (data.size() % 2 != 0 || data.size() > 16 || id > 0x7FFu) return std::nullopt;
  out.frame.id = id;
  out.frame.length = static_cast<std::uint8_t>(data.size() / 2);
  for (std::size_t i = 0; i < data.size() / 2; ++i) {
    const int hi = hex_value(data[2 * i]);
    const int lo = hex_value(data[2 * i + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    out.frame.data[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  return out;
}

namespace {

std::string describe(const protocol::CommandFrame& command) {
  std::string s = format("command %s, tag %u", protocol::to_string(command.opcode),
                         static_cast<unsigned>(command.tag));
  if (command.opcode == protocol::Opcode::kReadParameters) {
    s += command.arg[0] == 1 ? ", pending result" : ", active calibration";
  } else if (command.opcode == protocol::Opcode::kAuthChallenge) {
    s += std::string(", for ") + protocol::to_string(static_cast<protocol::Opcode>(command.arg[0]));
  }
  return s;
}

std::string describe(const protocol::AuthChallengeFrame& challenge) {
  std::string s = format("auth challenge, tag %u:", static_cast<unsigned>(challenge.tag));
  for (std::uint8_t b : challenge.challenge) s += format(" %02X", static_cast<unsigned>(b));
  return s;
}

std::string describe(const protocol::AckFrame& ack) {
  std::string s = format("ack %s, tag %u: %s", protocol::to_string(ack.opcode),
                         static_cast<unsigned>(ack.tag), protocol::to_string(ack.code));
  if (ack.opcode == protocol::Opcode::kAuthChallenge && ack.code == protocol::AckCode::kOk) {
    s += format(", bound to record counter %u", static_cast<unsigned>(ack.detail));
  } else if (ack.detail != 0) {
    s += format(" (%s)", to_string(static_cast<Status>(ack.detail)));
  }
  return s;
}

std::string describe(const protocol::StatusFrame& status) {
  std::string s =
      format("status: %s, %u/%u poses, %u %%", protocol::to_string(status.state),
             static_cast<unsigned>(status.poses_accepted), static_cast<unsigned>(status.poses_seen),
             static_cast<unsigned>(status.progress));
  if (status.next_pose < kSchedulePoses) {
    s += std::string(", next: ") + schedule_pose_name(status.next_pose);
  }
  s += ", flags " + flags_text(status.flags);
  if (status.last_error != 0) {
    s += std::string(", last error ") + to_string(static_cast<Status>(status.last_error));
  }
  return s;
}

std::string describe(const protocol::ResultFrame& result) {
  if (result.item == protocol::ResultItem::kQuality) {
    return format("result quality: residual %.2f ug, %u poses, verdict %s", result.value,
                  static_cast<unsigned>(result.poses), result.verdict == 0 ? "pass" : "FAIL");
  }
  if (result.item == protocol::ResultItem::kCertificate) {
    if (!(result.certificate_flags & protocol::kCertificateKnown)) {
      return "result certificate: none (stored record)";
    }
    return format(
        "result certificate: %s, better fits within %.2f sigma, gap %.1e, "
        "rejected poses 0x%04x%s",
        result.certificate_flags & protocol::kCertified ? "certified" : "NOT certified",
        result.region_sigma, result.relative_gap, static_cast<unsigned>(result.rejected_poses),
        result.certificate_flags & protocol::kSwarmRan ? ", swarm ran" : "");
  }
  return format("result %s = %.3f +- %.3f", protocol::to_string(result.item), result.value,
                result.sigma);
}

std::string describe(const protocol::TemperatureFrame& temperature) {
  std::string s = temperature.state == protocol::TemperatureState::kOk
                      ? format("temperature: %.2f C", temperature.temperature_c)
                      : std::string("temperature: ") + protocol::to_string(temperature.state);
  if (temperature.flags & protocol::kTemperatureRangeKnown) {
    s += format(", calibration %.2f .. %.2f C", temperature.range_min_c, temperature.range_max_c);
    if (temperature.flags & protocol::kTemperatureOutsideRange) s += ", OUTSIDE";
    if (temperature.flags & protocol::kTemperatureModelApplied) s += ", model applied";
    if (temperature.flags & protocol::kTemperatureModelAside) s += ", model set aside";
  } else {
    s += ", calibration range unknown";
  }
  return s;
}

std::string describe(const protocol::ThermalModelFrame& m) {
  if (m.change == protocol::ModelChange::kErased) return "thermal model: erased";
  std::string s =
      format("thermal model: %s, %.2f .. %.2f C, %u points, orders", protocol::to_string(m.change),
             m.min_c, m.max_c, static_cast<unsigned>(m.points));
  for (std::uint8_t order : m.order) s += format(" %u", static_cast<unsigned>(order));
  if (m.record_kept) s += ", record kept";
  return s;
}

}  // namespace

std::string describe_frame(const hal::CanFrame& frame) {
  protocol::AnyFrame any;
  if (protocol::decode_any(to_protocol(frame), any) != protocol::DecodeError::kOk) return "";
  switch (any.function) {
    case Function::kPulse:
      return format("pulse: %d %d %d counts, seq %u", any.pulse.counts[0], any.pulse.counts[1],
                    any.pulse.counts[2], static_cast<unsigned>(any.pulse.sequence));
    case Function::kCommand: return describe(any.command);
    case Function::kAck: return describe(any.ack);
    case Function::kAuthChallenge: return describe(any.auth_challenge);
    case Function::kAuthResponse:
      return format("auth response, tag %u", static_cast<unsigned>(any.auth_response.tag));
    case Function::kStatus: return describe(any.status);
    case Function::kHeartbeat:
      return format(
          "heartbeat: %s, flags %s, up %u s, record %u", protocol::to_string(any.heartbeat.state),
          flags_text(any.heartbeat.flags).c_str(), static_cast<unsigned>(any.heartbeat.uptime_s),
          static_cast<unsigned>(any.heartbeat.record_counter));
    case Function::kResult: return describe(any.result);
    case Function::kForce:
      return format("force: %.4f %.4f %.4f g", any.force.f[0], any.force.f[1], any.force.f[2]);
    case Function::kTemperature: return describe(any.temperature);
    case Function::kThermalModel: return describe(any.thermal_model);
  }
  return "";
}

}  // namespace psocal::sim
