// Pose residuals of the modulus observation and their analytic derivatives.
//
// All functions work in normalised coordinates: n = (N - zero_g) / scale is a pose in nominal g,
// and (Kn, f0n) the calibration in those units, so f = Kn n - f0n. Parameters span O(1) there
// instead of the ten orders of magnitude of raw counts.
#pragma once

#include "psocal/types.hpp"

#include <cstdint>

namespace psocal {

/// How the optimised parameters are laid out.
enum class Parameterization : std::uint8_t {
  /// The paper's twelve: Kn row-major (9), then f0n (3). Rank-deficient by the rotation gauge.
  kFull12 = 12,
  /// The canonical nine: Kn11 Kn12 Kn13 Kn22 Kn23 Kn33 (upper triangle), then f0n (3).
  kGaugeFixed9 = 9,
};

/// Number of parameters of a layout.
constexpr int dimension(Parameterization p) { return static_cast<int>(p); }

/// Largest dimension of any layout; sizes fixed buffers.
constexpr int kMaxDimension = 12;

/// Which residual a Jacobian row belongs to.
enum class ResidualKind : std::uint8_t {
  kModulusSquared,  ///< e = g^2 - |f|^2, the residual of the paper's cost, eq. (7).
  kNorm,            ///< r = g - |f|, in g: the one whose noise is the sensor's (for statistics).
};

/// A calibration in normalised coordinates.
template <typename Scalar>
struct NormalisedModel {
  Mat3<Scalar> K = Mat3<Scalar>::Identity();  ///< Nominal-g to g.
  Vec3<Scalar> f0 = Vec3<Scalar>::Zero();     ///< g.
};

/// Parameters `theta` (dimension(p) of them) as a model.
template <typename Scalar>
NormalisedModel<Scalar> unpack(Parameterization p, const Scalar* theta) {
  NormalisedModel<Scalar> m;
  if (p == Parameterization::kFull12) {
    for (int i = 0; i < 9; ++i) m.K(i / 3, i % 3) = theta[i];
    m.f0 = Vec3<Scalar>(theta[9], theta[10], theta[11]);
  } else {
    m.K << theta[0], theta[1], theta[2], Scalar(0), theta[3], theta[4], Scalar(0), Scalar(0),
        theta[5];
    m.f0 = Vec3<Scalar>(theta[6], theta[7], theta[8]);
  }
  return m;
}

/// A model as parameters; for kGaugeFixed9 the part of K below the diagonal is dropped.
template <typename Scalar>
void pack(Parameterization p, const NormalisedModel<Scalar>& m, Scalar* theta) {
  if (p == Parameterization::kFull12) {
    for (int i = 0; i < 9; ++i) theta[i] = m.K(i / 3, i % 3);
    for (int i = 0; i < 3; ++i) theta[9 + i] = m.f0(i);
  } else {
    theta[0] = m.K(0, 0);
    theta[1] = m.K(0, 1);
    theta[2] = m.K(0, 2);
    theta[3] = m.K(1, 1);
    theta[4] = m.K(1, 2);
    theta[5] = m.K(2, 2);
    for (int i = 0; i < 3; ++i) theta[6 + i] = m.f0(i);
  }
}

/// Residual of one pose n, e = g^2 - |f|^2 or r = g - |f|, with f = K n - f0.
template <typename Scalar>
Scalar residual(ResidualKind kind, const NormalisedModel<Scalar>& m, const Vec3<Scalar>& n,
                Scalar gravity) {
  const Vec3<Scalar> f = m.K * n - m.f0;
  if (kind == ResidualKind::kModulusSquared) return gravity * gravity - f.squaredNorm();
  return gravity - f.norm();
}

/// Residual of one pose and its derivative with respect to each parameter of layout p, written
/// to row[0 .. dimension(p)). A pose with f = 0 has no defined norm derivative; the row is zero.
template <typename Scalar>
Scalar residual_row(ResidualKind kind, Parameterization p, const NormalisedModel<Scalar>& m,
                    const Vec3<Scalar>& n, Scalar gravity, Scalar* row) {
  const Vec3<Scalar> f = m.K * n - m.f0;
  const Scalar f2 = f.squaredNorm();
  Scalar r;
  Scalar w;  // d(residual) / d(f_a) = w f_a
  if (kind == ResidualKind::kModulusSquared) {
    r = gravity * gravity - f2;
    w = Scalar(-2);
  } else {
    const Scalar norm = std::sqrt(f2);
    r = gravity - norm;
    w = norm > Scalar(0) ? Scalar(-1) / norm : Scalar(0);
  }
  const Vec3<Scalar> wf = w * f;
  if (p == Parameterization::kFull12) {
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) row[3 * a + b] = wf(a) * n(b);
      row[9 + a] = -wf(a);
    }
  } else {
    row[0] = wf(0) * n(0);
    row[1] = wf(0) * n(1);
    row[2] = wf(0) * n(2);
    row[3] = wf(1) * n(1);
    row[4] = wf(1) * n(2);
    row[5] = wf(2) * n(2);
    for (int a = 0; a < 3; ++a) row[6 + a] = -wf(a);
  }
  return r;
}

}  // namespace psocal
