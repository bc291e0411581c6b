// The static poses collected for one calibration, with coverage of the 12-position schedule
// and the operator guidance "which pose next".
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/schedule.hpp"
#include "psocal/static_detector.hpp"

#include <array>
#include <cstdint>

namespace psocal {

/// The pose set's separation and sufficiency criteria: what a user tunes, apart from what the
/// sensor and the site fix.
template <typename Scalar>
struct PoseSetTuning {
  Scalar min_separation_deg = Scalar(8);  ///< Poses closer than this are one pose, in (0, 90).
  Scalar coverage_deg = Scalar(20);       ///< A schedule pose is covered within this, (0, 90).
  std::uint32_t min_poses = 12;           ///< Sufficient needs this many, kMinPoses..kMaxPoses.
  Scalar max_condition = Scalar(200);  ///< Sufficient needs the information this well conditioned.
};

/// The pose set's whole configuration: the tuning, the sensor's nominal scale and zero, gravity.
template <typename Scalar>
struct PoseSetConfig : PoseSetTuning<Scalar> {
  Vec3<Scalar> scale = Vec3<Scalar>::Ones();   ///< Nominal counts (per second) per g, > 0.
  Vec3<Scalar> zero_g = Vec3<Scalar>::Zero();  ///< Nominal counts at zero specific force.
  Scalar gravity = Scalar(1);                  ///< Local gravity, standard g, > 0.
};

/// What add() did.
enum class PoseAdded : std::uint8_t {
  kAdded,         ///< A new direction: appended.
  kReplaced,      ///< Near a held pose and better (smaller standard error): replaced it.
  kKeptExisting,  ///< Near a held pose and not better: dropped.
};

template <typename Scalar>
class SufficiencyCheck;

/// The checks PoseSet::configure() applies: kOk, or its refusal for `config`.
template <typename Scalar>
Status validate(const PoseSetConfig<Scalar>& config);

template <typename Scalar>
class PoseSet {
 public:
  /// Checks and takes the configuration and empties the set. kZeroNorm for a non-positive
  /// scale or gravity, kInvalidArgument for angles or counts out of range, kNonFiniteInput.
  Status configure(const PoseSetConfig<Scalar>& config);
  /// Empties the set, keeping the configuration.
  void clear();
  /// Drops pose i for every bit i set in `poses` (indices as in means()); the rest keep their
  /// order. Dropped schedule poses are uncovered again, so next_pose() asks for them.
  void remove(std::uint32_t poses);
  /// Offers a pose. kNonFiniteInput for NaN, kZeroNorm for a pose at zero specific force,
  /// kCapacityExceeded when a new direction finds the set full; on error nothing changes.
  Status add(const PoseObservation<Scalar>& pose, PoseAdded* what = nullptr);

  std::size_t size() const { return count_; }
  const PoseObservation<Scalar>& pose(std::size_t i) const { return poses_[i]; }
  /// Mean counts of every held pose, for CalibrationProblem::set.
  Span<Vec3<Scalar>> means() const { return {means_.data(), count_}; }
  /// Bit k set when schedule pose k is covered.
  std::uint16_t coverage() const { return coverage_; }
  /// Schedule poses covered, 0..12.
  std::uint32_t covered_count() const;
  /// The schedule pose (index into twelve_position_schedule) that most increases the
  /// determinant of the Fisher information; uncovered poses first. Computed once per change
  /// of the set, so asking often (every status frame) costs nothing.
  std::size_t next_pose() const;
  /// Advances next_pose()'s search by up to `units` of work, so a poll loop can spread it: a
  /// held pose added to the search's information (its first units), or a schedule pose
  /// scored. True once next_pose() is known (and then costs nothing).
  bool advance_next_pose(std::size_t units);
  /// True when next_pose() is known (costs nothing).
  bool next_pose_known() const { return next_valid_; }
  /// Enough poses, and well enough conditioned, to calibrate.
  bool sufficient() const;

 private:
  friend class SufficiencyCheck<Scalar>;
  Vec3<Scalar> direction(const Vec3<Scalar>& mean) const;
  void update_coverage();
  // next_pose()'s search, at most `units` more of its work; true when it ended.
  bool search_next(std::size_t units) const;

  PoseSetConfig<Scalar> config_{};
  std::array<PoseObservation<Scalar>, kMaxPoses> poses_{};
  std::array<Vec3<Scalar>, kMaxPoses> means_{};
  std::array<Vec3<Scalar>, kMaxPoses> directions_{};
  std::size_t count_ = 0;
  std::uint16_t coverage_ = 0;
  // Cache of next_pose(): a pure function of the held poses.
  mutable bool next_valid_ = false;
  mutable std::size_t next_ = 0;
  // The search under way: the held poses in its information so far (with the ridge), the
  // schedule pose it looks at next and the best so far.
  mutable bool search_begun_ = false;
  mutable std::size_t search_summed_ = 0;
  mutable Information<Scalar> search_ridge_ = Information<Scalar>::Zero();
  mutable std::size_t search_k_ = 0;
  mutable std::size_t search_best_ = 0;
  mutable Scalar search_best_log_det_ = Scalar(0);
};

/// PoseSet::sufficient() in bounded steps, for a poll loop: start() judges the set as it is
/// then, each step() adds kInformationPosesPerStep of its poses to the schedule information
/// and then runs one JacobiEigenvalues step (nine rotations) of its eigenvalues (at most
/// kSteps calls), and sufficient() is the verdict once step() returns false. The steps read
/// the set's poses: a change of the set needs start() again.
template <typename Scalar>
class SufficiencyCheck {
 public:
  static constexpr int kSteps =
      static_cast<int>((kMaxPoses + kInformationPosesPerStep - 1) / kInformationPosesPerStep) +
      JacobiEigenvalues<Scalar, 9>::kMaxSteps;
  void start(const PoseSet<Scalar>& set);
  /// True while work remains.
  bool step();
  /// The verdict (false before start()'s check has ended).
  bool sufficient() const { return sufficient_; }

 private:
  JacobiEigenvalues<Scalar, 9> jacobi_{};  // its matrix() is the information being summed
  Span<Vec3<Scalar>> directions_{};        // the set's, while the information is summed
  std::size_t summed_ = 0;                 // poses of directions_ in the information
  Scalar gravity_ = Scalar(1);
  Scalar max_condition_ = Scalar(0);
  bool running_ = false;
  bool sufficient_ = false;
};

}  // namespace psocal
