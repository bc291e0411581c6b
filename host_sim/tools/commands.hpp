// The subcommands of psocal-sim. Each prints its report to `out` and returns the exit status.
#pragma once

#include "psocal/sim/methods.hpp"

#include <cstdint>
#include <ostream>
#include <string>

namespace psocal::sim::tool {

struct Table2Options {
  double noise = 0.0;                  ///< White noise per gate, counts (1 s gate).
  std::uint64_t seed = 1;              ///< Seeds the noise, the counter phases and the swarm.
  bool quantise = false;               ///< Whole pulses per gate (off: the paper's ideal rates).
  double orientation_error_deg = 0.0;  ///< Bound on the pose orientation errors.
  int repetitions = 5;                 ///< Timing: best of this many solves.
  bool json = false;
  std::string plot_dir;  ///< Non-empty: render the cost traces into this directory.
};

struct MonteCarloOptions {
  std::uint64_t trials = 0;
  std::uint64_t seed = 1;
  unsigned threads = 1;
  bool quantise = true;
  /// Budget of the swarm-only method, and its stagnation window.
  std::uint32_t pso_max_iterations = swarm_only_config().swarm.max_iterations;
  std::uint32_t pso_stagnation_iterations = swarm_only_config().swarm.stagnation_iterations;
  /// Polishes from random starts each certified result of the default pipeline is checked against.
  int many_starts = 20;
  bool outliers =
      false;  ///< The robust fit against corrupted poses instead (outlier_montecarlo.cpp).
  bool json = false;
  std::string plot_dir;  ///< Non-empty: render the error histograms into this directory.
};

/// psocal-sim firmware: the firmware application end to end on the simulated HAL.
struct FirmwareOptions {
  unsigned node = 3;          ///< The unit's node id, 0..15.
  std::uint64_t seed = 1;     ///< Seeds the sensor noise, the counter phases and the unit.
  double noise_ug = 100.0;    ///< White noise of each 10 ms gate reading, micro-g.
  std::string log_path;       ///< Non-empty: every frame in candump -l format to this file.
  bool json = false;          ///< A JSON summary instead of the bus traffic.
  bool quiet_pulses = false;  ///< Leave out the summaries of pulse frames.
  bool all_frames = false;    ///< Show every frame, pulse, status and heartbeat included.
};

/// psocal-sim bus: many units calibrating at once on one simulated bus, and the bus load.
struct BusOptions {
  unsigned units = 16;            ///< Units (node ids 0..units-1), 1..16.
  std::uint32_t gate_us = 10000;  ///< Gate of every front-end (pulse frames per second: 1e6/gate).
  std::uint64_t seed = 1;         ///< Seeds the sensors, their noise and the units.
  double noise_ug = 100.0;        ///< White noise of each gate reading (10 ms gate), micro-g.
  double timeout_s = 600.0;       ///< Simulated time allowed for every unit to finish.
  bool json = false;              ///< A JSON report instead of the text.
};

/// psocal-sim chamber: the thermal model measured over a chamber run (chamber_command.cpp).
struct ChamberOptions {
  double bias_ug_per_k = 50.0;    ///< Linear bias drift, micro-g per K.
  double scale_ppm_per_k = 30.0;  ///< Linear scale drift, ppm per K.
  double noise_ug = 50.0;         ///< White noise of each pose reading, micro-g.
  int runs = 20;                  ///< Chamber runs (noise draws), >= 2.
  double self_cal_c = 0.0;        ///< Temperature of the self-calibration.
  std::uint64_t seed = 1;
  bool bic = false;  ///< Orders by BIC instead of held-out calibrations.
  bool json = false;
  std::string plot_dir;  ///< Non-empty: render the error against temperature here.
  /// The firmware unit instead: no model stored at first, calibrated at `unit_at` in turn,
  /// building its own model (chamber_unit.hpp).
  bool unit = false;
  std::vector<double> unit_at = {25, 0, 50, -20, 60};
  /// The firmware unit in service instead: a factory record at 25 C, then powered on in the
  /// cold and warming up while moved through chance poses, learning in use (in_use_unit.hpp).
  bool in_use = false;
  double cold_c = -10.0;        ///< Ambient at the service power-on,
  double cold_hold_min = 10.0;  ///< held this long,
  double warm_c = 50.0;         ///< ramped to this
  double ramp_min = 90.0;       ///< over this long,
  double warm_hold_min = 20.0;  ///< and held.
};

int run_table2(const Table2Options& options, std::ostream& out);
/// 0 when the model's worst error over its range is within twice the noise-limited one, else 3.
int run_chamber(const ChamberOptions& options, std::ostream& out);
int run_montecarlo(const MonteCarloOptions& options, std::ostream& out);
int run_outlier_montecarlo(const MonteCarloOptions& options, std::ostream& out);
int run_firmware(const FirmwareOptions& options, std::ostream& out);
int run_bus(const BusOptions& options, std::ostream& out);
/// psocal-sim busload LOG: the bus load a candump -l log records (exact frame lengths).
int run_busload(const std::string& log_path, std::ostream& out);

}  // namespace psocal::sim::tool
