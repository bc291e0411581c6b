#include "psocal/quality.hpp"

#include "psocal/small_linalg.hpp"

#include <algorithm>
#include <limits>

namespace psocal {
namespace {

// Columns of the map from the nine normalised canonical parameters to the physical upper
// triangles and biases; the map is linear for the inverse model and linearised for Ka = K^-1.
template <typename Scalar>
void propagate(const CalibrationProblem<Scalar>& problem, const NormalisedModel<Scalar>& m,
               const Information<Scalar>& covariance, QualityReport<Scalar>& report) {
  const InverseModel<Scalar> base = problem.to_physical(m);
  ForwardModel<Scalar> forward;
  to_forward(base, forward);
  Mat<Scalar, 12, 9> inverse_map;  // rows: K upper (6), f0 (3), unused (3)
  Mat<Scalar, 12, 9> forward_map;  // rows: Ka upper (6), Da (3), unused (3)
  inverse_map.setZero();
  forward_map.setZero();
  // to_physical is affine: its derivative along a unit step is the step's image less 0's.
  const InverseModel<Scalar> zero =
      problem.to_physical(NormalisedModel<Scalar>{Mat3<Scalar>::Zero(), Vec3<Scalar>::Zero()});
  for (int k = 0; k < 9; ++k) {
    Scalar unit[9] = {};
    unit[k] = Scalar(1);
    const InverseModel<Scalar> step =
        problem.to_physical(unpack(Parameterization::kGaugeFixed9, unit));
    const Mat3<Scalar> dK = step.K - zero.K;
    const Vec3<Scalar> df0 = step.f0 - zero.f0;
    const Mat3<Scalar> dKa = -forward.Ka * dK * forward.Ka;
    const Vec3<Scalar> dDa = dKa * base.f0 + forward.Ka * df0;
    int row = 0;
    for (int i = 0; i < 3; ++i) {
      for (int j = i; j < 3; ++j, ++row) {
        inverse_map(row, k) = dK(i, j);
        forward_map(row, k) = dKa(i, j);
      }
    }
    for (int i = 0; i < 3; ++i) {
      inverse_map(6 + i, k) = df0(i);
      forward_map(6 + i, k) = dDa(i);
    }
  }
  const Vec<Scalar, 12> var_inverse =
      (inverse_map * covariance * inverse_map.transpose()).diagonal();
  const Vec<Scalar, 12> var_forward =
      (forward_map * covariance * forward_map.transpose()).diagonal();
  report.sigma_inverse.K.setZero();
  report.sigma_forward.Ka.setZero();
  int row = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j, ++row) {
      report.sigma_inverse.K(i, j) = std::sqrt(var_inverse(row));
      report.sigma_forward.Ka(i, j) = std::sqrt(var_forward(row));
    }
  }
  for (int i = 0; i < 3; ++i) {
    report.sigma_inverse.f0(i) = std::sqrt(var_inverse(6 + i));
    report.sigma_forward.Da(i) = std::sqrt(var_forward(6 + i));
  }
}

}  // namespace

template <typename Scalar>
Status assess(const CalibrationProblem<Scalar>& problem, const CalibrationResult<Scalar>& result,
              const QualityConfig<Scalar>& config, QualityReport<Scalar>& report) {
  QualityWork<Scalar> work;
  Status status = work.start(problem, result, config);
  while (status == Status::kBusy) status = work.step();
  report = work.report();
  return status;
}

