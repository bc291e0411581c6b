// The gauge of the modulus observation and its canonical form.
//
// |R f| = |f| for every orthogonal R, so (K, f0) and (R K, R f0) fit the poses equally well:
// only nine numbers are observable. psocal fixes the gauge by one canonical form: K upper
// triangular with a positive diagonal (and so Ka = K^-1 too). Upper-triangular Ka puts the
// z sensing axis on the frame's z axis and the y sensing axis in the frame's y-z plane.
// Every reported result is canonical; truths are compared in canonical form or by invariants.
#pragma once

#include "psocal/model.hpp"

namespace psocal {

/// The unique (R K, R f0), R orthogonal, with R K upper triangular and a positive diagonal.
/// kNonFiniteInput on NaN, kSingularModel when K is singular.
template <typename Scalar>
Status canonicalise(const InverseModel<Scalar>& in, InverseModel<Scalar>& out);

/// Canonical forward form: Ka upper triangular with a positive diagonal, Da unchanged.
template <typename Scalar>
Status canonicalise(const ForwardModel<Scalar>& in, ForwardModel<Scalar>& out);

/// True when K is upper triangular (to `tolerance` relative to its largest entry) with a
/// positive diagonal.
template <typename Scalar>
bool is_canonical(const InverseModel<Scalar>& m, Scalar tolerance);

/// The quantities every member of a gauge orbit shares: Ka Ka^T and Da.
template <typename Scalar>
struct GaugeInvariants {
  Mat3<Scalar> KaKaT = Mat3<Scalar>::Zero();  ///< Ka Ka^T, counts^2 per g^2 (symmetric).
  Vec3<Scalar> Da = Vec3<Scalar>::Zero();     ///< Bias, counts.
};

/// Invariants of a forward model.
template <typename Scalar>
GaugeInvariants<Scalar> invariants(const ForwardModel<Scalar>& m) {
  return {m.Ka * m.Ka.transpose(), m.Da};
}

}  // namespace psocal
