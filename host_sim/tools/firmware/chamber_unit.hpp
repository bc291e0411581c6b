// psocal-sim chamber --unit: the firmware unit in a chamber, with no thermal model stored at
// first, calibrated at one temperature after another (the power-up self-calibration, then
// CAN-triggered calibrations whose auto-commit is authorised by challenge-response). Each
// commit makes the calibration a point of the model the unit keeps (its first model at the
// first one); after each, the calibration the unit applies is scored at every evaluation
// temperature against the drifted truth there.
#pragma once

#include "world.hpp"

#include <vector>

namespace psocal::sim::tool::firmware_run {

struct UnitChamberSettings {
  std::vector<double> calibrations_c = {25, 0, 50, -20, 60};  ///< In the order they are made.
  std::vector<double> evaluation_c = {-20, -10, 0, 10, 20, 25, 30, 40, 50, 60};
  double bias_ug_per_k = 50.0;
  double scale_ppm_per_k = 30.0;
  double reference_c = 25.0;  ///< Tref of the drift.
};

/// What the unit holds and applies after one calibration.
struct UnitChamberStage {
  double temperature_c = 0;
  std::uint16_t record_counter = 0;
  protocol::ThermalModelFrame said{};  ///< The 0x61 frame the commit sent.
  std::vector<double> error_ug;        ///< Norm error at each evaluation temperature.
  double worst_ug = 0;
};

struct UnitChamberReport {
  UnitChamberSettings settings{};
  std::vector<UnitChamberStage> stages;
};

/// Runs it; throws std::runtime_error when a calibration or a commit fails.
UnitChamberReport run_unit_chamber(const FirmwareOptions& options,
                                   const UnitChamberSettings& settings);

}  // namespace psocal::sim::tool::firmware_run
