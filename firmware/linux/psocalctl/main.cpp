// psocalctl: the host-side client of a psocal unit over SocketCAN, with the unit's codec.
//
// Exit codes (docs/linux.md): 0 success; 1 bad usage; 2 CAN interface unusable; 3 no answer
// in time (unit silent, or a calibration that stopped progressing); 4 the unit refused the
// command (ack code other than ok); 5 a calibration ended without a passing result.
#include "fleet.hpp"
#include "psocal/hal/mbedtls/hmac_authenticator.hpp"
#include "psocal/hal/socketcan/socketcan_link.hpp"
#include "psocal/linux/key_file.hpp"
#include "psocal/linux/protocol_text.hpp"
#include "psocal/protocol/any_frame.hpp"
#include "psocal/protocol/auth_message.hpp"
#include "psocal/protocol/auth_response.hpp"
#include "psocal/schedule.hpp"
#include "psocal/status.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <poll.h>
#include <signal.h>
#include <unistd.h>

namespace {

using namespace psocal;
using namespace psocal::linux_board;
using nlohmann::json;
using protocol::AckCode;
using protocol::Function;
using protocol::Opcode;

enum ExitCode : int {
  kExitOk = 0,
  kExitUsage = 1,
  kExitInterface = 2,
  kExitTimeout = 3,
  kExitRefused = 4,
  kExitCalibrationFailed = 5,
};

constexpr double kMaxSeconds = 86400.0;  // longest --timeout, --stall or --duration

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::uint64_t now_ms() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                        std::chrono::steady_clock::now().time_since_epoch())
                                        .count());
}

struct Options {
  std::string interface = "can0";
  int node = 0;
  bool json_output = false;
  double timeout_s = 2.0;
  std::uint32_t unit_id = 0;
  bool wait_temperature = false;  ///< status: wait for the unit's temperature frame.
};

class Client {
 public:
  Client(std::unique_ptr<hal::SocketCanLink> link, const Options& options)
      : link_(std::move(link)), node_(static_cast<std::uint8_t>(options.node)),
        timeout_ms_(static_cast<std::uint64_t>(options.timeout_s * 1000)) {}

  std::uint8_t node() const { return node_; }
  std::uint64_t timeout_ms() const { return timeout_ms_; }

  /// Waits up to `ms` for the next frame from the unit; false on timeout or a signal.
  bool next(hal::CanFrame& out, std::uint64_t ms) {
    const std::uint64_t deadline = now_ms() + ms;
    for (;;) {
      if (link_->receive(out)) return true;
      const std::uint64_t now = now_ms();
      if (now >= deadline || g_stop) return false;
      pollfd p{link_->fd(), POLLIN, 0};
      ::poll(&p, 1, static_cast<int>(std::min<std::uint64_t>(deadline - now, 100)));
    }
  }

  /// Sends a command and waits for its ack (matched by opcode and tag).
  std::optional<protocol::AckFrame> command(Opcode opcode, const std::uint8_t* args = nullptr) {
    protocol::CommandFrame c;
    c.opcode = opcode;
    c.tag = next_tag();
    if (args) for (int i = 0; i < 6; ++i) c.arg[i] = args[i];
    send(protocol::encode(c, node_));
    return wait_ack(c.tag, opcode);
  }

  /// Sends any frame to the unit.
  void send(const protocol::Frame& frame) {
    link_->send(to_link(frame));
    link_->flush();
  }
  /// A tag not used by this client before (until it wraps).
  std::uint8_t next_tag() { return last_tag_ = ++tag_; }
  /// The tag of the last command sent.
  std::uint8_t last_tag() const { return last_tag_; }

  /// Waits for the ack of `opcode` with `tag`, keeping what else arrives in the backlog.
  std::optional<protocol::AckFrame> wait_ack(std::uint8_t tag, Opcode opcode) {
    const std::uint64_t deadline = now_ms() + timeout_ms_;
    hal::CanFrame frame;
    while (now_ms() < deadline && next(frame, deadline - now_ms())) {
      remember(frame);
      protocol::AckFrame ack;
      if (protocol::node_of(frame.id) == node_ &&
          protocol::decode(to_protocol(frame), ack) == protocol::DecodeError::kOk &&
          ack.tag == tag && ack.opcode == opcode) {
        return ack;
      }
    }
    return std::nullopt;
  }

  /// Frames that arrived while waiting for an ack, oldest first (results follow acks); at
  /// most kBacklog, the oldest dropped first.
  std::vector<hal::CanFrame> backlog;
  static constexpr std::size_t kBacklog = 256;

