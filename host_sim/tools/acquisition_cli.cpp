// Command-line surface of psocal-sim stream and calibrate.
#include "acquisition_commands.hpp"

namespace psocal::sim::tool {

AcquisitionCommands::AcquisitionCommands(CLI::App& app) {
  const auto kinds = CLI::IsMember({"pulse", "adc"});
  StreamOptions& s = stream_;
  stream_cmd_ = app.add_subcommand(
      "stream",
      "A continuous count stream from the simulated accelerometer: a dwell in each pose of the "
      "12-position schedule, turns between them, noise, quantisation and dropped samples. "
      "Writes 'time_s x y z' lines (see docs/acquisition.md).");
  stream_cmd_->add_option("--out", s.out, "Output file")->required();
  stream_cmd_->add_option("--seed", s.seed, "Seed of the pose errors, order, noise and drops")
      ->capture_default_str();
  stream_cmd_
      ->add_option("--kind", s.kind,
                   "pulse: whole pulses per gate of the Table 2 sensor; adc: levels of "
                   "a 4000 counts/g 16-bit sensor")
      ->check(kinds)
      ->capture_default_str();
  stream_cmd_->add_option("--noise-ug", s.noise_ug, "White noise of one reading, micro-g")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  stream_cmd_->add_option("--dwell-s", s.dwell_s, "Time at rest in each pose, seconds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  stream_cmd_->add_option("--rate-dps", s.rate_dps, "Turning rate between poses, degrees/s")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  stream_cmd_->add_option("--gate-ms", s.gate_ms, "Gate (sample) interval, milliseconds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  stream_cmd_->add_option("--drop", s.drop, "Probability that a sample is lost")
      ->check(CLI::Range(0.0, 0.99))
      ->capture_default_str();
  stream_cmd_
      ->add_option("--pose-error-deg", s.pose_error_deg,
                   "Bound on each pose's orientation error, degrees")
      ->check(CLI::Range(0.0, 90.0))
      ->capture_default_str();
  stream_cmd_->add_option("--repeat", s.repeat, "Passes over the schedule")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  stream_cmd_->add_flag("--shuffle", s.shuffle, "Shuffle the order of every pass");

  CalibrateOptions& c = calibrate_;
  calibrate_cmd_ = app.add_subcommand(
      "calibrate",
      "Calibrates a recorded count stream: 'time x y z' columns (whitespace or commas; '#' "
      "comments and header lines skipped) or a candump -l log of pulse frames. Finds the "
      "static intervals, merges repeated poses, solves and judges (see docs/acquisition.md). "
      "Exit status 0 pass, 3 solved but failing the quality checks, 2 no calibration.");
  calibrate_cmd_->add_option("file", c.file, "Recording")->required();
  calibrate_cmd_
      ->add_option("--kind", c.kind, "pulse: counts per gate, poses in counts/s; adc: levels")
      ->check(kinds)
      ->capture_default_str();
  calibrate_cmd_->add_option("--scale", c.scale,
                             "Nominal counts per g (per second per g for pulse); default "
                             "5.6e5 for pulse, 4000 for adc");
  calibrate_cmd_->add_option("--zero-g", c.zero_g,
                             "Nominal counts at zero g; default 0 for pulse, 32768 for adc");
  calibrate_cmd_
      ->add_option("--scale-tolerance", c.scale_tolerance,
                   "Relative scale-factor tolerance of the data sheet")
      ->check(CLI::Range(1e-6, 0.999))
      ->capture_default_str();
  calibrate_cmd_
      ->add_option("--cross-axis-bound", c.cross_axis_bound,
                   "Bound on cross-axis terms relative to the scale")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  calibrate_cmd_
      ->add_option("--bias-bound-g", c.bias_bound_g,
                   "Bound on the bias, g; default 0.1 for pulse, 0.25 for adc")
      ->check(CLI::PositiveNumber);
  calibrate_cmd_->add_option("--gravity", c.gravity, "Local gravity, standard g")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  calibrate_cmd_
      ->add_option("--columns", c.columns,
                   "Column names in file order: t, x, y, z once each, _ to skip")
      ->capture_default_str();
  calibrate_cmd_->add_option("--node", c.node, "candump logs: node whose pulse frames to read")
      ->check(CLI::Range(0u, 15u))
      ->capture_default_str();
  calibrate_cmd_->add_option("--window", c.window, "Detector: samples in the dispersion window")
      ->check(CLI::Range(2u, 64u))
      ->capture_default_str();
  calibrate_cmd_
      ->add_option("--enter-ug", c.enter_ug, "Detector: static below this dispersion, micro-g")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  calibrate_cmd_
      ->add_option("--exit-ug", c.exit_ug, "Detector: moving again above this dispersion, micro-g")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  calibrate_cmd_
      ->add_option("--min-dwell-s", c.min_dwell_s,
                   "Detector: shortest static interval kept, seconds")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  calibrate_cmd_
      ->add_option("--min-separation-deg", c.min_separation_deg,
                   "Intervals closer in direction than this are one pose")
      ->check(CLI::Range(0.01, 89.9))
      ->capture_default_str();
  calibrate_cmd_
      ->add_option("--max-residual-ug", c.max_residual_ug,
                   "Quality: largest acceptable residual RMS, micro-g")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  calibrate_cmd_->add_option("--seed", c.seed, "Seed of the swarm")->capture_default_str();
  calibrate_cmd_
      ->add_option("--fixture-sigma-deg", c.fixture_sigma_deg,
                   "The poses were the schedule's on a fixture known to this 1-sigma: "
                   "also report all twelve parameters in the fixture's frame")
      ->check(CLI::NonNegativeNumber);
  calibrate_cmd_->add_flag("--json", c.json, "Print one JSON object instead of the report");
  calibrate_cmd_->add_option("--plot", c.plot_dir,
                             "Render the stream with its static intervals into this directory");
  calibrate_cmd_->add_flag("--analyse", c.analyse,
                           "Instead of the calibration report: the interval means against the "
                           "linear model, K2, cross-coupling and a bias drift in time, chosen "
                           "by held-out intervals and BIC, with white and block-averaged "
                           "standard errors (with --plot: the residuals per interval)");
}

bool AcquisitionCommands::parsed() const {
  return stream_cmd_->parsed() || calibrate_cmd_->parsed();
}

int AcquisitionCommands::run(std::ostream& out) const {
  return stream_cmd_->parsed() ? run_stream(stream_, out) : run_calibrate(calibrate_, out);
}

}  // namespace psocal::sim::tool
