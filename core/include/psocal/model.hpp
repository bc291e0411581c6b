// The accelerometer model of the seed paper, eq. (1)-(2), in its two forms.
//
// Forward (what the sensor does):  N = Ka f + Da       N in counts (per second for pulse counters)
// Inverse (what calibration uses): f = K N - f0        K = Ka^-1, f0 = Ka^-1 Da
// f is the specific force in units of standard gravity (g).
#pragma once

#include "psocal/status.hpp"
#include "psocal/types.hpp"

namespace psocal {

/// Sensor model as the sensor produces counts: N = Ka f + Da.
template <typename Scalar>
struct ForwardModel {
  Mat3<Scalar> Ka =
      Mat3<Scalar>::Identity();  ///< Counts per g: scale on the diagonal, cross-axis off it.
  Vec3<Scalar> Da = Vec3<Scalar>::Zero();  ///< Bias in counts.
};

/// Calibration as applied to counts: f = K N - f0.
template <typename Scalar>
struct InverseModel {
  Mat3<Scalar> K = Mat3<Scalar>::Identity();  ///< g per count.
  Vec3<Scalar> f0 = Vec3<Scalar>::Zero();     ///< g.
};

/// Specific force (g) from counts N under calibration `m`.
template <typename Scalar>
Vec3<Scalar> apply(const InverseModel<Scalar>& m, const Vec3<Scalar>& counts) {
  return m.K * counts - m.f0;
}

/// Counts the sensor `m` produces for specific force `f` (g), noise-free.
template <typename Scalar>
Vec3<Scalar> predict(const ForwardModel<Scalar>& m, const Vec3<Scalar>& f) {
  return m.Ka * f + m.Da;
}

/// Inverse of a forward model. kSingularModel when Ka is not invertible, kNonFiniteInput on NaN.
template <typename Scalar>
Status to_inverse(const ForwardModel<Scalar>& in, InverseModel<Scalar>& out);

/// Forward form of a calibration. kSingularModel when K is not invertible, kNonFiniteInput on NaN.
template <typename Scalar>
Status to_forward(const InverseModel<Scalar>& in, ForwardModel<Scalar>& out);

}  // namespace psocal
