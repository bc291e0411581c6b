// psocal-sim stream: a continuous recording of the simulated sensor over the schedule.
#include "acquisition_commands.hpp"

#include "psocal/schedule.hpp"
#include "psocal/sim/stream.hpp"
#include "psocal/sim/table2.hpp"

#include <fstream>
#include <stdexcept>

namespace psocal::sim::tool {

int run_stream(const StreamOptions& options, std::ostream& out) {
  constexpr double kPi = 3.14159265358979323846;
  StreamConfig config;
  const bool pulse = options.kind == "pulse";
  config.kind = pulse ? SampleKind::kAccumulated : SampleKind::kLevel;
  config.truth = pulse ? table2_truth() : adc_example_truth();
  config.noise_g = options.noise_ug * 1e-6;
  config.gate_seconds = options.gate_ms * 1e-3;
  config.dwell_seconds = options.dwell_s;
  config.rate_deg_per_s = options.rate_dps;
  config.drop_probability = options.drop;
  config.pose_error_rad = options.pose_error_deg * kPi / 180.0;
  config.repeat = options.repeat;
  config.shuffle = options.shuffle;
  const auto schedule = twelve_position_schedule<double>();
  const Stream stream = generate_stream(
      config, std::vector<Vec3<double>>(schedule.begin(), schedule.end()), options.seed);
  std::ofstream file(options.out);
  if (!file) throw std::runtime_error("cannot write " + options.out);
  write_stream(stream, config, file);
  file.close();
  if (!file) throw std::runtime_error("cannot write " + options.out);
  const double duration = stream.samples.empty() ? 0.0 : stream.samples.back().time_s;
  out << "wrote " << options.out << ": " << stream.samples.size() << " samples over " << duration
      << " s, " << stream.poses.size() << " poses, " << stream.dropped << " dropped\n";
  return 0;
}

}  // namespace psocal::sim::tool
