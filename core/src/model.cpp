#include "psocal/model.hpp"

#include <Eigen/LU>

namespace psocal {
namespace {

// Inverts a 3x3 matrix, refusing ones whose reciprocal condition is below what Scalar resolves.
template <typename Scalar>
Status invert(const Mat3<Scalar>& m, Mat3<Scalar>& inverse) {
  if (!all_finite(m)) return Status::kNonFiniteInput;
  const Scalar norm = m.cwiseAbs().rowwise().sum().maxCoeff();
  const Scalar det = m.determinant();
  if (!(norm > Scalar(0)) || !(std::abs(det) > Scalar(0))) return Status::kSingularModel;
  inverse = m.inverse();
  const Scalar inverse_norm = inverse.cwiseAbs().rowwise().sum().maxCoeff();
  const Scalar limit = Scalar(1) / (Scalar(100) * Eigen::NumTraits<Scalar>::epsilon());
  if (!all_finite(inverse) || norm * inverse_norm > limit) return Status::kSingularModel;
  return Status::kOk;
}

}  // namespace

template <typename Scalar>
Status to_inverse(const ForwardModel<Scalar>& in, InverseModel<Scalar>& out) {
  if (!all_finite(in.Da)) return Status::kNonFiniteInput;
  Mat3<Scalar> K;
  const Status status = invert(in.Ka, K);
  if (status != Status::kOk) return status;
  out.K = K;
  out.f0 = K * in.Da;
  return Status::kOk;
}

template <typename Scalar>
Status to_forward(const InverseModel<Scalar>& in, ForwardModel<Scalar>& out) {
  if (!all_finite(in.f0)) return Status::kNonFiniteInput;
  Mat3<Scalar> Ka;
  const Status status = invert(in.K, Ka);
  if (status != Status::kOk) return status;
  out.Ka = Ka;
  out.Da = Ka * in.f0;
  return Status::kOk;
}

template Status to_inverse(const ForwardModel<float>&, InverseModel<float>&);
template Status to_inverse(const ForwardModel<double>&, InverseModel<double>&);
template Status to_forward(const InverseModel<float>&, ForwardModel<float>&);
template Status to_forward(const InverseModel<double>&, ForwardModel<double>&);

}  // namespace psocal
