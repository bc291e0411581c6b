// A simulated pulse-output accelerometer: the paper's model N = Ka f + Da, white noise, a pulse
// counter that quantises each gate to whole pulses, and a few injectable faults.
#pragma once

#include "psocal/model.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <random>

namespace psocal::sim {

/// The host simulator's random engine; every simulation takes its seed explicitly.
using Rng = std::mt19937_64;

/// Injectable faults in the spirit of ArduPilot SITL's accelerometer parameters, per axis.
struct SensorFaults {
  Vec3<double> scale = Vec3<double>::Ones();  ///< Multiplies each axis's rate (1 = healthy).
  Vec3<double> bias = Vec3<double>::Zero();   ///< Added to each axis's rate, counts per second.
  Vec3<double> extra_noise = Vec3<double>::Zero();  ///< More white noise, counts per second.
  std::array<std::optional<double>, 3> stuck{};  ///< The axis reports this rate whatever happens.
  double drop_probability = 0.0;  ///< Chance that a gate's reading is lost, in [0, 1].
};

struct AccelerometerConfig {
  /// The true sensor: Ka in counts per second per g, Da in counts per second.
  ForwardModel<double> truth{};
  /// White Gaussian noise on each axis's gate reading, counts per second (so, for the usual
  /// 1 s gate, counts per gate), >= 0.
  double noise = 0.0;
  /// Pulse-counter gate interval T, seconds, > 0.
  double gate_seconds = 1.0;
  /// Whole pulses per gate (a real counter); false gives the ideal real-valued rate.
  bool quantise = true;
  SensorFaults faults{};
};

class SimulatedAccelerometer {
 public:
  /// Throws std::invalid_argument for a non-positive gate, negative noise or a drop
  /// probability outside [0, 1].
  SimulatedAccelerometer(const AccelerometerConfig& config, std::uint64_t seed);

  /// Starts a new static pose. The counter's sub-pulse phase after moving the sensor is
  /// unknown, so it is drawn uniformly: this is what makes the quantisation error zero-mean.
  void reorient();

  /// One gate at specific force f (g, sensor frame): whole pulses counted over the gate divided
  /// by T, counts per second. Empty when the fault model drops the reading.
  std::optional<Vec3<double>> read_gate(const Vec3<double>& f);

  /// Mean of `gates` gate readings at f (after reorient()); NaN on every axis when all of
  /// them were dropped, which the calibration rejects as non-finite input.
  Vec3<double> observe_pose(const Vec3<double>& f, int gates);

  const AccelerometerConfig& config() const { return config_; }
  /// Changes the true sensor from the next gate on (a drift), keeping the counter's phase
  /// and the noise stream.
  void drift_to(const ForwardModel<double>& truth) { config_.truth = truth; }

 private:
  AccelerometerConfig config_;
  Rng rng_;
  Vec3<double> phase_ = Vec3<double>::Zero();  // fractional pulses carried to the next gate
};

}  // namespace psocal::sim
