#include "psocal/sim/stream.hpp"

#include "psocal/sim/accelerometer.hpp"
#include "psocal/sim/poses.hpp"
#include "psocal/sim/seeding.hpp"
#include "psocal/sim/table2.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>

namespace psocal::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A stretch of the timeline over which the up-direction turns from `from` to `to` (equal
// while at rest) along the great circle, at constant angular rate.
struct Segment {
  double start_s = 0.0;
  double end_s = 0.0;
  Vec3<double> from = Vec3<double>::UnitZ();
  Vec3<double> axis = Vec3<double>::UnitX();
  double angle = 0.0;

  Vec3<double> at(double t) const {
    if (angle == 0.0 || end_s <= start_s) return from;
    const double s = std::clamp((t - start_s) / (end_s - start_s), 0.0, 1.0);
    return Eigen::AngleAxisd(s * angle, axis) * from;
  }
};

Segment turn(double start_s, const Vec3<double>& from, const Vec3<double>& to, double rate) {
  Segment s;
  s.start_s = start_s;
  s.from = from;
  const Vec3<double> cross = from.cross(to);
  s.angle = std::atan2(cross.norm(), from.dot(to));
  // Opposite poses: any axis perpendicular to both will do.
  s.axis = cross.norm() > 1e-9 ? Vec3<double>(cross.normalized()) : from.unitOrthogonal();
  s.end_s = start_s + s.angle / rate;
  return s;
}

void check(const StreamConfig& c, const std::vector<Vec3<double>>& up) {
  if (up.empty()) throw std::invalid_argument("stream: no poses");
  if (!(c.noise_g >= 0.0)) throw std::invalid_argument("stream: noise must be >= 0");
  if (!(c.gate_seconds > 0.0)) throw std::invalid_argument("stream: gate must be > 0");
  if (!(c.dwell_seconds > 0.0)) throw std::invalid_argument("stream: dwell must be > 0");
  if (!(c.rate_deg_per_s > 0.0)) throw std::invalid_argument("stream: rate must be > 0");
  if (!(c.drop_probability >= 0.0 && c.drop_probability < 1.0)) {
    throw std::invalid_argument("stream: drop probability not in [0, 1)");
  }
  if (!(c.pose_error_rad >= 0.0)) throw std::invalid_argument("stream: pose error must be >= 0");
  if (!(c.gravity > 0.0)) throw std::invalid_argument("stream: gravity must be > 0");
  if (c.repeat < 1) throw std::invalid_argument("stream: repeat must be >= 1");
}

// One sample of an ADC: the level at the gate's midpoint, rounded to whole levels.
class AdcSampler {
 public:
  AdcSampler(const StreamConfig& c, double noise_counts, std::uint64_t seed)
      : config_(c), noise_(noise_counts), rng_(seed) {}
  std::optional<Vec3<double>> read(const Vec3<double>& f) {
    std::normal_distribution<double> gauss(0.0, 1.0);
    Vec3<double> level = predict(config_.truth, f);
    for (int axis = 0; axis < 3; ++axis)
      level(axis) = std::round(level(axis) + noise_ * gauss(rng_));
    if (config_.drop_probability > 0.0) {
      std::bernoulli_distribution dropped(config_.drop_probability);
      if (dropped(rng_)) return std::nullopt;
    }
    return level;
  }

 private:
  const StreamConfig& config_;
  double noise_;
  Rng rng_;
};

}  // namespace

ForwardModel<double> adc_example_truth() {
  // Table 2's sensor rescaled from 5.6e5 pulses/s per g to 4000 counts per g, centred at
  // mid-scale: the same relative scale and cross-axis errors, biases of 22 to 84 mg.
  const ForwardModel<double> table2 = table2_truth();
  ForwardModel<double> m;
  m.Ka = table2.Ka * (4000.0 / 5.6e5);
  m.Da = table2.Da * (4000.0 / 5.6e5) + Vec3<double>::Constant(32768.0);
  return m;
}