 private:
  void remember(const hal::CanFrame& frame) {
    if (backlog.size() >= kBacklog) backlog.erase(backlog.begin());
    backlog.push_back(frame);
  }
  std::unique_ptr<hal::SocketCanLink> link_;
  std::uint8_t node_;
  std::uint64_t timeout_ms_;
  std::uint8_t tag_ = static_cast<std::uint8_t>(::getpid());
  std::uint8_t last_tag_ = 0;
};

// Prints a message (text mode) or adds it to the JSON document.
void report_error(const Options& o, const std::string& message, int code) {
  if (o.json_output) {
    std::cout << json{{"error", message}, {"exit_code", code}}.dump() << "\n";
  } else {
    std::cerr << "psocalctl: " << message << "\n";
  }
}

json status_json(const protocol::StatusFrame& s) {
  json j{{"state", protocol::to_string(s.state)},
         {"poses_seen", s.poses_seen},
         {"poses_accepted", s.poses_accepted},
         {"progress", s.progress},
         {"last_error", to_string(static_cast<Status>(s.last_error))},
         {"flags", flags_text(s.flags)},
         {"counter", s.counter}};
  if (s.next_pose != 0xFF) {
    j["next_pose"] = s.next_pose;
    j["next_pose_name"] = schedule_pose_name(s.next_pose);
  }
  return j;
}

// The 0x60 frame: the reading, and the active calibration's range when the unit knows it.
json temperature_json(const protocol::TemperatureFrame& t) {
  json j{{"state", protocol::to_string(t.state)}};
  if (t.state == protocol::TemperatureState::kOk) j["temperature_c"] = t.temperature_c;
  if (t.flags & protocol::kTemperatureRangeKnown) {
    j["range_c"] = {t.range_min_c, t.range_max_c};
    j["outside_range"] = (t.flags & protocol::kTemperatureOutsideRange) != 0;
  }
  return j;
}

bool decode_temperature(const hal::CanFrame& frame, std::uint8_t node,
                        protocol::TemperatureFrame& out) {
  return protocol::node_of(frame.id) == node &&
         protocol::decode(to_protocol(frame), out) == protocol::DecodeError::kOk;
}

bool decode_status(const hal::CanFrame& frame, std::uint8_t node, protocol::StatusFrame& out) {
  return protocol::node_of(frame.id) == node &&
         protocol::decode(to_protocol(frame), out) == protocol::DecodeError::kOk;
}

// Collects the eleven result frames of one result, from `first` frames then the bus; `raw`,
// when given, receives the frames as they arrived.
bool collect_results(Client& client, std::vector<hal::CanFrame> first,
                     protocol::ResultFrame (&items)[protocol::kResultItems],
                     protocol::Frame (*raw)[protocol::kResultItems] = nullptr) {
  bool seen[protocol::kResultItems] = {};
  int count = 0;
  auto take = [&](const hal::CanFrame& frame) {
    protocol::ResultFrame r;
    if (protocol::node_of(frame.id) != client.node() ||
        protocol::decode(to_protocol(frame), r) != protocol::DecodeError::kOk) {
      return;
    }
    const auto i = static_cast<std::size_t>(r.item);
    if (!seen[i]) ++count;
    seen[i] = true;
    items[i] = r;
    if (raw) (*raw)[i] = to_protocol(frame);
  };
  for (const auto& f : first) take(f);
  const std::uint64_t deadline = now_ms() + client.timeout_ms();
  hal::CanFrame frame;
  while (count < protocol::kResultItems && now_ms() < deadline &&
         client.next(frame, deadline - now_ms())) {
    take(frame);
  }
  return count == protocol::kResultItems;
}

