// The closed form of the modulus cost: the algebraic ellipsoid fit and the calibration it gives.
//
// With d = g^2 - |f0|^2, P = K^T K / d and q = K^T f0 / d, exactly
//     sum_j (g^2 - |K n_j - f0|^2)^2 = d^2 * S(P, q),  S = sum_j (1 - n_j^T P n_j + 2 q^T n_j)^2,
// and S is linear least squares in the nine numbers x = (P11 P12 P13 P22 P23 P33 q1 q2 q3).
// Its minimiser gives a calibration with no guess and no search: n0 = P^-1 q, s = 1 + q^T n0,
// K^T K = g^2 P / s (K by Cholesky: already canonical), f0 = K n0. docs/calibration.md derives
// it. The rows are folded into a 9x9 triangular factor by Givens rotations, one pose at a time
// (never the squared normal equations), so the fit is sound in float and its work is bounded
// per pose.
#pragma once

#include "psocal/residuals.hpp"
#include "psocal/status.hpp"

#include <cstddef>

namespace psocal {

/// Unknowns of the algebraic fit: the upper triangle of P, then q.
constexpr int kAlgebraicUnknowns = 9;

template <typename Scalar>
using AlgebraicVector = Vec<Scalar, kAlgebraicUnknowns>;

/// The row of the design matrix of pose n: a^T x = n^T P n - 2 q^T n, whose target is 1.
template <typename Scalar>
AlgebraicVector<Scalar> algebraic_row(const Vec3<Scalar>& n);

/// (P, q) of a calibration: x = (P upper triangle, q) with d = g^2 - |f0|^2. d must be nonzero.
template <typename Scalar>
AlgebraicVector<Scalar> algebraic_parameters(const NormalisedModel<Scalar>& m, Scalar gravity);

/// S(P, q) = sum_j (1 - a_j^T x)^2 over poses n_j.
template <typename Scalar>
Scalar algebraic_cost(Span<Vec3<Scalar>> poses, const AlgebraicVector<Scalar>& x);

/// The least-squares fit, accumulated pose by pose: R (9x9 upper triangular, A^T A = R^T R),
/// its right-hand side and the residual the rotations leave behind.
template <typename Scalar>
class AlgebraicFit {
 public:
  /// Forgets every pose.
  void reset();
  /// Folds in pose n with weight w >= 0 (row and target scaled by sqrt(w)); O(9 x 10) work.
  void add(const Vec3<Scalar>& n, Scalar weight = Scalar(1));
  /// Poses folded in with a nonzero weight.
  std::size_t rows() const { return rows_; }
  /// Solves for x. kTooFewIndependentPoses when fewer than nine poses are independent (a
  /// diagonal of R below rounding relative to the largest); kNonFiniteInput on NaN.
  Status solve(AlgebraicVector<Scalar>& x) const;
  /// S at the least-squares solution: the residual left after every rotation.
  Scalar minimum() const { return residual_; }
  /// The triangular factor: A^T A = R^T R.
  const Mat<Scalar, kAlgebraicUnknowns, kAlgebraicUnknowns>& factor() const { return r_; }

 private:
  Mat<Scalar, kAlgebraicUnknowns, kAlgebraicUnknowns> r_ =
      Mat<Scalar, kAlgebraicUnknowns, kAlgebraicUnknowns>::Zero();
  AlgebraicVector<Scalar> rhs_ = AlgebraicVector<Scalar>::Zero();
  Scalar residual_ = Scalar(0);
  std::size_t rows_ = 0;
};

/// The calibration of a least-squares x, canonical (K upper triangular, positive diagonal).
/// kPNotPositiveDefinite, kScaleNotPositive (s <= 0), kNonFiniteInput.
template <typename Scalar>
Status calibration_from_algebraic(const AlgebraicVector<Scalar>& x, Scalar gravity,
                                  NormalisedModel<Scalar>& out);

/// The whole closed form over `poses` (every weight 1): fit, solve, calibration.
template <typename Scalar>
Status closed_form(Span<Vec3<Scalar>> poses, Scalar gravity, NormalisedModel<Scalar>& out);

}  // namespace psocal
