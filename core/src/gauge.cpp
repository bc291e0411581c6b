#include "psocal/gauge.hpp"

#include "psocal/small_linalg.hpp"

namespace psocal {

template <typename Scalar>
Status canonicalise(const InverseModel<Scalar>& in, InverseModel<Scalar>& out) {
  if (!all_finite(in.K) || !all_finite(in.f0)) return Status::kNonFiniteInput;
  // K = Q U (QR); then Q^T K = U is upper triangular. Flipping signs of rows of U (and columns
  // of Q) makes the diagonal positive while keeping Q orthogonal.
  Mat3<Scalar> Q;
  Mat3<Scalar> U;
  qr3(in.K, Q, U);
  // A pivot at rounding level relative to the matrix is as singular as an exact zero.
  const Scalar floor = Scalar(64) * Eigen::NumTraits<Scalar>::epsilon() * U.cwiseAbs().maxCoeff();
  for (int i = 0; i < 3; ++i) {
    if (!(std::abs(U(i, i)) > floor)) return Status::kSingularModel;
    if (U(i, i) < Scalar(0)) {
      U.row(i) = -U.row(i);
      Q.col(i) = -Q.col(i);
    }
  }
  out.K = U;
  out.f0 = Q.transpose() * in.f0;
  return Status::kOk;
}

template <typename Scalar>
Status canonicalise(const ForwardModel<Scalar>& in, ForwardModel<Scalar>& out) {
  InverseModel<Scalar> inverse;
  Status status = to_inverse(in, inverse);
  if (status != Status::kOk) return status;
  status = canonicalise(inverse, inverse);
  if (status != Status::kOk) return status;
  ForwardModel<Scalar> forward;
  status = to_forward(inverse, forward);
  if (status != Status::kOk) return status;
  // The inverse of an upper-triangular matrix is upper triangular; clear rounding below it.
  forward.Ka.template triangularView<Eigen::StrictlyLower>().setZero();
  out = forward;
  return Status::kOk;
}

template <typename Scalar>
bool is_canonical(const InverseModel<Scalar>& m, Scalar tolerance) {
  const Scalar scale = m.K.cwiseAbs().maxCoeff();
  for (int i = 0; i < 3; ++i) {
    if (!(m.K(i, i) > Scalar(0))) return false;
    for (int j = 0; j < i; ++j) {
      if (!(std::abs(m.K(i, j)) <= tolerance * scale)) return false;
    }
  }
  return true;
}

template Status canonicalise(const InverseModel<float>&, InverseModel<float>&);
template Status canonicalise(const InverseModel<double>&, InverseModel<double>&);
template Status canonicalise(const ForwardModel<float>&, ForwardModel<float>&);
template Status canonicalise(const ForwardModel<double>&, ForwardModel<double>&);
template bool is_canonical(const InverseModel<float>&, float);
template bool is_canonical(const InverseModel<double>&, double);

}  // namespace psocal
