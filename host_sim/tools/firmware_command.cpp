// psocal-sim firmware: the composition root of the host simulation. The firmware application
// (Application<double>) runs on the simulated backends: a shared clock, an in-process CAN bus
// with the unit, a pulse front-end, a pose fixture and a host on it, simulated lines and
// two-slot storage, and the mbedTLS HMAC backend with a demo device key. The run boots the
// unit on blank storage (power-up self-calibration, committed by itself), then the host
// drives a CAN-triggered recalibration with challenge-response authorisation, power-cycles
// the unit and checks that the new calibration is the one in use.
#include "firmware/report.hpp"
#include "firmware/sequence.hpp"

namespace psocal::sim::tool {

using namespace firmware_run;

int run_firmware(const FirmwareOptions& options, std::ostream& out) {
  if (options.node > protocol::kMaxNodeId) throw std::invalid_argument("node id above 15");
  std::ofstream log;
  if (!options.log_path.empty()) {
    log.open(options.log_path, std::ios::trunc);
    if (!log) throw std::runtime_error("cannot write " + options.log_path);
  }
  TrafficMonitor monitor(options.json ? nullptr : &out, log.is_open() ? &log : nullptr,
                         options.all_frames, options.quiet_pulses, World::epoch_us());
  World world(options, monitor);
  RunReport report;
  std::string failure;
  try {
    run_sequence(world, monitor, report);
  } catch (const std::runtime_error& e) {
    failure = e.what();
  }
  monitor.finish();
  const bool ok = failure.empty();
  if (!options.json) {
    if (ok) {
      out << "# OK: self-calibrated, recalibrated over CAN, committed, and in use after a power "
             "cycle ("
          << monitor.total() << " frames, " << text("%.1f", world.seconds())
          << " s simulated; largest poll() "
          << text("%.1f", world.poll_times().to_json()["max_us"].get<double>()) << " us)\n";
    } else {
      out << "# FAILED: " << failure << '\n';
    }
    return ok ? 0 : 1;
  }

  Json j = Json::object();
  j["ok"] = ok;
  if (!ok) j["failure"] = failure;
  j["node"] = options.node;
  j["seed"] = options.seed;
  j["noise_ug"] = options.noise_ug;
  j["simulated_s"] = world.seconds();
  j["self_calibration"] = to_json(report.self_calibration);
  j["recalibration"] = to_json(report.recalibration);
  Json after = Json::object();
  after["record_counter"] = report.record_after_power_cycle;
  after["matches_commit"] = ok;
  after["suspect"] = report.suspect_after_power_cycle;
  j["after_power_cycle"] = after;
  Json frames = Json::object();
  frames["total"] = monitor.total();
  frames["pulse"] = monitor.count(protocol::Function::kPulse);
  frames["command"] = monitor.count(protocol::Function::kCommand);
  frames["ack"] = monitor.count(protocol::Function::kAck);
  frames["status"] = monitor.count(protocol::Function::kStatus);
  frames["heartbeat"] = monitor.count(protocol::Function::kHeartbeat);
  frames["result"] = monitor.results();
  frames["lost"] = world.frames_lost();
  j["frames"] = frames;
  j["storage_writes"] = world.storage().writes();
  j["led_transitions"] = world.io().led_history().size();
  j["poll"] = world.poll_times().to_json();
  out << j.dump(2) << '\n';
  return ok ? 0 : 1;
}

}  // namespace psocal::sim::tool
