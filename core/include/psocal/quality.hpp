// How good a calibration is: residuals, 1-sigma uncertainties from the Fisher information,
// conditioning, and a verdict with its reasons.
#pragma once

#include "psocal/calibrator.hpp"
#include "psocal/fisher.hpp"
#include "psocal/small_linalg.hpp"

#include <cstdint>

namespace psocal {

/// Reasons a calibration fails its checks (bit flags).
enum QualityFailure : std::uint8_t {
  kResidualTooHigh = 1u << 0,        ///< residual_rms_ug above max_residual_rms_ug.
  kParameterOutOfBounds = 1u << 1,   ///< A canonical parameter outside the nominal tolerances.
  kPoorlyConditioned = 1u << 2,      ///< Information condition above max_condition.
  kTooFewPosesForQuality = 1u << 3,  ///< Fewer poses than min_poses (no residual check left).
};

/// Name of one failure bit ("residual_too_high", ...); nullptr for a bit not defined.
constexpr const char* to_string(QualityFailure failure) {
  switch (failure) {
    case kResidualTooHigh: return "residual_too_high";
    case kParameterOutOfBounds: return "parameter_out_of_bounds";
    case kPoorlyConditioned: return "poorly_conditioned";
    case kTooFewPosesForQuality: return "too_few_poses";
  }
  return nullptr;
}

template <typename Scalar>
struct QualityConfig {
  Scalar max_residual_rms_ug = Scalar(2000);  ///< Largest acceptable RMS of g - |f|, micro-g.
  Scalar max_condition = Scalar(1000);        ///< Largest acceptable information condition.
  std::uint32_t min_poses = 12;               ///< Poses needed, > 9 so residuals are checked.
};

template <typename Scalar>
struct QualityReport {
  Scalar residual_rms_ug = Scalar(0);  ///< RMS over the poses of g - |f_j|, micro-g.
  Scalar condition = Scalar(0);        ///< Of the information at the result.
  std::uint32_t poses = 0;             ///< Poses used.
  /// 1-sigma of the nine canonical normalised parameters (Kn11 Kn12 Kn13 Kn22 Kn23 Kn33 f0).
  Vec<Scalar, 9> sigma_normalised = Vec<Scalar, 9>::Zero();
  /// Covariance of those nine (sigma_normalised is the root of its diagonal).
  Information<Scalar> covariance = Information<Scalar>::Zero();
  InverseModel<Scalar> sigma_inverse{};  ///< 1-sigma of K and f0 (zero below the diagonal).
  ForwardModel<Scalar> sigma_forward{};  ///< 1-sigma of Ka and Da (zero below the diagonal).
  std::uint8_t failures = 0;             ///< QualityFailure bits; 0 is a pass.
  bool pass() const { return failures == 0; }
};

/// Judges `result` on `problem`. The covariance is s^2 (J^T J)^-1 with J the norm-residual
/// Jacobian and s^2 = sum r^2 / (poses - 9), propagated linearly to K, f0, Ka and Da.
/// kBadState when the result is not usable, kInvalidArgument for a bad configuration.
template <typename Scalar>
Status assess(const CalibrationProblem<Scalar>& problem, const CalibrationResult<Scalar>& result,
              const QualityConfig<Scalar>& config, QualityReport<Scalar>& report);

/// assess() in bounded steps, for a poll loop: start() makes the checks of the arguments (its
/// error, or kBusy) and the residuals, then each step() adds kInformationPosesPerStep poses
/// to the information, then runs one JacobiEigenvalues step (nine rotations) of its
/// eigenvalues, then the covariance, then its propagation and the verdict (at most kSteps
/// calls), returning kBusy until it ends with kOk; report() then holds what assess() writes.
/// `problem` must outlive the run.
template <typename Scalar>
class QualityWork {
 public:
  static constexpr int kSteps =
      static_cast<int>((kMaxPoses + kInformationPosesPerStep - 1) / kInformationPosesPerStep) +
      JacobiEigenvalues<Scalar, 9>::kMaxSteps + 2;
  Status start(const CalibrationProblem<Scalar>& problem, const CalibrationResult<Scalar>& result,
               const QualityConfig<Scalar>& config);
  Status step();
  const QualityReport<Scalar>& report() const { return report_; }

 private:
  enum class Part : std::uint8_t { kIdle, kInformation, kEigenvalues, kCovariance, kVerdict };
  const CalibrationProblem<Scalar>* problem_ = nullptr;
  NormalisedModel<Scalar> model_{};
  QualityConfig<Scalar> config_{};
  Scalar sum_squares_ = Scalar(0);
  FisherReport<Scalar> fisher_{};
  std::size_t summed_ = 0;  // poses in fisher_.information so far
  JacobiEigenvalues<Scalar, 9> jacobi_{};
  QualityReport<Scalar> report_{};
  bool has_covariance_ = false;  // the information was definite: sigmas to propagate
  Part part_ = Part::kIdle;
};

/// Name of the first failure in `failures` ("pass", "residual_too_high", ...).
constexpr const char* verdict_name(std::uint8_t failures) {
  if (failures == 0) return "pass";
  if (failures & kTooFewPosesForQuality) return to_string(kTooFewPosesForQuality);
  if (failures & kPoorlyConditioned) return to_string(kPoorlyConditioned);
  if (failures & kParameterOutOfBounds) return to_string(kParameterOutOfBounds);
  return to_string(kResidualTooHigh);
}

}  // namespace psocal
