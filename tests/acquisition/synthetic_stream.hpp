// A small synthetic count stream for detector tests: dwells, rotations, noise and gaps.
#pragma once

#include "psocal/count_sample.hpp"
#include "psocal/model.hpp"
#include "pulse_accumulator.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <vector>

namespace psocal::testing {

struct StreamWriter {
  ForwardModel<double> sensor;  // counts (per second) per g
  SampleKind kind = SampleKind::kLevel;
  double dt = 0.01;           // gate interval, s
  double noise_counts = 0.0;  // per-sample white noise (rate units for accumulated)
  std::mt19937_64 rng{7};
  std::uint32_t sequence = 0;
  std::vector<CountSample> samples;
  PulseAccumulator accumulator;  // fractional pulses carried between gates

  void emit(const Eigen::Vector3d& up) {
    std::normal_distribution<double> noise(0.0, noise_counts);
    const Eigen::Vector3d level = predict(sensor, up);
    CountSample s;
    Eigen::Vector3d value;
    for (int i = 0; i < 3; ++i) value(i) = level(i) + noise(rng);
    if (kind == SampleKind::kLevel) {
      for (int i = 0; i < 3; ++i) s.counts[i] = static_cast<std::int32_t>(std::lround(value(i)));
    } else {
      accumulator.gate(value, dt, s.counts);
    }
    s.interval_us = static_cast<std::uint32_t>(std::lround(dt * 1e6));
    s.sequence = sequence++;
    samples.push_back(s);
  }
  void dwell(const Eigen::Vector3d& up, double seconds) {
    const int n = static_cast<int>(std::lround(seconds / dt));
    for (int k = 0; k < n; ++k) emit(up.normalized());
  }
  // Rotates from one up-direction to another at a constant rate.
  void rotate(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double seconds) {
    const int n = static_cast<int>(std::lround(seconds / dt));
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(from, to);
    for (int k = 1; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      emit(Eigen::Quaterniond::Identity().slerp(t, q) * from.normalized());
    }
  }
  void gap(std::uint32_t missing) { sequence += missing; }
};

}  // namespace psocal::testing
