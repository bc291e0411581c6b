// psocal-sim stream and calibrate: continuous count streams from the simulator, and the
// calibration of recorded streams (simulated or real) through the core's acquisition chain.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <limits>
#include <ostream>
#include <string>

namespace psocal::sim::tool {

struct StreamOptions {
  std::string out;
  std::uint64_t seed = 1;
  std::string kind = "pulse";  ///< "pulse" or "adc".
  double noise_ug = 100.0;
  double dwell_s = 5.0;
  double rate_dps = 45.0;
  double gate_ms = 10.0;
  double drop = 0.0;
  double pose_error_deg = 0.0;
  int repeat = 1;
  bool shuffle = false;
};

/// An option whose default depends on --kind (or that is off) until given.
constexpr double kByKind = std::numeric_limits<double>::quiet_NaN();

struct CalibrateOptions {
  std::string file;
  std::string kind = "pulse";
  // NaN: the kind's default.
  double scale = kByKind;   ///< 5.6e5 counts/s per g (pulse), 4000 counts/g (adc).
  double zero_g = kByKind;  ///< 0 (pulse), 32768 (adc).
  double scale_tolerance = 0.15;
  double cross_axis_bound = 0.05;
  double bias_bound_g = kByKind;  ///< 0.1 g (pulse), 0.25 g (adc).
  double gravity = 1.0;
  std::string columns = "t,x,y,z";
  unsigned node = 0;
  std::uint32_t window = 25;
  double enter_ug = 3000.0;
  double exit_ug = 6000.0;
  double min_dwell_s = 1.0;
  double min_separation_deg = 8.0;
  double max_residual_ug = 2000.0;
  std::uint64_t seed = 1;
  double fixture_sigma_deg = kByKind;  ///< NaN: no fixture alignment.
  bool json = false;
  std::string plot_dir;
  bool analyse = false;  ///< The model and noise analysis instead (recording_analysis_command.cpp).
};

int run_stream(const StreamOptions& options, std::ostream& out);
/// 0: calibrated and passed; 2: no calibration (unreadable input, too few or degenerate
/// poses, ...); 3: calibrated but the quality checks failed.
int run_calibrate(const CalibrateOptions& options, std::ostream& out);

/// Registers both subcommands on `app`; holds their options, so it must outlive parsing.
class AcquisitionCommands {
 public:
  explicit AcquisitionCommands(CLI::App& app);
  AcquisitionCommands(const AcquisitionCommands&) = delete;
  AcquisitionCommands& operator=(const AcquisitionCommands&) = delete;
  /// True when one of them was given on the command line.
  bool parsed() const;
  int run(std::ostream& out) const;

 private:
  StreamOptions stream_;
  CalibrateOptions calibrate_;
  CLI::App* stream_cmd_ = nullptr;
  CLI::App* calibrate_cmd_ = nullptr;
};

}  // namespace psocal::sim::tool