Stream generate_stream(const StreamConfig& config, const std::vector<Vec3<double>>& up,
                       std::uint64_t seed) {
  check(config, up);
  // Separate streams, as in observe_schedule: the noise level does not move the poses.
  Rng pose_rng(derive_seed(seed, 1));
  Rng order_rng(derive_seed(seed, 3));
  const double rate = config.rate_deg_per_s * kPi / 180.0;

  Stream stream;
  std::vector<Segment> timeline;
  double t = 0.0;
  for (int pass = 0; pass < config.repeat; ++pass) {
    std::vector<std::size_t> order(up.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    if (config.shuffle) std::shuffle(order.begin(), order.end(), order_rng);
    for (std::size_t index : order) {
      StreamPose pose;
      pose.schedule_index = index;
      pose.commanded_up = up[index].normalized();
      pose.true_up = perturb_direction(pose.commanded_up, config.pose_error_rad, pose_rng);
      if (!timeline.empty()) {
        timeline.push_back(turn(t, timeline.back().from, pose.true_up, rate));
        t = timeline.back().end_s;
      }
      Segment rest;
      rest.start_s = t;
      rest.end_s = t + config.dwell_seconds;
      rest.from = pose.true_up;
      timeline.push_back(rest);
      pose.start_s = rest.start_s;
      pose.end_s = rest.end_s;
      stream.poses.push_back(pose);
      t = rest.end_s;
    }
  }

  // Noise of one reading in counts (per second for a pulse counter) from its value in g.
  const double noise_counts = config.noise_g * config.truth.Ka.diagonal().cwiseAbs().mean();
  const double T = config.gate_seconds;
  AccelerometerConfig pulse;
  pulse.truth = config.truth;
  pulse.noise = noise_counts;
  pulse.gate_seconds = T;
  pulse.quantise = true;
  pulse.faults.drop_probability = config.drop_probability;
  // The counter runs through the whole recording, so its sub-pulse phase carries from gate to
  // gate, moving or not (no reorient() between poses).
  SimulatedAccelerometer counter(pulse, derive_seed(seed, 2));
  AdcSampler adc(config, noise_counts, derive_seed(seed, 2));

  const auto gates = static_cast<std::size_t>(std::floor(t / T));
  stream.samples.reserve(gates);
  std::size_t segment = 0;
  for (std::size_t k = 0; k < gates; ++k) {
    const double start = static_cast<double>(k) * T;
    const double middle = start + 0.5 * T;
    while (segment + 1 < timeline.size() && middle > timeline[segment].end_s) ++segment;
    const Vec3<double> f = config.gravity * timeline[segment].at(middle);
    std::optional<Vec3<double>> reading;
    if (config.kind == SampleKind::kAccumulated) {
      reading = counter.read_gate(f);
      if (reading) *reading = (*reading * T).array().round().matrix();  // whole pulses
    } else {
      reading = adc.read(f);
    }
    if (!reading) {
      ++stream.dropped;
      continue;
    }
    stream.samples.push_back({start, *reading});
  }
  return stream;
}

void write_stream(const Stream& stream, const StreamConfig& config, std::ostream& out) {
  const bool pulse = config.kind == SampleKind::kAccumulated;
  char line[256];
  out << "# psocal-sim stream: " << (pulse ? "pulse counter" : "adc") << ", gate "
      << config.gate_seconds << " s, noise " << config.noise_g * 1e6 << " ug, dwell "
      << config.dwell_seconds << " s, turning " << config.rate_deg_per_s << " deg/s, drop "
      << config.drop_probability << ", pose error <= " << config.pose_error_rad * 180.0 / kPi
      << " deg, " << stream.dropped << " samples dropped\n";
  out << "# columns: time_s x y z ("
      << (pulse ? "whole pulses counted in the gate starting at time_s" : "ADC levels") << ")\n";
  out << "# truth Ka (" << (pulse ? "counts per second per g" : "counts per g")
      << ") rows, then Da (" << (pulse ? "counts per second" : "counts") << "):\n";
  for (int i = 0; i < 3; ++i) {
    std::snprintf(line, sizeof line, "#   %.6f %.6f %.6f\n", config.truth.Ka(i, 0),
                  config.truth.Ka(i, 1), config.truth.Ka(i, 2));
    out << line;
  }
  std::snprintf(line, sizeof line, "#   %.6f %.6f %.6f\n", config.truth.Da(0), config.truth.Da(1),
                config.truth.Da(2));
  out << line;
  out << "# poses: index, commanded up, true up, at rest from .. to (s)\n";
  for (const StreamPose& p : stream.poses) {
    std::snprintf(line, sizeof line, "#   %2zu  %7.4f %7.4f %7.4f  %8.5f %8.5f %8.5f  %.3f %.3f\n",
                  p.schedule_index, p.commanded_up(0), p.commanded_up(1), p.commanded_up(2),
                  p.true_up(0), p.true_up(1), p.true_up(2), p.start_s, p.end_s);
    out << line;
  }
  out << "time_s x y z\n";
  for (const StreamSample& s : stream.samples) {
    std::snprintf(line, sizeof line, "%.6f %.0f %.0f %.0f\n", s.time_s, s.counts(0), s.counts(1),
                  s.counts(2));
    out << line;
  }
}

}  // namespace psocal::sim
