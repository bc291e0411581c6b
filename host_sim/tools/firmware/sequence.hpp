// psocal-sim firmware's scripted sequence: self-calibration, an authorised recalibration,
// a power cycle.
#pragma once

#include "world.hpp"

namespace psocal::sim::tool::firmware_run {

// The whole scripted sequence; throws std::runtime_error at the first step that fails.
struct RunReport {
  Calibration self_calibration;
  Calibration recalibration;
  ResultSet after_power_cycle;
  std::uint16_t record_after_power_cycle = 0;
  bool suspect_after_power_cycle = false;
};

void run_sequence(World& world, TrafficMonitor& monitor, RunReport& report);

}  // namespace psocal::sim::tool::firmware_run
