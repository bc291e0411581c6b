// Random true sensors for Monte Carlo runs, drawn around a nominal data sheet.
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/sim/accelerometer.hpp"

namespace psocal::sim {

/// Spread of the random sensors; every quantity is drawn uniformly within its bound.
struct RandomSensorBounds {
  double scale_error = 0.10;            ///< Scale factor within +-this of nominal, per axis.
  double misalignment = 0.0174533;      ///< Each sensing axis tilted by up to +-this about each of
                                        ///< the other two axes, radians (1 degree).
  double bias = 0.05;                   ///< Bias up to +-this per axis, g (Da = Ka b + zero_g).
  double noise_max = 500e-6;            ///< Noise from 0 to this, g.
  double orientation_error = 0.174533;  ///< Pose orientation errors up to this, radians (10 deg).
};

struct RandomSensor {
  ForwardModel<double> truth{};  ///< Ka counts per second per g, Da counts per second.
  Vec3<double> bias_g = Vec3<double>::Zero();  ///< b of Da = Ka b, g.
  double noise_g = 0.0;                        ///< Drawn noise level, g.
  double noise_counts = 0.0;       ///< noise_g times the nominal scale, counts per second.
  double orientation_error = 0.0;  ///< Bound on the pose orientation errors, radians.
};

/// One random sensor. Sensing axis i has the direction e_i + tan(a) e_j + tan(b) e_k
/// (normalised; a, b the misalignment angles) and scale s_i, so row i of Ka is s_i times it.
RandomSensor random_sensor(const NominalSensor<double>& nominal, const RandomSensorBounds& bounds,
                           Rng& rng);

}  // namespace psocal::sim