json results_json(const protocol::ResultFrame (&items)[protocol::kResultItems]) {
  json parameters = json::object();
  for (std::size_t i = 0; i < 9; ++i) {
    parameters[protocol::to_string(items[i].item)] = {{"value", items[i].value},
                                                   {"sigma", items[i].sigma}};
  }
  const auto& q = items[9];
  const auto& c = items[10];
  json certificate = json::object();
  certificate["known"] = (c.certificate_flags & protocol::kCertificateKnown) != 0;
  if (certificate["known"].get<bool>()) {
    json rejected = json::array();
    for (int j = 0; j < 16; ++j) {
      if (c.rejected_poses & (1u << j)) rejected.push_back(j);
    }
    certificate["certified"] = (c.certificate_flags & protocol::kCertified) != 0;
    certificate["region_sigma"] = c.region_sigma;
    certificate["relative_gap"] = c.relative_gap;
    certificate["swarm_ran"] = (c.certificate_flags & protocol::kSwarmRan) != 0;
    certificate["robust_fit"] = (c.certificate_flags & protocol::kRobustFit) != 0;
    certificate["rejected_poses"] = rejected;
    certificate["rejected_beyond_16"] = (c.certificate_flags & protocol::kRejectedBeyond16) != 0;
    certificate["ambiguous"] = (c.certificate_flags & protocol::kAmbiguous) != 0;
  }
  return {{"parameters", parameters},
          {"residual_rms_ug", q.value},
          {"poses", q.poses},
          {"verdict", verdict_text(q.verdict)},
          {"pass", q.verdict == 0},
          {"certificate", certificate}};
}

void print_results(const json& r) {
  for (auto it = r["parameters"].begin(); it != r["parameters"].end(); ++it) {
    std::printf("  %-5s %16.3f +- %.3f\n", it.key().c_str(), it.value()["value"].get<double>(),
                it.value()["sigma"].get<double>());
  }
  std::printf("  residual %.2f micro-g over %d poses, verdict %s\n",
              r["residual_rms_ug"].get<double>(), r["poses"].get<int>(),
              r["verdict"].get<std::string>().c_str());
  const json& c = r["certificate"];
  if (!c["known"].get<bool>()) {
    std::printf("  certificate: none (a stored calibration keeps no certificate)\n");
    return;
  }
  std::printf("  certificate: %s; any better fit lies within %.2f sigma; gap to the lower bound "
              "%.1e%s\n",
              c["certified"].get<bool>() ? "global optimum certified" : "NOT certified",
              c["region_sigma"].get<double>(), c["relative_gap"].get<double>(),
              c["swarm_ran"].get<bool>() ? "; swarm searched" : "");
  if (c["robust_fit"].get<bool>()) {
    std::string poses;
    for (const auto& j : c["rejected_poses"]) poses += " " + std::to_string(j.get<int>());
    std::printf("  robust fit: rejected poses%s%s%s\n", poses.empty() ? " none" : poses.c_str(),
                c["rejected_beyond_16"].get<bool>() ? " and beyond 16" : "",
                c["ambiguous"].get<bool>() ? " (ambiguous: other poses explain them as well)" : "");
  }
}

int refused(const Options& o, const char* what, const protocol::AckFrame& ack) {
  std::string message = std::string(what) + " refused: " + protocol::to_string(ack.code);
  if (ack.detail != 0) message += std::string(" (") + to_string(static_cast<Status>(ack.detail)) + ")";
  report_error(o, message, kExitRefused);
  return kExitRefused;
}

int cmd_status(Client& client, const Options& o) {
  auto ack = client.command(Opcode::kStatusRequest);
  if (!ack) {
    report_error(o, "no answer from node " + std::to_string(client.node()), kExitTimeout);
    return kExitTimeout;
  }
  if (ack->code != AckCode::kOk) return refused(o, "status_request", *ack);
  protocol::StatusFrame status;
  bool found = false;
  for (const auto& f : client.backlog) found = found || decode_status(f, client.node(), status);
  hal::CanFrame frame;
  const std::uint64_t deadline = now_ms() + client.timeout_ms();
  while (!found && now_ms() < deadline && client.next(frame, deadline - now_ms())) {
    found = decode_status(frame, client.node(), status);
  }
  if (!found) {
    report_error(o, "no status frame after the ack", kExitTimeout);
    return kExitTimeout;
  }
  json j = status_json(status);
  // The unit sends its temperature frame once a second: one already received, or (with
  // --temperature) the next within 1.5 s. No frame: a unit without a sensor, "temperature" null.
  protocol::TemperatureFrame temperature;
  bool have_temperature = false;
  for (const auto& f : client.backlog) {
    have_temperature = decode_temperature(f, client.node(), temperature) || have_temperature;
  }
  if (o.wait_temperature && !have_temperature) {
    const std::uint64_t until = now_ms() + std::min<std::uint64_t>(client.timeout_ms(), 1500);
    while (!have_temperature && now_ms() < until && client.next(frame, until - now_ms())) {
      have_temperature = decode_temperature(frame, client.node(), temperature);
    }
  }
  if (o.wait_temperature || have_temperature) {
    j["temperature"] = have_temperature ? temperature_json(temperature) : json(nullptr);
  }
  if (o.json_output) {
    std::cout << j.dump() << "\n";
  } else {
    std::printf("node %u: %s, flags [%s], last error %s\n", client.node(),
                j["state"].get<std::string>().c_str(), j["flags"].get<std::string>().c_str(),
                j["last_error"].get<std::string>().c_str());
    if (status.state == protocol::UnitState::kCollecting) {
      std::printf("  poses %u of 12, next: %s\n", status.poses_accepted,
                  schedule_pose_name(status.next_pose));
    }
    if (have_temperature) {
      std::printf("  temperature: %s", protocol::to_string(temperature.state));
      if (temperature.state == protocol::TemperatureState::kOk) {
        std::printf(", %.2f C", temperature.temperature_c);
      }
      if (temperature.flags & protocol::kTemperatureRangeKnown) {
        std::printf("; calibration range %.2f..%.2f C%s", temperature.range_min_c,
                    temperature.range_max_c,
                    (temperature.flags & protocol::kTemperatureOutsideRange) ? ", outside it"
                                                                             : "");
      } else {
        std::printf("; calibration range unknown");
      }
      std::printf("\n");
    } else if (o.wait_temperature) {
      std::printf("  temperature: no temperature frame within 1.5 s\n");
    }
  }
  return kExitOk;
}

