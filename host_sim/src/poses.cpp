#include "psocal/sim/poses.hpp"

#include "psocal/sim/seeding.hpp"

#include <Eigen/Geometry>

#include <stdexcept>

namespace psocal::sim {

Vec3<double> perturb_direction(const Vec3<double>& up, double bound, Rng& rng) {
  if (!(bound > 0.0)) return up;
  std::normal_distribution<double> gauss(0.0, 1.0);
  Vec3<double> axis;
  do {
    axis = Vec3<double>(gauss(rng), gauss(rng), gauss(rng));  // isotropic direction
  } while (!(axis.norm() > 1e-12));
  std::uniform_real_distribution<double> angle(0.0, bound);
  return Eigen::AngleAxisd(angle(rng), axis.normalized()) * up;
}

std::array<Vec3<double>, kSchedulePoses> observe_schedule(const AccelerometerConfig& config,
                                                          const PoseOptions& options,
                                                          std::uint64_t seed) {
  if (!(options.gravity > 0.0) || !(options.orientation_error >= 0.0) ||
      options.gates_per_pose < 1) {
    throw std::invalid_argument("pose options out of range");
  }
  // Separate streams: changing the noise level must not move the pose errors, and vice versa.
  Rng pose_rng(derive_seed(seed, 1));
  SimulatedAccelerometer sensor(config, derive_seed(seed, 2));
  std::array<Vec3<double>, kSchedulePoses> counts{};
  const std::array<Vec3<double>, kSchedulePoses> schedule = twelve_position_schedule<double>();
  for (std::size_t i = 0; i < kSchedulePoses; ++i) {
    const Vec3<double> up = perturb_direction(schedule[i], options.orientation_error, pose_rng);
    sensor.reorient();
    counts[i] = sensor.observe_pose(options.gravity * up, options.gates_per_pose);
  }
  return counts;
}

}  // namespace psocal::sim
