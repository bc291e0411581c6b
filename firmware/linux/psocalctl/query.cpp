// psocalctl status and params: questions that change nothing on the unit.
#include "commands.hpp"
#include "output.hpp"

#include <algorithm>
#include <iostream>

namespace psocal::linux_board {
namespace {

using nlohmann::json;
using protocol::AckCode;
using protocol::Opcode;

// The unit sends its temperature frame once a second: one already received, or (with
// --temperature) the next within 1.5 s. No frame: a unit without a sensor.
bool temperature_since(Session& session, const Options& o, std::uint32_t received_before) {
  host::HostClient& host = session.host();
  const auto arrived = [&] { return host.temperatures_received() > received_before; };
  if (arrived() || !o.wait_temperature) return arrived();
  return session.wait_for(arrived, std::min<std::uint64_t>(session.timeout_ms(), 1500));
}

}  // namespace

int cmd_status(Session& session, const Options& o) {
  host::HostClient& host = session.host();
  const std::uint32_t statuses_before = host.statuses_received();
  const std::uint32_t temperatures_before = host.temperatures_received();
  const auto ack = host.command(session, Opcode::kStatusRequest);
  if (!ack) {
    report_error(o, "no answer from node " + std::to_string(session.node()), kExitTimeout);
    return kExitTimeout;
  }
  if (ack->code != AckCode::kOk) return refused(o, "status_request", *ack);
  if (!session.wait_for([&] { return host.statuses_received() > statuses_before; },
                        session.timeout_ms())) {
    report_error(o, "no status frame after the ack", kExitTimeout);
    return kExitTimeout;
  }
  const protocol::StatusFrame status = *host.status();
  json j = status_json(status);
  const bool have_temperature = temperature_since(session, o, temperatures_before);
  if (o.wait_temperature || have_temperature) {
    j["temperature"] = have_temperature ? temperature_json(*host.temperature()) : json(nullptr);
  }
  if (o.json_output) {
    std::cout << j.dump() << "\n";
  } else {
    print_status(session.node(), j, status, have_temperature ? &*host.temperature() : nullptr,
                 o.wait_temperature);
  }
  return kExitOk;
}

int cmd_params(Session& session, const Options& o) {
  host::HostClient& host = session.host();
  host.clear_results();
  const auto ack = host.command(session, Opcode::kReadParameters);
  if (!ack) {
    report_error(o, "no answer from node " + std::to_string(session.node()), kExitTimeout);
    return kExitTimeout;
  }
  if (ack->code != AckCode::kOk) return refused(o, "read_parameters", *ack);
  if (!session.wait_for([&] { return host.results().complete(); }, session.timeout_ms())) {
    report_error(o, "incomplete result frames", kExitTimeout);
    return kExitTimeout;
  }
  const json r = results_json(host.results());
  if (o.json_output) std::cout << r.dump() << "\n";
  else print_results(r);
  return kExitOk;
}

}  // namespace psocal::linux_board
