#include "chamber_unit.hpp"

#include "psocal/sim/chamber.hpp"

namespace psocal::sim::tool::firmware_run {

UnitChamberReport run_unit_chamber(const FirmwareOptions& options,
                                   const UnitChamberSettings& settings) {
  if (settings.calibrations_c.empty() || settings.evaluation_c.empty()) {
    throw std::invalid_argument("no calibration or evaluation temperatures");
  }
  UnitChamberReport report;
  report.settings = settings;
  // The chamber holds one temperature at a time: the profile is replaced by a constant one
  // (the front-end's truth and the unit's sensor follow it at once).
  TemperatureProfile profile(settings.calibrations_c.front(), {});
  WorldTemperature temperature;
  temperature.profile = &profile;
  temperature.thermal =
      linear_sensitivity(settings.bias_ug_per_k, settings.scale_ppm_per_k, settings.reference_c);
  TrafficMonitor monitor(nullptr, nullptr, false, true, World::epoch_us());
  World world(options, monitor, temperature);
  HostClient& host = world.host();
  const auto idle_with = [&](std::uint16_t record) {
    const auto& h = host.heartbeat();
    return h && h->state == UnitState::kIdle && (h->flags & protocol::kFlagCalibrationValid) &&
           h->record_counter == record;
  };
  const auto settle = [&](double seconds) {
    const std::uint64_t until = world.now_us() + static_cast<std::uint64_t>(seconds * 1e6);
    world.run_until([&] { return world.now_us() >= until; }, seconds + 1.0,
                    "the chamber to settle");
  };

  for (std::size_t k = 0; k < settings.calibrations_c.size(); ++k) {
    const double t_c = settings.calibrations_c[k];
    profile = TemperatureProfile(t_c, {});
    const auto record = static_cast<std::uint16_t>(k + 1);
    if (k == 0) {
      world.power_up();  // blank storage: the power-up self-calibration commits itself
      world.run_until([&] { return idle_with(record); }, 900, "the power-up self-calibration");
    } else {
      settle(2.0);  // the unit reads the new temperature before the run starts
      world.authorised(Opcode::kStartCalibration, protocol::kStartAutoCommit);
      world.run_until([&] { return idle_with(record); }, 900, "an auto-committed calibration");
    }
    if (!world.last_model_frame()) throw std::runtime_error("the commit wrote no thermal model");
    UnitChamberStage stage;
    stage.temperature_c = t_c;
    stage.record_counter = record;
    stage.said = *world.last_model_frame();
    for (double at_c : settings.evaluation_c) {
      profile = TemperatureProfile(at_c, {});
      settle(1.2);  // a reading a second: the unit applies its model at this temperature
      const ForwardModel<double> truth =
          truth_at(world.front_end().truth(), temperature.thermal, at_c);
      const double error = norm_error_ug(truth, world.app().active());
      stage.error_ug.push_back(error);
      stage.worst_ug = std::max(stage.worst_ug, error);
    }
    report.stages.push_back(stage);
  }
  return report;
}

}  // namespace psocal::sim::tool::firmware_run