int cmd_params(Client& client, const Options& o) {
  auto ack = client.command(Opcode::kReadParameters);
  if (!ack) {
    report_error(o, "no answer from node " + std::to_string(client.node()), kExitTimeout);
    return kExitTimeout;
  }
  if (ack->code != AckCode::kOk) return refused(o, "read_parameters", *ack);
  protocol::ResultFrame items[protocol::kResultItems];
  if (!collect_results(client, client.backlog, items)) {
    report_error(o, "incomplete result frames", kExitTimeout);
    return kExitTimeout;
  }
  const json r = results_json(items);
  if (o.json_output) std::cout << r.dump() << "\n";
  else print_results(r);
  return kExitOk;
}

// Runs `opcode` (with arg0) authorised by challenge-response with the device key: asks for a
// challenge bound to it, checks that exactly one challenge answers this request, and sends
// the response, which runs the command. A commit is bound to the pending result it reads and
// shows first. Returns the ack of the command, or an exit code in `rc`.
std::optional<protocol::AckFrame> authorised(Client& client, const Options& o, Opcode opcode,
                                             std::uint8_t arg0, const std::string& key_file,
                                             int& rc) {
  rc = kExitOk;
  std::vector<std::uint8_t> key;
  std::string error;
  if (!read_key_file(key_file, key, error)) {
    report_error(o, error, rc = kExitUsage);
    return std::nullopt;
  }
  hal::HmacAuthenticator mac(key.data(), key.size());
  wipe_key(key);  // the authenticator holds the only copy now, and wipes it when done

  protocol::AuthRequest request;
  request.node_id = client.node();
  request.unit_id = o.unit_id;
  request.opcode = opcode;
  request.args[0] = arg0;
  if (opcode == Opcode::kCommit) {
    const std::uint8_t pending[6] = {1};
    client.backlog.clear();
    auto ack = client.command(Opcode::kReadParameters, pending);
    if (!ack) return report_error(o, "no answer to read_parameters", rc = kExitTimeout), std::nullopt;
    if (ack->code != AckCode::kOk) return rc = refused(o, "read_parameters", *ack), std::nullopt;
    protocol::ResultFrame items[protocol::kResultItems];
    protocol::Frame raw[protocol::kResultItems];
    if (!collect_results(client, client.backlog, items, &raw)) {
      return report_error(o, "incomplete result frames", rc = kExitTimeout), std::nullopt;
    }
    protocol::result_subject(raw, request.subject);
    if (!o.json_output) {
      std::printf("committing the pending result:\n");
      print_results(results_json(items));
    }
  }

  client.backlog.clear();
  const std::uint8_t args[6] = {static_cast<std::uint8_t>(opcode), arg0};
  auto ack = client.command(Opcode::kAuthChallenge, args);
  if (!ack) return report_error(o, "no answer to auth_challenge", rc = kExitTimeout), std::nullopt;
  if (ack->code != AckCode::kOk) return rc = refused(o, "auth_challenge", *ack), std::nullopt;
  // Only a challenge answering this request is signed, and only when it is the only one:
  // a second means someone else on the bus speaks for the unit.
  int challenges = 0;
  protocol::AuthChallengeFrame challenge;
  for (const auto& frame : client.backlog) {
    protocol::AuthChallengeFrame c;
    if (protocol::node_of(frame.id) == client.node() &&
        protocol::decode(to_protocol(frame), c) == protocol::DecodeError::kOk &&
        c.tag == client.last_tag()) {
      challenge = c;
      ++challenges;
    }
  }
  if (challenges != 1) {
    report_error(o, challenges == 0 ? "no challenge answered the request"
                                    : "more than one challenge answered the request; not signing",
                 rc = kExitRefused);
    return std::nullopt;
  }
  request.record_counter = ack->detail;
  std::copy(challenge.challenge, challenge.challenge + protocol::kChallengeBytes, request.challenge);
  protocol::AuthResponseFrame response;
  if (protocol::auth_response_mac(mac, request, response.mac) != hal::Result::kOk) {
    report_error(o, "cannot compute the response", rc = kExitUsage);
    return std::nullopt;
  }
  response.tag = client.next_tag();
  client.send(protocol::encode(response, client.node()));
  ack = client.wait_ack(response.tag, opcode);
  if (!ack) report_error(o, "no answer to the response", rc = kExitTimeout);
  return ack;
}