template <typename Scalar>
Status QualityWork<Scalar>::start(const CalibrationProblem<Scalar>& problem,
                                  const CalibrationResult<Scalar>& result,
                                  const QualityConfig<Scalar>& config) {
  part_ = Part::kIdle;
  report_ = QualityReport<Scalar>{};
  if (!(config.max_residual_rms_ug > Scalar(0)) || !(config.max_condition >= Scalar(1)) ||
      config.min_poses <= 9) {
    return Status::kInvalidArgument;
  }
  if (result.status != Status::kOk || problem.pose_count() == 0) return Status::kBadState;
  problem_ = &problem;
  model_ = result.normalised;
  config_ = config;
  const NormalisedModel<Scalar>& m = model_;
  const std::size_t poses = problem.pose_count();
  report_.poses = static_cast<std::uint32_t>(poses);

  sum_squares_ = Scalar(0);
  for (std::size_t j = 0; j < poses; ++j) {
    const Scalar r =
        residual(ResidualKind::kNorm, m, problem.normalised_pose(j), problem.gravity());
    sum_squares_ += r * r;
  }
  report_.residual_rms_ug = std::sqrt(sum_squares_ / static_cast<Scalar>(poses)) * Scalar(1e6);

  fisher_ = FisherReport<Scalar>{};  // its information summed a few poses a step
  summed_ = 0;
  part_ = Part::kInformation;
  return Status::kBusy;
}

template <typename Scalar>
Status QualityWork<Scalar>::step() {
  switch (part_) {
    case Part::kIdle: return Status::kBadState;
    case Part::kInformation: {
      const Span<Vec3<Scalar>> poses = problem_->normalised_poses();
      const std::size_t n = std::min(kInformationPosesPerStep, poses.size - summed_);
      add_information(fisher_.information, Span<Vec3<Scalar>>{poses.data + summed_, n}, model_,
                      problem_->gravity());
      summed_ += n;
      if (summed_ == poses.size) {
        jacobi_.start(fisher_.information);
        part_ = Part::kEigenvalues;
      }
      return Status::kBusy;
    }
    case Part::kEigenvalues:
      if (jacobi_.step()) return Status::kBusy;
      summarise(fisher_, jacobi_.eigenvalues());
      report_.condition = fisher_.condition;
      part_ = Part::kCovariance;
      return Status::kBusy;
    case Part::kCovariance: {
      const Scalar dof = static_cast<Scalar>(report_.poses) - Scalar(9);
      Information<Scalar> factor = fisher_.information;
      has_covariance_ = false;
      if (dof > Scalar(0) && std::isfinite(fisher_.condition) && cholesky<Scalar, 9>(factor)) {
        const Scalar variance = sum_squares_ / dof;
        report_.covariance = variance * cholesky_inverse<Scalar, 9>(factor);
        report_.sigma_normalised = report_.covariance.diagonal().cwiseMax(Scalar(0)).cwiseSqrt();
        has_covariance_ = true;
      } else {
        report_.sigma_normalised.setConstant(std::numeric_limits<Scalar>::infinity());
        report_.covariance.setConstant(std::numeric_limits<Scalar>::infinity());
      }
      part_ = Part::kVerdict;
      return Status::kBusy;
    }
    case Part::kVerdict: break;
  }
  part_ = Part::kIdle;
  const CalibrationProblem<Scalar>& problem = *problem_;
  if (has_covariance_) propagate(problem, model_, report_.covariance, report_);
  // Checks: each adds its reason; more than one may fail.
  if (report_.poses < config_.min_poses) report_.failures |= kTooFewPosesForQuality;
  if (!(fisher_.condition <= config_.max_condition)) report_.failures |= kPoorlyConditioned;
  if (!(report_.residual_rms_ug <= config_.max_residual_rms_ug)) {
    report_.failures |= kResidualTooHigh;
  }
  Scalar lower[kMaxDimension];
  Scalar upper[kMaxDimension];
  Scalar theta[kMaxDimension];
  problem.search_box(Parameterization::kGaugeFixed9, lower, upper);
  pack(Parameterization::kGaugeFixed9, model_, theta);
  for (int k = 0; k < 9; ++k) {
    if (!(theta[k] >= lower[k] && theta[k] <= upper[k])) report_.failures |= kParameterOutOfBounds;
  }
  return Status::kOk;
}

template Status assess(const CalibrationProblem<float>&, const CalibrationResult<float>&,
                       const QualityConfig<float>&, QualityReport<float>&);
template Status assess(const CalibrationProblem<double>&, const CalibrationResult<double>&,
                       const QualityConfig<double>&, QualityReport<double>&);
template class QualityWork<float>;
template class QualityWork<double>;

}  // namespace psocal
