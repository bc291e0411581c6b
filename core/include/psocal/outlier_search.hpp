// The exact search for one or two outlying poses over the algebraic fit (closed_form.hpp).
//
// The algebraic fit is linear least squares, so leaving poses out needs no refit: with the
// fit of all poses (A^T A = R^T R, residuals e = 1 - A x) and the hat matrix H = A (A^T A)^-1
// A^T, whose entries are H_ij = z_i . z_j for z_j = R^-T a_j, leaving out the set S gives
//     RSS_S = RSS - e_S^T (I - H_SS)^-1 e_S,   x_S = x - R^-1 sum_{k in S} z_k w_k,
// w = (I - H_SS)^-1 e_S, exactly. The search scores every S of at most kMaxRejectedPoses poses
// (keeping at least kMinPoses + 1) by RSS_S + |S| penalty, the truncated-quadratic robust
// cost min(e^2, penalty) summed over the poses, and keeps the best: its global minimum over
// those sets. A set whose removal leaves the nine unknowns unobserved (1 - h near 0) is not
// identifiable and is skipped.
//
// Ambiguity: a second pass over the same sets marks every rival S' whose cost is within the
// noise of the best, cost_S' - cost_S* <= margin, margin = kAmbiguitySigmas^2 s^2 with s^2 =
// RSS_S* / (n - |S*| - 9) the residual variance of the kept poses, clamped to [penalty / 100,
// penalty / 2]; ambiguous() is the union of S' xor S* over those rivals: the poses whose
// verdict the poses cannot decide. docs/calibration.md derives it and measures it.
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/closed_form.hpp"

#include <array>
#include <cstdint>

namespace psocal {

/// Most poses the exact outlier search leaves out at once.
constexpr std::size_t kMaxRejectedPoses = 2;
/// Poses whose leverage the search computes per step(): bounds the step on the MCU.
constexpr std::size_t kOutlierLeveragePosesPerStep = 8;
/// A rival set within this many residual sigmas (square root of its extra cost) of the best
/// set is ambiguous with it: a wrong best set that close is a 2-sigma event of the noise.
constexpr double kAmbiguitySigmas = 4.0;

template <typename Scalar>
class OutlierSearch {
 public:
  /// Starts a search over `poses` (normalised) given their fit `fit` (every weight 1) and its
  /// solution x; both must outlive the search. `penalty` > 0: the cost of leaving one pose out,
  /// in the algebraic residual's units squared. kInvalidArgument for a bad penalty, a pose count
  /// other than fit.rows() or above kMaxPoses.
  Status start(Span<Vec3<Scalar>> poses, const AlgebraicFit<Scalar>& fit,
               const AlgebraicVector<Scalar>& x, Scalar penalty);
  /// One bounded unit of work (a few poses' leverages, or one row of the pairs, in each of
  /// the two passes); false once the search is over.
  bool step();
  /// Bit j set when pose j is in the best set (0: no pose is worth leaving out).
  std::uint32_t rejected() const { return best_set_; }
  /// The truncated-quadratic cost of the best set: RSS_S + |S| penalty.
  Scalar cost() const { return best_cost_; }
  /// Bit j set when a rival set within margin() of the best differs from it at pose j (0: the
  /// best set is decided by the poses); valid once step() returned false.
  std::uint32_t ambiguous() const { return ambiguous_; }
  /// The extra cost within which a rival set is ambiguous with the best (header comment).
  Scalar margin() const { return margin_; }
  /// The algebraic solution without the best set (valid once step() returned false).
  const AlgebraicVector<Scalar>& solution() const { return solution_; }

 private:
  enum class Stage : std::uint8_t { kLeverage, kPairs, kRivalSingles, kRivalPairs, kSolve, kDone };
  void leverage_step();
  void pairs_step();
  void start_rivals();
  void rival_singles_step();
  void solve();
  // Scores a set: the best so far in the first pass, a rival of the best in the second.
  void consider(std::uint32_t set, Scalar reduction, std::size_t size);
  bool may_leave_one() const { return poses_.size >= kMinPoses + 2; }
  bool may_leave_two() const { return poses_.size >= kMinPoses + 3; }

  Span<Vec3<Scalar>> poses_{};
  const AlgebraicFit<Scalar>* fit_ = nullptr;
  AlgebraicVector<Scalar> x_ = AlgebraicVector<Scalar>::Zero();
  Scalar penalty_ = Scalar(0);
  std::array<AlgebraicVector<Scalar>, kMaxPoses> z_{};  // R^-T a_j
  std::array<Scalar, kMaxPoses> e_{};                   // 1 - a_j^T x
  std::array<Scalar, kMaxPoses> free_{};                // 1 - h_jj = 1 - |z_j|^2
  std::size_t next_ = 0;
  Stage stage_ = Stage::kDone;
  std::uint32_t best_set_ = 0;
  Scalar best_cost_ = Scalar(0);
  bool rivals_ = false;  // second pass: consider() marks rivals instead of keeping the best
  Scalar margin_ = Scalar(0);
  std::uint32_t ambiguous_ = 0;
  AlgebraicVector<Scalar> solution_ = AlgebraicVector<Scalar>::Zero();
};

}  // namespace psocal