int cmd_changing(Client& client, const Options& o, Opcode opcode, const std::string& key_file,
                 std::uint8_t arg0 = 0) {
  std::optional<protocol::AckFrame> ack;
  if (key_file.empty()) {  // the service interlock must be asserted
    const std::uint8_t args[6] = {arg0};
    ack = client.command(opcode, args);
    if (!ack) return report_error(o, "no answer", kExitTimeout), kExitTimeout;
  } else {
    int rc = kExitOk;
    ack = authorised(client, o, opcode, arg0, key_file, rc);
    if (!ack) return rc;
  }
  if (ack->code != AckCode::kOk) return refused(o, protocol::to_string(opcode), *ack);
  if (o.json_output) std::cout << json{{"command", protocol::to_string(opcode)}, {"result", "ok"}}.dump() << "\n";
  else std::printf("%s: ok\n", protocol::to_string(opcode));
  return kExitOk;
}

void draw_progress(const protocol::StatusFrame& s) {
  const int width = 30;
  const int filled = s.progress * width / 100;
  std::fprintf(stderr, "\r[%.*s%.*s] %3u%% %-15s poses %2u", filled,
               "##############################", width - filled,
               "                              ", s.progress, protocol::to_string(s.state),
               s.poses_accepted);
  std::fflush(stderr);
}

