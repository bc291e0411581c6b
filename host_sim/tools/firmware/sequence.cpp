#include "sequence.hpp"

#include "report.hpp"

namespace psocal::sim::tool::firmware_run {

void run_sequence(World& world, TrafficMonitor& monitor, RunReport& report) {
  HostClient& host = world.host();
  const auto heartbeat_says = [&](std::uint16_t record) {
    const auto& h = host.heartbeat();
    return h && h->state == UnitState::kIdle && (h->flags & protocol::kFlagCalibrationValid) &&
           h->record_counter == record;
  };

  monitor.note("power-up on blank storage: the unit self-calibrates, guided by its status");
  world.power_up();
  world.run_until([&] { return heartbeat_says(1); }, 600, "the power-up self-calibration");
  report.self_calibration.results = host.results();
  report.self_calibration.truth = world.front_end().truth();
  report.self_calibration.record_counter = 1;
  monitor.note(summary("self-calibration (auto-committed, record 1)", host.results()));
  if (!passed(host.results())) throw std::runtime_error("the self-calibration did not pass");

  ForwardModel<double> aged = world.front_end().truth();
  aged.Ka(0, 0) *= 1.004;
  aged.Da(1) += 250.0;
  world.front_end().set_truth(aged);
  monitor.note("the sensor ages: x scale +0.4 %, y bias +250 counts/s; host recalibrates");

  host.clear_results();
  world.command(Opcode::kStartCalibration);
  world.run_until(
      [&] { return host.status() && host.status()->state == UnitState::kAwaitingCommit; }, 600,
      "the recalibration to await its commit");

  host.clear_results();
  world.command(Opcode::kReadParameters, {1, 0, 0, 0, 0, 0});
  world.run_until([&] { return host.results().complete(); }, 1.0, "the pending result frames");
  report.recalibration.results = host.results();
  report.recalibration.truth = aged;
  monitor.note(summary("pending result", host.results()));
  if (!passed(host.results())) throw std::runtime_error("the recalibration did not pass");

  monitor.note(
      "host authorises the commit of the result it read: a challenge for commit, "
      "answered with HMAC-SHA-256 over it, the unit and the result frames");
  world.authorised(Opcode::kCommit);
  world.run_until([&] { return heartbeat_says(2); }, 5.0, "a heartbeat with record 2");
  report.recalibration.record_counter = 2;

  monitor.note("power cycle: a new Application on the same storage");
  world.power_up();
  world.run_until([&] { return heartbeat_says(2); }, 5.0, "the heartbeat after the power cycle");
  // Let the first static interval pass, where the unit checks |f| against 1 g.
  const std::uint64_t settle = world.now_us() + 4000000u;
  world.run_until([&] { return world.now_us() >= settle; }, 5.0, "the self-check");
  host.clear_results();
  world.command(Opcode::kReadParameters, {0, 0, 0, 0, 0, 0});
  world.run_until([&] { return host.results().complete(); }, 1.0, "the active result frames");
  report.after_power_cycle = host.results();
  report.record_after_power_cycle = host.heartbeat()->record_counter;
  report.suspect_after_power_cycle = (world.app().flags() & protocol::kFlagSuspect) != 0;
  if (!same_parameters(report.after_power_cycle, report.recalibration.results)) {
    throw std::runtime_error(
        "the calibration active after the power cycle is not the committed one");
  }
  if (report.suspect_after_power_cycle) throw std::runtime_error("the self-check flagged the unit");
  monitor.note(summary("active after the power cycle (record 2)", report.after_power_cycle));
}

}  // namespace psocal::sim::tool::firmware_run
