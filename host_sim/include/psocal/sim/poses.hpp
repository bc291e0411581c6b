// Static poses as an operator would set them: the commanded up-direction is never exact.
#pragma once

#include "psocal/schedule.hpp"
#include "psocal/sim/accelerometer.hpp"

#include <array>
#include <cstdint>

namespace psocal::sim {

/// How the twelve poses of the schedule are taken.
struct PoseOptions {
  double gravity = 1.0;            ///< Magnitude of the specific force at rest, g, > 0.
  double orientation_error = 0.0;  ///< Bound on each pose's orientation error, radians, >= 0.
  int gates_per_pose = 1;          ///< Gate readings averaged per pose, >= 1.
};

/// `up` (a unit vector) rotated by an angle drawn uniformly from [0, bound] radians about an
/// axis drawn uniformly from the sphere.
Vec3<double> perturb_direction(const Vec3<double>& up, double bound, Rng& rng);

/// Mean counts per second of the twelve poses of twelve_position_schedule(), in its order, as
/// the sensor of `config` reports them. Pose orientation errors and the sensor's own noise are
/// drawn from generators seeded from `seed`. Throws std::invalid_argument on bad options.
std::array<Vec3<double>, kSchedulePoses> observe_schedule(const AccelerometerConfig& config,
                                                          const PoseOptions& options,
                                                          std::uint64_t seed);

}  // namespace psocal::sim