int cmd_calibrate(Client& client, const Options& o, bool auto_commit, double stall_s,
                  const std::string& key_file) {
  const auto flags = static_cast<std::uint8_t>(auto_commit ? protocol::kStartAutoCommit : 0);
  std::optional<protocol::AckFrame> ack;
  if (key_file.empty()) {
    const std::uint8_t args[6] = {flags};
    ack = client.command(Opcode::kStartCalibration, args);
  } else {  // authorised: an auto-commit, or a start that replaces a pending result
    int rc = kExitOk;
    ack = authorised(client, o, Opcode::kStartCalibration, flags, key_file, rc);
    if (!ack && rc != kExitTimeout) return rc;
  }
  if (!ack) return report_error(o, "no answer to start_calibration", kExitTimeout), kExitTimeout;
  if (ack->code != AckCode::kOk) return refused(o, "start_calibration", *ack);
  if (!o.json_output) std::fprintf(stderr, "calibration started on node %u\n", client.node());

  std::uint8_t last_pose = 0xFE;
  std::uint64_t last_progress_ms = now_ms();
  std::uint8_t last_accepted = 0;
  std::vector<hal::CanFrame> after;  // result frames may arrive right after the last status
  protocol::StatusFrame status;
  bool finished = false;
  hal::CanFrame frame;
  while (!g_stop) {
    if (!client.next(frame, 500)) {
      if (now_ms() - last_progress_ms > static_cast<std::uint64_t>(stall_s * 1000)) break;
      continue;
    }
    if (protocol::function_of(frame.id) >= static_cast<std::uint8_t>(Function::kResult) &&
        protocol::function_of(frame.id) < static_cast<std::uint8_t>(Function::kForce)) {
      // Bounded: one calibration sends ten; a bus flooding result identifiers keeps the newest.
      if (after.size() >= 4 * protocol::kResultItems) after.erase(after.begin());
      after.push_back(frame);
    }
    protocol::HeartbeatFrame heartbeat;
    const bool is_heartbeat = protocol::node_of(frame.id) == client.node() &&
                              protocol::decode(to_protocol(frame), heartbeat) ==
                                  protocol::DecodeError::kOk;
    if (is_heartbeat) {  // idle again: the calibration ended (stored, failed or aborted)
      status.state = heartbeat.state;
      status.flags = heartbeat.flags;
      finished = true;
      break;
    }
    if (!decode_status(frame, client.node(), status)) continue;
    if (status.poses_accepted != last_accepted || status.state != protocol::UnitState::kCollecting) {
      last_accepted = status.poses_accepted;
      last_progress_ms = now_ms();
    }
    if (now_ms() - last_progress_ms > static_cast<std::uint64_t>(stall_s * 1000)) break;
    if (!o.json_output) {
      if (status.state == protocol::UnitState::kCollecting && status.next_pose != last_pose) {
        last_pose = status.next_pose;
        if (status.next_pose != 0xFF) {
          std::fprintf(stderr, "\nturn the unit: %s\n", schedule_pose_name(status.next_pose));
        }
      }
      draw_progress(status);
    }
    if (status.state == protocol::UnitState::kAwaitingCommit) {
      finished = true;
      break;
    }
  }
  if (!o.json_output) std::fprintf(stderr, "\n");
  if (!finished) {
    report_error(o, g_stop ? "interrupted" : "calibration stalled (no progress, unit or front-end silent)",
                 kExitTimeout);
    return kExitTimeout;
  }
  protocol::ResultFrame items[protocol::kResultItems];
  const bool have_results = collect_results(client, after, items);
  // The unit's last error tells whether an ended calibration failed.
  protocol::StatusFrame final_status = status;
  if (auto a = client.command(Opcode::kStatusRequest); a && a->code == AckCode::kOk) {
    for (const auto& f : client.backlog) decode_status(f, client.node(), final_status);
    client.backlog.clear();
    const std::uint64_t deadline = now_ms() + client.timeout_ms();
    protocol::StatusFrame s;
    while (now_ms() < deadline && client.next(frame, deadline - now_ms())) {
      if (decode_status(frame, client.node(), s)) {
        final_status = s;
        break;
      }
    }
  }
  const bool pass = have_results && items[9].verdict == 0 &&
                    (final_status.state == protocol::UnitState::kAwaitingCommit ||
                     (final_status.flags & protocol::kFlagCalibrationValid));
  json out{{"state", protocol::to_string(final_status.state)},
           {"last_error", to_string(static_cast<Status>(final_status.last_error))},
           {"flags", flags_text(final_status.flags)},
           {"pass", pass}};
  if (have_results) out["result"] = results_json(items);
  if (o.json_output) {
    std::cout << out.dump() << "\n";
  } else {
    std::printf("calibration ended: %s, last error %s\n", protocol::to_string(final_status.state),
                out["last_error"].get<std::string>().c_str());
    if (have_results) print_results(out["result"]);
    std::printf("verdict: %s%s\n", pass ? "pass" : "FAIL",
                final_status.state == protocol::UnitState::kAwaitingCommit
                    ? " (awaiting commit: psocalctl commit)"
                    : "");
  }
  return pass ? kExitOk : kExitCalibrationFailed;
}

json result_json(const protocol::ResultFrame& r) {
  json j{{"item", protocol::to_string(r.item)}};
  if (r.item == protocol::ResultItem::kQuality) {
    j["value"] = r.value;
    j["verdict"] = verdict_text(r.verdict);
    j["poses"] = r.poses;
  } else if (r.item == protocol::ResultItem::kCertificate) {
    j["certificate_flags"] = r.certificate_flags;
    j["region_sigma"] = r.region_sigma;
    j["relative_gap"] = r.relative_gap;
    j["rejected_poses"] = r.rejected_poses;
  } else {
    j["value"] = r.value;
    j["sigma"] = r.sigma;
  }
  return j;
}

