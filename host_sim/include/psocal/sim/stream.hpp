// A continuous recording from the simulated accelerometer: the sensor dwells in each pose of a
// sequence and is turned between them at a constant rate, sampled once per gate interval, so
// that the static detector has to find the poses itself.
#pragma once

#include "psocal/count_sample.hpp"
#include "psocal/model.hpp"

#include <cstdint>
#include <ostream>
#include <vector>

namespace psocal::sim {

struct StreamConfig {
  SampleKind kind = SampleKind::kAccumulated;  ///< Pulse counter or sampled (ADC) output.
  /// The true sensor: counts per second per g and counts per second for a pulse counter,
  /// counts per g and counts for an ADC.
  ForwardModel<double> truth{};
  double noise_g = 100e-6;        ///< White noise of one reading, g, >= 0.
  double gate_seconds = 0.01;     ///< Sample (gate) interval, seconds, > 0.
  double dwell_seconds = 5.0;     ///< Time at rest in each pose, seconds, > 0.
  double rate_deg_per_s = 45.0;   ///< Turning rate between poses, degrees per second, > 0.
  double drop_probability = 0.0;  ///< Chance that a sample is lost, [0, 1).
  double pose_error_rad = 0.0;    ///< Bound on each pose's orientation error, radians, >= 0.
  double gravity = 1.0;           ///< Specific force at rest, g, > 0.
  int repeat = 1;                 ///< Passes over the pose sequence, >= 1.
  bool shuffle = false;           ///< Shuffle the order of each pass.
};

struct StreamSample {
  double time_s = 0.0;                         ///< Start of the gate, seconds.
  Vec3<double> counts = Vec3<double>::Zero();  ///< Whole counts of the gate, or ADC levels.
};

/// One pose of the stream as it was really taken.
struct StreamPose {
  std::size_t schedule_index = 0;                    ///< Index into the commanded sequence.
  Vec3<double> commanded_up = Vec3<double>::Zero();  ///< Nominal up-direction, sensor frame.
  Vec3<double> true_up = Vec3<double>::Zero();       ///< With the orientation error.
  double start_s = 0.0;                              ///< First instant at rest.
  double end_s = 0.0;                                ///< Last instant at rest.
};

struct Stream {
  std::vector<StreamSample> samples;  ///< In time order; a dropped sample is absent.
  std::vector<StreamPose> poses;      ///< In the order taken.
  std::size_t dropped = 0;            ///< Samples lost.
};

/// A plausible 16-bit ADC accelerometer near 4000 counts per g around 32768, with the
/// cross-axis pattern of the seed paper's Table 2 sensor: the default truth of an ADC stream.
ForwardModel<double> adc_example_truth();

/// Generates the stream over `up` (unit up-directions in the sensor frame, at least one).
/// The pose errors, the order of a shuffled pass and the sensor's noise, counter phases and
/// drops come from separate generators derived from `seed`. Throws std::invalid_argument on a
/// configuration out of range.
Stream generate_stream(const StreamConfig& config, const std::vector<Vec3<double>>& up,
                       std::uint64_t seed);

/// Writes `time_s x y z` lines, with a commented header describing the configuration, the
/// truth and the poses (readers skip '#' lines).
void write_stream(const Stream& stream, const StreamConfig& config, std::ostream& out);

}  // namespace psocal::sim
