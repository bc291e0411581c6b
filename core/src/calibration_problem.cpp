#include "psocal/calibration_problem.hpp"

#include <algorithm>

namespace psocal {
namespace {

template <typename Scalar>
bool nominal_finite(const NominalSensor<Scalar>& n) {
  return all_finite(n.scale) && all_finite(n.zero_g) && std::isfinite(n.scale_tolerance) &&
         std::isfinite(n.cross_axis_bound) && std::isfinite(n.bias_bound) &&
         std::isfinite(n.gravity);
}

template <typename Scalar>
bool nominal_in_range(const NominalSensor<Scalar>& n) {
  return n.scale_tolerance > Scalar(0) && n.scale_tolerance < Scalar(1) &&
         n.cross_axis_bound > Scalar(0) && n.bias_bound > Scalar(0) &&
         std::sqrt(Scalar(3)) * n.bias_bound < n.gravity;
}

// Poses whose information matrix is worse conditioned than this cannot be solved in Scalar.
template <typename Scalar>
constexpr Scalar degenerate_condition() {
  return Scalar(1e-3) / Eigen::NumTraits<Scalar>::epsilon();
}

}  // namespace

template <typename Scalar>
Status CalibrationProblem<Scalar>::set(Span<Vec3<Scalar>> poses,
                                       const NominalSensor<Scalar>& nominal) {
  Status status = begin_set(poses, nominal);
  while (status == Status::kBusy) status = step_set();
  return status;
}

template <typename Scalar>
Status CalibrationProblem<Scalar>::begin_set(Span<Vec3<Scalar>> poses,
                                             const NominalSensor<Scalar>& nominal) {
  count_ = 0;
  setting_ = false;
  if (poses.size < kMinPoses) return Status::kTooFewPoses;
  if (poses.size > kMaxPoses) return Status::kCapacityExceeded;
  // The documented order: every non-finite value first, then every zero norm, then ranges.
  if (!nominal_finite(nominal)) return Status::kNonFiniteInput;
  for (const Vec3<Scalar>& pose : poses) {
    if (!all_finite(pose)) return Status::kNonFiniteInput;
  }
  if (!(nominal.scale.minCoeff() > Scalar(0)) || !(nominal.gravity > Scalar(0))) {
    return Status::kZeroNorm;
  }
  const Scalar smallest_norm = Scalar(1e-6) * nominal.gravity;
  for (std::size_t i = 0; i < poses.size; ++i) {
    poses_[i] = (poses[i] - nominal.zero_g).cwiseQuotient(nominal.scale);
    if (!(poses_[i].norm() > smallest_norm)) return Status::kZeroNorm;
  }
  if (!nominal_in_range(nominal)) return Status::kInvalidArgument;
  // Observability is judged at the nominal sensor: a pose set that is degenerate there (all
  // alike, coplanar) is degenerate for every sensor within the tolerances. Its information
  // is summed a few poses a step (step_set()).
  observability_.matrix().setZero();
  summed_ = 0;
  setting_nominal_ = nominal;
  setting_count_ = poses.size;
  setting_ = true;
  return Status::kBusy;
}

template <typename Scalar>
Status CalibrationProblem<Scalar>::step_set() {
  if (!setting_) return Status::kBadState;
  if (summed_ < setting_count_) {
    const std::size_t n = std::min(kInformationPosesPerStep, setting_count_ - summed_);
    add_information(observability_.matrix(), Span<Vec3<Scalar>>{poses_.data() + summed_, n},
                    NormalisedModel<Scalar>{}, setting_nominal_.gravity);
    summed_ += n;
    if (summed_ == setting_count_) observability_.start();
    return Status::kBusy;
  }
  if (observability_.step()) return Status::kBusy;
  setting_ = false;
  FisherReport<Scalar> fisher;
  summarise(fisher, observability_.eigenvalues());
  if (!(fisher.condition < degenerate_condition<Scalar>())) return Status::kDegeneratePoses;
  nominal_ = setting_nominal_;
  count_ = setting_count_;
  return Status::kOk;
}

template <typename Scalar>
Scalar CalibrationProblem<Scalar>::cost(const NormalisedModel<Scalar>& m) const {
  const Scalar g2 = nominal_.gravity * nominal_.gravity;
  Scalar sum = Scalar(0);
  for (std::size_t j = 0; j < count_; ++j) {
    const Scalar e = g2 - (m.K * poses_[j] - m.f0).squaredNorm();
    sum += e * e;
  }
  return sum;
}

template <typename Scalar>
Scalar CalibrationProblem<Scalar>::cost_gradient(Parameterization p, const Scalar* theta,
                                                 Scalar* gradient) const {
  const NormalisedModel<Scalar> m = unpack(p, theta);
  const int dim = dimension(p);
  for (int k = 0; k < dim; ++k) gradient[k] = Scalar(0);
  Scalar row[kMaxDimension];
  Scalar sum = Scalar(0);
  for (std::size_t j = 0; j < count_; ++j) {
    const Scalar e =
        residual_row(ResidualKind::kModulusSquared, p, m, poses_[j], nominal_.gravity, row);
    sum += e * e;
    for (int k = 0; k < dim; ++k) gradient[k] += Scalar(2) * e * row[k];
  }
  return sum;
}

template <typename Scalar>
void CalibrationProblem<Scalar>::search_box(Parameterization p, Scalar* lower,
                                            Scalar* upper) const {
  // Kn = K diag(scale): its diagonal is the true-over-nominal scale ratio inverted.
  const Scalar diag_lo = Scalar(1) / (Scalar(1) + nominal_.scale_tolerance);
  const Scalar diag_hi = Scalar(1) / (Scalar(1) - nominal_.scale_tolerance);
  NormalisedModel<Scalar> lo;
  NormalisedModel<Scalar> hi;
  lo.K.setConstant(-nominal_.cross_axis_bound);
  hi.K.setConstant(nominal_.cross_axis_bound);
  lo.K.diagonal().setConstant(diag_lo);
  hi.K.diagonal().setConstant(diag_hi);
  lo.f0.setConstant(-nominal_.bias_bound);
  hi.f0.setConstant(nominal_.bias_bound);
  pack(p, lo, lower);
  pack(p, hi, upper);
}

template <typename Scalar>
InverseModel<Scalar> CalibrationProblem<Scalar>::to_physical(
    const NormalisedModel<Scalar>& m) const {
  // f = Kn (N - zero_g) / scale - f0n = K N - f0 with K = Kn diag(1/scale).
  InverseModel<Scalar> out;
  out.K = m.K * nominal_.scale.cwiseInverse().asDiagonal();
  out.f0 = m.f0 + out.K * nominal_.zero_g;
  return out;
}

template <typename Scalar>
NormalisedModel<Scalar> CalibrationProblem<Scalar>::to_normalised(
    const InverseModel<Scalar>& m) const {
  NormalisedModel<Scalar> out;
  out.K = m.K * nominal_.scale.asDiagonal();
  out.f0 = m.f0 - m.K * nominal_.zero_g;
  return out;
}

template class CalibrationProblem<float>;
template class CalibrationProblem<double>;

}  // namespace psocal
