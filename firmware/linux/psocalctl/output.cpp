#include "output.hpp"

#include "psocal/linux/protocol_text.hpp"
#include "psocal/protocol/any_frame.hpp"
#include "psocal/schedule.hpp"
#include "psocal/status.hpp"

#include <cstdio>
#include <iterator>
#include <string>
#include <vector>

namespace psocal::linux_board {
namespace {

using nlohmann::json;
using protocol::Function;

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

}  // namespace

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

json temperature_json(const protocol::TemperatureFrame& t) {
  json j{{"state", protocol::to_string(t.state)}};
  if (t.state == protocol::TemperatureState::kOk) j["temperature_c"] = t.temperature_c;
  if (t.flags & protocol::kTemperatureRangeKnown) {
    j["range_c"] = {t.range_min_c, t.range_max_c};
    j["outside_range"] = (t.flags & protocol::kTemperatureOutsideRange) != 0;
  }
  // Whether the thermal model corrects what the unit applies now, or is stored but set aside.
  j["model_applied"] = (t.flags & protocol::kTemperatureModelApplied) != 0;
  j["model_aside"] = (t.flags & protocol::kTemperatureModelAside) != 0;
  return j;
}

json results_json(const host::ResultSet& results) {
  const auto item = [&](std::size_t i) -> const protocol::ResultFrame& {
    return *results.items[i];
  };
  json parameters = json::object();
  for (std::size_t i = 0; i < 9; ++i) {
    parameters[protocol::to_string(item(i).item)] = {{"value", item(i).value},
                                                     {"sigma", item(i).sigma}};
  }
  const auto& q = item(9);
  const auto& c = item(10);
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
  return {{"parameters", parameters}, {"residual_rms_ug", q.value},
          {"poses", q.poses},         {"verdict", verdict_text(q.verdict)},
          {"pass", q.verdict == 0},   {"certificate", certificate}};
}

// One case per frame function, in one switch so that a new function shows in one place.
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
  std::printf(
      "  certificate: %s; any better fit lies within %.2f sigma; gap to the lower bound "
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

void print_status(std::uint8_t node, const json& j, const protocol::StatusFrame& status,
                  const protocol::TemperatureFrame* temperature, bool temperature_awaited) {
  std::printf("node %u: %s, flags [%s], last error %s\n", node,
              j["state"].get<std::string>().c_str(), j["flags"].get<std::string>().c_str(),
              j["last_error"].get<std::string>().c_str());
  if (status.state == protocol::UnitState::kCollecting) {
    std::printf("  poses %u of 12, next: %s\n", status.poses_accepted,
                schedule_pose_name(status.next_pose));
  }
  if (temperature) {
    std::printf("  temperature: %s", protocol::to_string(temperature->state));
    if (temperature->state == protocol::TemperatureState::kOk) {
      std::printf(", %.2f C", temperature->temperature_c);
    }
    if (temperature->flags & protocol::kTemperatureRangeKnown) {
      std::printf("; calibration range %.2f..%.2f C%s", temperature->range_min_c,
                  temperature->range_max_c,
                  (temperature->flags & protocol::kTemperatureOutsideRange) ? ", outside it" : "");
    } else {
      std::printf("; calibration range unknown");
    }
    if (temperature->flags & protocol::kTemperatureModelApplied) {
      std::printf("; thermal model applied");
    }
    if (temperature->flags & protocol::kTemperatureModelAside) {
      std::printf("; thermal model set aside");
    }
    std::printf("\n");
  } else if (temperature_awaited) {
    std::printf("  temperature: no temperature frame within 1.5 s\n");
  }
}

void draw_progress(const protocol::StatusFrame& s) {
  const int width = 30;
  const int filled = s.progress * width / 100;
  std::fprintf(stderr, "\r[%.*s%.*s] %3u%% %-15s poses %2u", filled,
               "##############################", width - filled, "                              ",
               s.progress, protocol::to_string(s.state), s.poses_accepted);
  std::fflush(stderr);
}

}  // namespace psocal::linux_board