json frame_json(const hal::CanFrame& frame) {
  json j{{"id", frame.id}, {"node", protocol::node_of(frame.id)}};
  protocol::AnyFrame any;
  if (protocol::decode_any(to_protocol(frame), any) != protocol::DecodeError::kOk) {
    j["type"] = "undecodable";
    j["function"] = protocol::function_of(frame.id);
    return j;
  }
  j["type"] = protocol::to_string(any.function);
  switch (any.function) {
    case Function::kPulse:
      j["counts"] = {any.pulse.counts[0], any.pulse.counts[1], any.pulse.counts[2]};
      j["sequence"] = any.pulse.sequence;
      break;
    case Function::kCommand:
      j["opcode"] = protocol::to_string(any.command.opcode);
      j["tag"] = any.command.tag;
      break;
    case Function::kAck:
      j["opcode"] = protocol::to_string(any.ack.opcode);
      j["tag"] = any.ack.tag;
      j["code"] = protocol::to_string(any.ack.code);
      j["detail"] = any.ack.detail;
      break;
    case Function::kAuthChallenge: j["tag"] = any.auth_challenge.tag; break;
    case Function::kAuthResponse: j["tag"] = any.auth_response.tag; break;
    case Function::kStatus: j.update(status_json(any.status)); break;
    case Function::kHeartbeat:
      j["state"] = protocol::to_string(any.heartbeat.state);
      j["flags"] = flags_text(any.heartbeat.flags);
      j["uptime_s"] = any.heartbeat.uptime_s;
      j["record_counter"] = any.heartbeat.record_counter;
      break;
    case Function::kResult: j.update(result_json(any.result)); break;
    case Function::kForce:
      j["f_g"] = {any.force.f[0], any.force.f[1], any.force.f[2]};
      j["sequence"] = any.force.sequence;
      break;
    case Function::kTemperature: j.update(temperature_json(any.temperature)); break;
    case Function::kThermalModel: {
      const protocol::ThermalModelFrame& m = any.thermal_model;
      j["change"] = protocol::to_string(m.change);
      if (m.change != protocol::ModelChange::kErased) {
        j["range_c"] = {m.min_c, m.max_c};
        j["points"] = m.points;
        j["orders"] = std::vector<int>(std::begin(m.order), std::end(m.order));
        j["record_kept"] = m.record_kept;
      }
      break;
    }
  }
  return j;
}

