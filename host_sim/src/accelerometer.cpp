#include "psocal/sim/accelerometer.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace psocal::sim {

SimulatedAccelerometer::SimulatedAccelerometer(const AccelerometerConfig& config,
                                               std::uint64_t seed)
    : config_(config), rng_(seed) {
  if (!(config.gate_seconds > 0.0)) throw std::invalid_argument("gate interval must be > 0");
  if (!(config.noise >= 0.0) || !(config.faults.extra_noise.minCoeff() >= 0.0)) {
    throw std::invalid_argument("noise must be >= 0");
  }
  const double drop = config.faults.drop_probability;
  if (!(drop >= 0.0 && drop <= 1.0)) throw std::invalid_argument("drop probability not in [0, 1]");
  reorient();
}

void SimulatedAccelerometer::reorient() {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int axis = 0; axis < 3; ++axis) phase_(axis) = unit(rng_);
}

std::optional<Vec3<double>> SimulatedAccelerometer::read_gate(const Vec3<double>& f) {
  const SensorFaults& faults = config_.faults;
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Vec3<double> ideal = predict(config_.truth, f);
  Vec3<double> rate;
  for (int axis = 0; axis < 3; ++axis) {
    const double sigma = std::hypot(config_.noise, faults.extra_noise(axis));
    // Always draw, so that a fault on one axis does not shift the noise sequence of the others.
    const double noise = sigma * gauss(rng_);
    rate(axis) = faults.scale(axis) * ideal(axis) + faults.bias(axis) + noise;
  }
  const double T = config_.gate_seconds;
  if (config_.quantise) {
    for (int axis = 0; axis < 3; ++axis) {
      // The counter sees whole pulses only; the part of a pulse not yet completed at the end of
      // the gate is completed (and counted) in the next one.
      const double pulses = rate(axis) * T + phase_(axis);
      const double whole = std::floor(pulses);
      phase_(axis) = pulses - whole;
      rate(axis) = whole / T;
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    if (faults.stuck[static_cast<std::size_t>(axis)]) {
      rate(axis) = *faults.stuck[static_cast<std::size_t>(axis)];
    }
  }
  // The pulses of a dropped gate are lost, but the counter kept running: the phase advanced.
  if (faults.drop_probability > 0.0) {
    std::bernoulli_distribution dropped(faults.drop_probability);
    if (dropped(rng_)) return std::nullopt;
  }
  return rate;
}

Vec3<double> SimulatedAccelerometer::observe_pose(const Vec3<double>& f, int gates) {
  Vec3<double> sum = Vec3<double>::Zero();
  int delivered = 0;
  for (int gate = 0; gate < gates; ++gate) {
    if (const std::optional<Vec3<double>> reading = read_gate(f)) {
      sum += *reading;
      ++delivered;
    }
  }
  if (delivered == 0) return Vec3<double>::Constant(std::numeric_limits<double>::quiet_NaN());
  return sum / static_cast<double>(delivered);
}

}  // namespace psocal::sim
