#include "psocal/closed_form.hpp"

#include "psocal/small_linalg.hpp"

namespace psocal {

template <typename Scalar>
AlgebraicVector<Scalar> algebraic_row(const Vec3<Scalar>& n) {
  AlgebraicVector<Scalar> a;
  a << n(0) * n(0), Scalar(2) * n(0) * n(1), Scalar(2) * n(0) * n(2), n(1) * n(1),
      Scalar(2) * n(1) * n(2), n(2) * n(2), Scalar(-2) * n(0), Scalar(-2) * n(1), Scalar(-2) * n(2);
  return a;
}

template <typename Scalar>
AlgebraicVector<Scalar> algebraic_parameters(const NormalisedModel<Scalar>& m, Scalar gravity) {
  const Scalar d = gravity * gravity - m.f0.squaredNorm();
  const Mat3<Scalar> p = m.K.transpose() * m.K / d;
  const Vec3<Scalar> q = m.K.transpose() * m.f0 / d;
  AlgebraicVector<Scalar> x;
  x << p(0, 0), p(0, 1), p(0, 2), p(1, 1), p(1, 2), p(2, 2), q(0), q(1), q(2);
  return x;
}

template <typename Scalar>
Scalar algebraic_cost(Span<Vec3<Scalar>> poses, const AlgebraicVector<Scalar>& x) {
  Scalar sum = Scalar(0);
  for (const Vec3<Scalar>& n : poses) {
    const Scalar e = Scalar(1) - algebraic_row(n).dot(x);
    sum += e * e;
  }
  return sum;
}

template <typename Scalar>
void AlgebraicFit<Scalar>::reset() {
  r_.setZero();
  rhs_.setZero();
  residual_ = Scalar(0);
  rows_ = 0;
}

template <typename Scalar>
void AlgebraicFit<Scalar>::add(const Vec3<Scalar>& n, Scalar weight) {
  if (!(weight > Scalar(0))) return;
  const Scalar root = std::sqrt(weight);
  AlgebraicVector<Scalar> row = root * algebraic_row(n);
  Scalar target = root;
  // Givens rotations of the new row into R, column by column: R stays upper triangular and the
  // row's remainder after column 8 is its part of the residual.
  for (int k = 0; k < kAlgebraicUnknowns; ++k) {
    const Scalar b = row(k);
    if (b == Scalar(0)) continue;
    const Scalar a = r_(k, k);
    const Scalar h = std::sqrt(a * a + b * b);
    const Scalar c = a / h;
    const Scalar s = b / h;
    r_(k, k) = h;
    row(k) = Scalar(0);
    for (int col = k + 1; col < kAlgebraicUnknowns; ++col) {
      const Scalar rk = r_(k, col);
      const Scalar rr = row(col);
      r_(k, col) = c * rk + s * rr;
      row(col) = -s * rk + c * rr;
    }
    const Scalar tk = rhs_(k);
    rhs_(k) = c * tk + s * target;
    target = -s * tk + c * target;
  }
  residual_ += target * target;
  ++rows_;
}

template <typename Scalar>
Status AlgebraicFit<Scalar>::solve(AlgebraicVector<Scalar>& x) const {
  if (!all_finite(r_) || !all_finite(rhs_)) return Status::kNonFiniteInput;
  const Scalar largest = r_.diagonal().cwiseAbs().maxCoeff();
  // A diagonal this far below the largest is rounding: that direction of x is not observed.
  const Scalar floor = Scalar(64) * Eigen::NumTraits<Scalar>::epsilon() * largest;
  if (rows_ < static_cast<std::size_t>(kAlgebraicUnknowns) || !(largest > Scalar(0))) {
    return Status::kTooFewIndependentPoses;
  }
  for (int k = 0; k < kAlgebraicUnknowns; ++k) {
    if (!(std::abs(r_(k, k)) > floor)) return Status::kTooFewIndependentPoses;
  }
  for (int i = kAlgebraicUnknowns - 1; i >= 0; --i) {
    Scalar v = rhs_(i);
    for (int k = i + 1; k < kAlgebraicUnknowns; ++k) v -= r_(i, k) * x(k);
    x(i) = v / r_(i, i);
  }
  return all_finite(x) ? Status::kOk : Status::kNonFiniteInput;
}

template <typename Scalar>
Status calibration_from_algebraic(const AlgebraicVector<Scalar>& x, Scalar gravity,
                                  NormalisedModel<Scalar>& out) {
  if (!all_finite(x) || !std::isfinite(gravity)) return Status::kNonFiniteInput;
  Mat3<Scalar> p;
  p << x(0), x(1), x(2), x(1), x(3), x(4), x(2), x(4), x(5);
  const Vec3<Scalar> q(x(6), x(7), x(8));
  Mat3<Scalar> factor = p;
  if (!cholesky<Scalar, 3>(factor)) return Status::kPNotPositiveDefinite;
  const Vec3<Scalar> n0 = cholesky_solve<Scalar, 3>(factor, q);
  const Scalar s = Scalar(1) + q.dot(n0);
  if (!(s > Scalar(0))) return Status::kScaleNotPositive;
  // K^T K = (g^2 / s) P = U^T U with U = sqrt(g^2 / s) L^T: upper triangular, positive diagonal.
  const Scalar root = gravity / std::sqrt(s);
  Mat3<Scalar> k = Mat3<Scalar>::Zero();
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) k(i, j) = root * factor(j, i);
  }
  out.K = k;
  out.f0 = k * n0;
  return all_finite(out.K) && all_finite(out.f0) ? Status::kOk : Status::kNonFiniteInput;
}

template <typename Scalar>
Status closed_form(Span<Vec3<Scalar>> poses, Scalar gravity, NormalisedModel<Scalar>& out) {
  AlgebraicFit<Scalar> fit;
  for (const Vec3<Scalar>& n : poses) fit.add(n);
  AlgebraicVector<Scalar> x;
  const Status status = fit.solve(x);
  if (status != Status::kOk) return status;
  return calibration_from_algebraic(x, gravity, out);
}

// The check reads Scalar>> in the template arguments as a shift: Scalar is a type here, and
// parentheses around it would not compile.
// NOLINTBEGIN(bugprone-macro-parentheses)
#define PSOCAL_CLOSED_FORM(Scalar)                                                               \
  template AlgebraicVector<Scalar> algebraic_row(const Vec3<Scalar>&);                           \
  template AlgebraicVector<Scalar> algebraic_parameters(const NormalisedModel<Scalar>&, Scalar); \
  template Scalar algebraic_cost(Span<Vec3<Scalar>>, const AlgebraicVector<Scalar>&);            \
  template class AlgebraicFit<Scalar>;                                                           \
  template Status calibration_from_algebraic(const AlgebraicVector<Scalar>&, Scalar,             \
                                             NormalisedModel<Scalar>&);                          \
  template Status closed_form(Span<Vec3<Scalar>>, Scalar, NormalisedModel<Scalar>&);
// NOLINTEND(bugprone-macro-parentheses)
PSOCAL_CLOSED_FORM(float)
PSOCAL_CLOSED_FORM(double)
#undef PSOCAL_CLOSED_FORM

}  // namespace psocal
