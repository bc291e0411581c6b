// psocal-sim chamber --in-use: the firmware unit in service, warming up. Calibrated once at
// the factory (the power-up self-calibration on blank storage, at 25 C, which writes its
// first model of one point), it is powered on again in the cold with in-use mode and its
// auto-commit on (local counts: a unit with its own counter), and moved by chance through
// static poses (random directions and dwells, turns and handling between) while the ambient
// warms and the sensor heats itself. Candidates the unit solves from those poses are judged
// on the poses that follow; winners are committed and join its thermal model.
#pragma once

#include "world.hpp"

#include <vector>

namespace psocal::sim::tool::firmware_run {

struct InUseSettings {
  double factory_c = 25.0;            ///< Where the factory record is made (and Tref of the drift).
  double cold_c = -10.0;              ///< Ambient at power-on in service,
  double cold_hold_s = 600.0;         ///< held this long,
  double warm_c = 50.0;               ///< then ramped to this,
  double ramp_s = 5400.0;             ///< over this long,
  double warm_hold_s = 1200.0;        ///< and held.
  double self_heating_c = 5.0;        ///< The sensor's warm-up above ambient after power-on,
  double self_heating_tau_s = 900.0;  ///< and its time constant.
  double bias_ug_per_k = 50.0;
  double scale_ppm_per_k = 30.0;
  double dwell_min_s = 5.0;      ///< Each chance pose is held still a uniform time in
  double dwell_max_s = 45.0;     ///< [min, max];
  double turn_min_deg_s = 30.0;  ///< turns between poses at a uniform rate in [min, max];
  double turn_max_deg_s = 120.0;
  double handling_chance = 0.3;   ///< the chance a move starts with handling (jolts),
  double handling_max_s = 10.0;   ///< lasting up to this long.
  double sample_period_s = 30.0;  ///< How often the applied calibration is scored.
  double curve_step_c = 5.0;      ///< Spacing of the error curve over the temperatures seen.
  std::uint32_t holdout = 4;      ///< AppConfig::in_use_holdout.
};

/// The applied calibration at one moment of service.
struct InUseSample {
  double t_s = 0;         ///< Since the service power-on.
  double sensor_c = 0;    ///< The sensor's true temperature.
  double applied_ug = 0;  ///< Norm error of what the unit applies (RMS over 26 directions).
  double factory_ug = 0;  ///< Norm error of the factory record alone, there.
};

/// One candidate's fate (a solve that passed its quality check).
struct InUseCandidate {
  double solved_s = 0;  ///< When it was ready.
  double judged_s = 0;  ///< When it was committed or dropped (0 while pending at the end).
  double sensor_c = 0;  ///< The sensor's temperature when it was ready.
  bool committed = false;
  protocol::ThermalModelFrame said{};  ///< The 0x61 frame of its commit (when committed).
};

/// The error of a fixed calibration rule at one temperature.
struct InUseCurvePoint {
  double temperature_c = 0;
  double factory_ug = 0;  ///< The factory record alone.
  double start_ug = 0;    ///< The model stored at the service power-on, applied there.
  double end_ug = 0;      ///< The model stored at the end of service, applied there.
};

struct InUseReport {
  InUseSettings settings{};
  double service_s = 0;
  double min_c = 0, max_c = 0;             ///< The sensor's temperatures over the service.
  std::uint32_t poses = 0;                 ///< Static intervals the unit found in service.
  std::uint32_t solves = 0;                ///< Candidate solves finished (passed or not).
  std::vector<InUseCandidate> candidates;  ///< Those that passed, in order.
  std::uint32_t committed = 0;             ///< Records written in service.
  std::uint32_t lost = 0;                  ///< Candidates dropped for not beating the applied one.
  firmware::ThermalRecord model_start{};   ///< Stored at the service power-on.
  firmware::ThermalRecord model_end{};     ///< Stored at the end.
  std::vector<InUseSample> samples;
  std::vector<InUseCurvePoint> curve;
};

/// Runs it; throws std::runtime_error when the factory calibration fails.
InUseReport run_in_use(const FirmwareOptions& options, const InUseSettings& settings);

}  // namespace psocal::sim::tool::firmware_run