int cmd_monitor(Client& client, const Options& o, bool all_nodes, long max_frames, double seconds) {
  long shown = 0;
  const std::uint64_t end = seconds > 0 ? now_ms() + static_cast<std::uint64_t>(seconds * 1000) : 0;
  hal::CanFrame frame;
  while (!g_stop && (max_frames <= 0 || shown < max_frames) && (end == 0 || now_ms() < end)) {
    if (!client.next(frame, 200)) continue;
    if (!all_nodes && protocol::node_of(frame.id) != client.node()) continue;
    json j = frame_json(frame);
    j["timestamp_us"] = frame.timestamp_us;
    if (o.json_output) {
      std::cout << j.dump() << std::endl;
    } else {
      std::string line;
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (it.key() == "type" || it.key() == "timestamp_us") continue;
        line += " " + it.key() + "=" + (it->is_string() ? it->get<std::string>() : it->dump());
      }
      std::printf("%.6f %03X %-10s%s\n", static_cast<double>(frame.timestamp_us) * 1e-6, frame.id,
                  j["type"].get<std::string>().c_str(), line.c_str());
      std::fflush(stdout);
    }
    ++shown;
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App cli{"psocalctl: command a psocal unit over SocketCAN"};
  cli.require_subcommand(1);
  cli.add_option("-i,--interface", o.interface, "CAN interface")->capture_default_str();
  cli.add_option("-n,--node", o.node, "unit node id")->check(CLI::Range(0, 15))->capture_default_str();
  cli.add_flag("--json", o.json_output, "machine-readable output, one JSON document per line");
  // Time options are bounded: negative ones would wrap to endless waits, huge ones overflow
  // the conversion to milliseconds.
  const auto seconds_range = CLI::Range(0.0, kMaxSeconds);
  cli.add_option("--timeout", o.timeout_s, "seconds to wait for each answer")
      ->check(seconds_range)->capture_default_str();
  cli.add_option("--unit-id", o.unit_id, "the unit's configured unit_id, covered by every "
                                         "authorisation")->capture_default_str();

  auto* status = cli.add_subcommand("status", "state, flags, poses and last error, and the "
                                              "temperature with the calibration's range");
  status->add_flag("--temperature", o.wait_temperature,
                   "wait up to 1.5 s for the unit's temperature frame (sent once a second)");
  auto* params = cli.add_subcommand("params", "the active calibration with its uncertainties");
  auto* calibrate = cli.add_subcommand("calibrate", "run a guided calibration to its result");
  std::string key_file;
  calibrate->add_option("--key-file", key_file, "device key (hex) to authorise the start");
  bool auto_commit = false;
  double stall_s = 150;
  calibrate->add_flag("--auto-commit", auto_commit, "store a passing result without a commit "
                                                    "(needs --key-file or the interlock)");
  calibrate->add_option("--stall", stall_s, "give up after this many seconds without progress")
      ->check(seconds_range)
      ->capture_default_str();
  auto* commit = cli.add_subcommand("commit", "store the result awaiting commit");
  commit->add_option("--key-file", key_file, "device key (hex) for challenge-response; "
                                             "without it the service interlock must be set");
  auto* revert = cli.add_subcommand("revert", "make the previous stored calibration active");
  revert->add_option("--key-file", key_file, "device key (hex) for challenge-response");
  auto* reset = cli.add_subcommand("factory-reset", "erase the stored calibrations");
  reset->add_option("--key-file", key_file, "device key (hex) for challenge-response");
  auto* abort_cmd = cli.add_subcommand("abort", "abort a running calibration");
  abort_cmd->add_option("--key-file", key_file, "device key (hex): needed to discard a pending "
                                                "result or the power-up self-calibration");
  auto* monitor = cli.add_subcommand("monitor", "decode live traffic");
  bool all_nodes = false;
  long max_frames = 0;
  double seconds = 0;
  monitor->add_flag("--all-nodes", all_nodes, "every node's frames, not only --node's");
  monitor->add_option("--count", max_frames, "stop after this many frames");
  monitor->add_option("--duration", seconds, "stop after this many seconds")->check(seconds_range);
  FleetOptions fleet_options;
  std::string fleet_nodes;
  auto* fleet = cli.add_subcommand("fleet", "calibrate many units at once, with a summary");
  fleet->add_option("--nodes", fleet_nodes, "units, e.g. 0-15 or 1,4,7")->required();
  fleet->add_flag("--auto-commit", fleet_options.auto_commit, "each unit stores a passing result");
  fleet->add_option("--stall", fleet_options.stall_s, "give up on a unit after this many seconds "
                                                      "without progress")
      ->check(seconds_range)
      ->capture_default_str();
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = cli.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }

  if (fleet->parsed()) {
    if (!parse_node_list(fleet_nodes, fleet_options.nodes)) {
      report_error(o, "--nodes: not a list of node ids 0-15 such as 0-15 or 1,4,7", kExitUsage);
      return kExitUsage;
    }
    fleet_options.interface = o.interface;
    fleet_options.timeout_s = o.timeout_s;
    fleet_options.json_output = o.json_output;
    return run_fleet(fleet_options);
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  hal::SocketCanConfig config;
  config.interface = o.interface;
  config.queue_capacity = 16;
  const auto node = static_cast<std::uint32_t>(o.node);
  if (monitor->parsed()) {
    // Everything to and from the node (or the whole bus).
    if (!all_nodes) config.filters.push_back({node, 0x00F});
  } else {
    // Only what the unit sends: ack, status and heartbeat, results, force, temperature.
    config.filters.push_back({0x210u | node, 0x7FF});
    config.filters.push_back({0x220u | node, 0x7FF});  // challenges
    config.filters.push_back({0x300u | node, 0x7EF});
    config.filters.push_back({0x400u | node, 0x70F});
    config.filters.push_back({0x500u | node, 0x7FF});
    config.filters.push_back({0x600u | node, 0x7FF});  // temperature
    config.receive_buffer_bytes = 1 << 18;
  }
  std::string error;
  auto link = hal::SocketCanLink::open(config, error);
  if (!link) {
    report_error(o, "CAN: " + error, kExitInterface);
    return kExitInterface;
  }
  Client client(std::move(link), o);
  if (status->parsed()) return cmd_status(client, o);
  if (params->parsed()) return cmd_params(client, o);
  if (calibrate->parsed()) return cmd_calibrate(client, o, auto_commit, stall_s, key_file);
  if (commit->parsed()) return cmd_changing(client, o, Opcode::kCommit, key_file);
  if (revert->parsed()) return cmd_changing(client, o, Opcode::kRevert, key_file);
  if (reset->parsed()) return cmd_changing(client, o, Opcode::kFactoryReset, key_file);
  if (abort_cmd->parsed()) return cmd_changing(client, o, Opcode::kAbort, key_file);
  if (monitor->parsed()) return cmd_monitor(client, o, all_nodes, max_frames, seconds);
  return kExitUsage;
}
