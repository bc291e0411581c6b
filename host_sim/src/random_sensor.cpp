#include "psocal/sim/random_sensor.hpp"

#include <cmath>

namespace psocal::sim {

RandomSensor random_sensor(const NominalSensor<double>& nominal, const RandomSensorBounds& bounds,
                           Rng& rng) {
  auto uniform = [&rng](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  RandomSensor sensor;
  for (int i = 0; i < 3; ++i) {
    Vec3<double> axis = Vec3<double>::Unit(i);
    for (int j = 0; j < 3; ++j) {
      if (j != i) axis(j) = std::tan(uniform(-bounds.misalignment, bounds.misalignment));
    }
    const double scale =
        nominal.scale(i) * (1.0 + uniform(-bounds.scale_error, bounds.scale_error));
    sensor.truth.Ka.row(i) = scale * axis.normalized().transpose();
  }
  for (int i = 0; i < 3; ++i) sensor.bias_g(i) = uniform(-bounds.bias, bounds.bias);
  sensor.truth.Da = sensor.truth.Ka * sensor.bias_g + nominal.zero_g;
  sensor.noise_g = uniform(0.0, bounds.noise_max);
  // The data sheet's scale converts the noise level to counts, as a test engineer would.
  sensor.noise_counts = sensor.noise_g * nominal.scale.mean();
  sensor.orientation_error = bounds.orientation_error;
  return sensor;
}

}  // namespace psocal::sim
