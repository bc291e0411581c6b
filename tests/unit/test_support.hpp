// Helpers shared by the unit tests: random test data, the Table 2 poses, error measures.
//
// Nothing here calls the code under test to produce an expected value: random rotations come
// from Eigen's angle-axis formula, and the Table 2 poses from the forward model written out.
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/model.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/table2.hpp"

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <random>

namespace psocal::test {

/// A deterministic source of test data (fixed seeds keep failures reproducible).
class TestRandom {
 public:
  explicit TestRandom(unsigned seed) : engine_(seed) {}

  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  double normal(double sigma) { return std::normal_distribution<double>(0.0, sigma)(engine_); }

  Eigen::Vector3d vector(double lo, double hi) {
    return {uniform(lo, hi), uniform(lo, hi), uniform(lo, hi)};
  }

  Eigen::Vector3d unit_vector() {
    for (;;) {
      const Eigen::Vector3d v = vector(-1.0, 1.0);
      const double n = v.norm();
      if (n > 0.1 && n <= 1.0) return v / n;
    }
  }

  /// Identity plus a perturbation of at most `spread` per entry, times `scale`: with spread
  /// well below 1/3 the matrix is diagonally dominant and so well conditioned.
  Eigen::Matrix3d well_conditioned(double scale, double spread) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) m(i, j) += uniform(-spread, spread);
    }
    return scale * m;
  }

  /// A uniformly spread proper rotation (det +1), by angle-axis.
  Eigen::Matrix3d rotation() {
    const double angle = uniform(-M_PI, M_PI);
    return Eigen::AngleAxisd(angle, unit_vector()).toRotationMatrix();
  }

  /// An improper orthogonal matrix (det -1): a rotation composed with a mirror.
  Eigen::Matrix3d reflection() {
    Eigen::Matrix3d mirror = Eigen::Matrix3d::Identity();
    mirror(0, 0) = -1.0;  // a mirror across the y-z plane, then rotated at random
    return rotation() * mirror;
  }

 private:
  std::mt19937 engine_;
};

/// |estimate - truth| / |truth|.
inline double relative_error(double estimate, double truth) {
  return std::abs(estimate - truth) / std::abs(truth);
}

/// Mean counts of the twelve Table 2 poses under `truth`, noise-free, gravity 1 g:
/// N_j = Ka u_j + Da with u_j the schedule's up-directions.
template <typename Scalar>
std::array<Vec3<Scalar>, kSchedulePoses> table2_counts(
    const ForwardModel<double>& truth = sim::table2_truth()) {
  const auto up = twelve_position_schedule<double>();
  std::array<Vec3<Scalar>, kSchedulePoses> counts{};
  for (std::size_t j = 0; j < kSchedulePoses; ++j) {
    const Eigen::Vector3d n = truth.Ka * up[j] + truth.Da;
    counts[j] = n.cast<Scalar>();
  }
  return counts;
}

using sim::table2_nominal_as;

template <typename Scalar, std::size_t N>
Span<Vec3<Scalar>> span_of(const std::array<Vec3<Scalar>, N>& poses) {
  return {poses.data(), N};
}

}  // namespace psocal::test
