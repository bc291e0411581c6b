// One calibration problem: the static poses, the nominal sensor, and eq. (7) over them.
#pragma once

#include "psocal/fisher.hpp"
#include "psocal/model.hpp"
#include "psocal/residuals.hpp"
#include "psocal/small_linalg.hpp"
#include "psocal/status.hpp"

#include <array>
#include <cstddef>

namespace psocal {

/// Most static poses one problem holds.
constexpr std::size_t kMaxPoses = 32;
/// Fewest poses that can determine the nine observable parameters.
constexpr std::size_t kMinPoses = 9;

/// What the data sheet says about the sensor. Sets the normalisation and the search box, never
/// the answer.
template <typename Scalar>
struct NominalSensor {
  Vec3<Scalar> scale = Vec3<Scalar>::Ones();   ///< Nominal counts per g of each axis, > 0.
  Vec3<Scalar> zero_g = Vec3<Scalar>::Zero();  ///< Nominal counts at zero specific force.
  Scalar scale_tolerance = Scalar(0.15);       ///< Relative scale-factor tolerance, in (0, 1).
  Scalar cross_axis_bound =
      Scalar(0.05);  ///< Bound on cross-axis terms of K relative to scale, > 0.
  /// Bound on each component of the bias f0, g, > 0, and sqrt(3) bias_bound < gravity (so
  /// the search box excludes the trap K = 0, |f0| = g of eq. (7)).
  Scalar bias_bound = Scalar(0.1);
  Scalar gravity = Scalar(1);  ///< Local gravity, in standard g, > 0.
};

template <typename Scalar>
class CalibrationProblem {
 public:
  /// Takes mean counts of static poses and the nominal sensor. Errors, checked in this order:
  /// kTooFewPoses (< kMinPoses), kCapacityExceeded (> kMaxPoses), kNonFiniteInput (NaN or
  /// infinity anywhere), kZeroNorm (scale or gravity <= 0, or a pose at zero specific force),
  /// kInvalidArgument (tolerance or bounds out of range), kDegeneratePoses (the poses do not
  /// observe all nine parameters). On error the problem is left empty.
  Status set(Span<Vec3<Scalar>> poses, const NominalSensor<Scalar>& nominal);
  /// set() in bounded steps, for a poll loop: begin_set() makes every check but the last
  /// (returning its error, or kBusy), then each step_set() adds kInformationPosesPerStep
  /// poses to the observability check's information, then runs one JacobiEigenvalues step
  /// (nine rotations) of its eigenvalues (at most kSetSteps calls), returning kBusy until it
  /// ends with what set() returns. The problem stays empty until then; begin_set() or set()
  /// again restarts.
  Status begin_set(Span<Vec3<Scalar>> poses, const NominalSensor<Scalar>& nominal);
  Status step_set();
  /// Most step_set() calls a begin_set() needs.
  static constexpr int kSetSteps =
      static_cast<int>((kMaxPoses + kInformationPosesPerStep - 1) / kInformationPosesPerStep) +
      JacobiEigenvalues<Scalar, 9>::kMaxSteps;

  /// Number of poses held; 0 before a successful set().
  std::size_t pose_count() const { return count_; }
  /// Pose i in nominal g, i < pose_count().
  const Vec3<Scalar>& normalised_pose(std::size_t i) const { return poses_[i]; }
  /// All poses in nominal g.
  Span<Vec3<Scalar>> normalised_poses() const { return {poses_.data(), count_}; }
  /// Local gravity, g.
  Scalar gravity() const { return nominal_.gravity; }
  /// f_max = sqrt(3) bias_bound: the largest |f0| (normalised, g) in the search box.
  Scalar bias_norm_bound() const { return std::sqrt(Scalar(3)) * nominal_.bias_bound; }
  /// The nominal sensor given to set().
  const NominalSensor<Scalar>& nominal() const { return nominal_; }

  /// Cost of eq. (7), sum_j (g^2 - |f_j|^2)^2, in g^4.
  Scalar cost(const NormalisedModel<Scalar>& m) const;
  /// Cost of eq. (7) at parameters theta of layout p.
  Scalar cost(Parameterization p, const Scalar* theta) const { return cost(unpack(p, theta)); }
  /// Cost at theta and its analytic gradient, written to gradient[0 .. dimension(p)).
  Scalar cost_gradient(Parameterization p, const Scalar* theta, Scalar* gradient) const;

  /// Search box of layout p from the nominal sensor: lower and upper, dimension(p) each.
  void search_box(Parameterization p, Scalar* lower, Scalar* upper) const;

  /// The calibration in physical units (counts in, g out) of a normalised model.
  InverseModel<Scalar> to_physical(const NormalisedModel<Scalar>& m) const;
  /// A physical calibration in normalised coordinates.
  NormalisedModel<Scalar> to_normalised(const InverseModel<Scalar>& m) const;

 private:
  std::array<Vec3<Scalar>, kMaxPoses> poses_{};
  std::size_t count_ = 0;
  NominalSensor<Scalar> nominal_{};
  // A begin_set() under way: its poses are in poses_, its checks but the last made.
  bool setting_ = false;
  std::size_t setting_count_ = 0;
  std::size_t summed_ = 0;  // poses in observability_'s matrix, the information being summed
  NominalSensor<Scalar> setting_nominal_{};
  JacobiEigenvalues<Scalar, 9> observability_{};
};

}  // namespace psocal
