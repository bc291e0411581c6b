#include "psocal/certificate.hpp"

#include "psocal/small_linalg.hpp"

#include <limits>

namespace psocal {
namespace {

// d x / d theta at the canonical model: column k is the change of (P upper, q) along the k-th
// canonical parameter (K11 K12 K13 K22 K23 K33 f0), from P = K^T K / d, q = K^T f0 / d.
template <typename Scalar>
Mat<Scalar, 9, 9> algebraic_jacobian(const NormalisedModel<Scalar>& m, Scalar gravity) {
  const Scalar d = gravity * gravity - m.f0.squaredNorm();
  const Mat3<Scalar> p = m.K.transpose() * m.K / d;
  const Vec3<Scalar> q = m.K.transpose() * m.f0 / d;
  Mat<Scalar, 9, 9> j;
  auto put = [&](int col, const Mat3<Scalar>& dp, const Vec3<Scalar>& dq) {
    j.col(col) << dp(0, 0), dp(0, 1), dp(0, 2), dp(1, 1), dp(1, 2), dp(2, 2), dq(0), dq(1), dq(2);
  };
  const int rows[6] = {0, 0, 0, 1, 1, 2};
  const int cols[6] = {0, 1, 2, 1, 2, 2};
  for (int k = 0; k < 6; ++k) {
    Mat3<Scalar> e = Mat3<Scalar>::Zero();
    e(rows[k], cols[k]) = Scalar(1);
    put(k, (e.transpose() * m.K + m.K.transpose() * e) / d, e.transpose() * m.f0 / d);
  }
  for (int i = 0; i < 3; ++i) {
    // dd = -2 f0_i: P and q scale as 1 / d.
    const Scalar w = Scalar(2) * m.f0(i) / d;
    put(6 + i, w * p, m.K.row(i).transpose() / d + w * q);
  }
  return j;
}

// Frobenius norm of R^-1 (R upper triangular): bounds |dx| <= |R^-1|_F |R dx|.
template <typename Scalar>
Scalar inverse_frobenius(const Mat<Scalar, 9, 9>& r) {
  Scalar sum = Scalar(0);
  for (int j = 0; j < 9; ++j) {
    Vec<Scalar, 9> col = Vec<Scalar, 9>::Zero();  // column j of R^-1, by back substitution
    for (int i = j; i >= 0; --i) {
      Scalar v = i == j ? Scalar(1) : Scalar(0);
      for (int k = i + 1; k <= j; ++k) v -= r(i, k) * col(k);
      col(i) = v / r(i, i);
    }
    sum += col.squaredNorm();
  }
  return std::sqrt(sum);
}

// Largest |f0| of any x within distance eps of x* (|dx| <= eps), from |f0|^2 = g^2 t / (1 + t)
// with t = q^T P^-1 q <= (|q*| + eps)^2 / (lambda_min(P*) - sqrt(2) eps). Infinite when the
// ball reaches a P that is not positive definite.
template <typename Scalar>
Scalar bias_bound_of_ball(const AlgebraicVector<Scalar>& x, Scalar eps, Scalar gravity) {
  Mat3<Scalar> p;
  p << x(0), x(1), x(2), x(1), x(3), x(4), x(2), x(4), x(5);
  const Scalar lambda = symmetric_eigenvalues<Scalar, 3>(p)(0);
  // |dP|_2 <= |dP|_F <= sqrt(2) |dx_P|: off-diagonals appear twice in P, once in x.
  const Scalar floor = lambda - std::sqrt(Scalar(2)) * eps;
  if (!(floor > Scalar(0))) return std::numeric_limits<Scalar>::infinity();
  const Scalar qn = Vec3<Scalar>(x(6), x(7), x(8)).norm() + eps;
  const Scalar t = qn * qn / floor;
  return gravity * std::sqrt(t / (Scalar(1) + t));
}

}  // namespace

template <typename Scalar>
Status CertificateWork<Scalar>::start(Span<Vec3<Scalar>> poses, Scalar gravity, Scalar f_max,
                                      const AlgebraicFit<Scalar>& fit,
                                      const AlgebraicVector<Scalar>& x,
                                      const NormalisedModel<Scalar>& model, Scalar threshold) {
  out_ = Certificate<Scalar>{};
  part_ = 3;
  if (!std::isfinite(gravity) || !std::isfinite(f_max) || !std::isfinite(threshold) ||
      !all_finite(x) || !all_finite(model.K) || !all_finite(model.f0)) {
    return Status::kNonFiniteInput;
  }
  if (!(gravity > Scalar(0)) || !(f_max > Scalar(0)) || !(f_max < gravity) ||
      !(threshold > Scalar(0)) || poses.size < 9) {
    return Status::kInvalidArgument;
  }
  out_.bias_bound = f_max;
  poses_ = poses;
  gravity_ = gravity;
  f_max_ = f_max;
  threshold_ = threshold;
  fit_ = &fit;
  x_ = x;
  model_ = model;
  sigma_.setZero();
  part_ = 0;
  return Status::kOk;
}

template <typename Scalar>
void CertificateWork<Scalar>::bound() {
  const Scalar g2 = gravity_ * gravity_;
  // Both sums directly from the residuals, so neither carries the factor's rounding.
  Scalar cost = Scalar(0);
  Scalar norm_squares = Scalar(0);
  for (const Vec3<Scalar>& n : poses_) {
    const Vec3<Scalar> f = model_.K * n - model_.f0;
    const Scalar e = g2 - f.squaredNorm();
    cost += e * e;
    const Scalar r = gravity_ - f.norm();
    norm_squares += r * r;
  }
  norm_squares_ = norm_squares;
  const Scalar s_min = algebraic_cost(poses_, x_);
  const Scalar r_inverse = inverse_frobenius(fit_->factor());

  // Rounds of: the ellipsoid S(x) <= cost / (g^2 - f^2)^2 around x*, then the largest |f0| in
  // the ball that contains it. Each round's f is a valid bound for every better calibration.
  Scalar f = f_max_;
  Scalar rho = Scalar(0);
  for (int round = 0; round < 6; ++round) {
    const Scalar c = g2 - f * f;
    const Scalar excess = cost / (c * c) - s_min;
    rho = excess > Scalar(0) ? std::sqrt(excess) : Scalar(0);
    const Scalar tighter = bias_bound_of_ball(x_, rho * r_inverse, gravity_);
    if (!(tighter < f)) break;
    f = tighter;
  }
  rho_ = rho;
  out_.tightened_bias_bound = f;
  const Scalar c = g2 - f * f;
  out_.lower_bound = c * c * s_min;
  out_.relative_gap = cost > Scalar(0) ? (cost - out_.lower_bound) / cost : Scalar(0);
}

template <typename Scalar>
void CertificateWork<Scalar>::uncertainty() {
  // The nine canonical 1-sigma from the Fisher information and the norm residuals.
  Information<Scalar> info_factor = information_matrix(poses_, model_, gravity_);
  const Scalar dof = static_cast<Scalar>(poses_.size) - Scalar(9);
  sigma_.setConstant(std::numeric_limits<Scalar>::infinity());
  if (dof > Scalar(0) && cholesky<Scalar, 9>(info_factor)) {
    sigma_ = (norm_squares_ / dof * cholesky_inverse<Scalar, 9>(info_factor).diagonal())
                 .cwiseMax(Scalar(0))
                 .cwiseSqrt();
  }
}

template <typename Scalar>
void CertificateWork<Scalar>::region() {
  // The region in canonical parameters, to first order: R J dtheta within rho.
  Scalar worst = Scalar(0);
  if (rho_ > Scalar(0)) {
    // Lazy (coefficient-wise) products: Eigen's blocked product of 9x9 matrices could reach
    // for a heap workspace.
    const Mat<Scalar, 9, 9> m = fit_->factor().lazyProduct(algebraic_jacobian(model_, gravity_));
    Mat<Scalar, 9, 9> region = m.transpose().lazyProduct(m);
    if (!cholesky<Scalar, 9>(region)) {
      worst = std::numeric_limits<Scalar>::infinity();
    } else {
      const Vec<Scalar, 9> c_diag = cholesky_inverse<Scalar, 9>(region).diagonal();
      for (int k = 0; k < 9; ++k) {
        const Scalar half = rho_ * std::sqrt(c_diag(k) > Scalar(0) ? c_diag(k) : Scalar(0));
        const Scalar ratio = half / sigma_(k);
        if (!(ratio <= worst)) worst = ratio;  // NaN (0 / 0 never: half > 0 here) stays worst
      }
    }
  }
  out_.region_sigma = worst;
  out_.certified = worst <= threshold_ && model_.f0.norm() <= f_max_;
}

template <typename Scalar>
bool CertificateWork<Scalar>::step() {
  switch (part_) {
    case 0: bound(); break;
    case 1: uncertainty(); break;
    case 2: region(); break;
    default: return false;
  }
  return ++part_ < 3;
}

template <typename Scalar>
Status certify(Span<Vec3<Scalar>> poses, Scalar gravity, Scalar f_max,
               const AlgebraicFit<Scalar>& fit, const AlgebraicVector<Scalar>& x,
               const NormalisedModel<Scalar>& model, Scalar threshold, Certificate<Scalar>& out,
               Vec<Scalar, 9>* sigma) {
  CertificateWork<Scalar> work;
  const Status status = work.start(poses, gravity, f_max, fit, x, model, threshold);
  if (status == Status::kOk) {
    while (work.step()) {
    }
    if (sigma != nullptr) *sigma = work.sigma();
  }
  out = work.certificate();
  return status;
}

template class CertificateWork<float>;
template class CertificateWork<double>;
template Status certify(Span<Vec3<float>>, float, float, const AlgebraicFit<float>&,
                        const AlgebraicVector<float>&, const NormalisedModel<float>&, float,
                        Certificate<float>&, Vec<float, 9>*);
template Status certify(Span<Vec3<double>>, double, double, const AlgebraicFit<double>&,
                        const AlgebraicVector<double>&, const NormalisedModel<double>&, double,
                        Certificate<double>&, Vec<double, 9>*);

}  // namespace psocal
