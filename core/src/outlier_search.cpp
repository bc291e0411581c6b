#include "psocal/outlier_search.hpp"

#include <cmath>

namespace psocal {
namespace {

// 1 - h below this leaves the unknowns all but unobserved without the pose(s): not identifiable.
template <typename Scalar>
constexpr Scalar kLeverageFloor = Scalar(1e-3);

}  // namespace

template <typename Scalar>
Status OutlierSearch<Scalar>::start(Span<Vec3<Scalar>> poses, const AlgebraicFit<Scalar>& fit,
                                    const AlgebraicVector<Scalar>& x, Scalar penalty) {
  stage_ = Stage::kDone;
  if (!(penalty > Scalar(0)) || !std::isfinite(penalty) || poses.size > kMaxPoses ||
      poses.size != fit.rows()) {
    return Status::kInvalidArgument;
  }
  poses_ = poses;
  fit_ = &fit;
  x_ = x;
  penalty_ = penalty;
  next_ = 0;
  best_set_ = 0;
  best_cost_ = fit.minimum();  // leaving nothing out
  rivals_ = false;
  margin_ = Scalar(0);
  ambiguous_ = 0;
  solution_ = x;
  stage_ = Stage::kLeverage;
  return Status::kOk;
}

template <typename Scalar>
void OutlierSearch<Scalar>::consider(std::uint32_t set, Scalar reduction, std::size_t size) {
  Scalar rss = fit_->minimum() - reduction;
  if (rss < Scalar(0)) rss = Scalar(0);  // rounding of a near-exact fit
  const Scalar cost = rss + static_cast<Scalar>(size) * penalty_;
  if (rivals_) {
    if (set != best_set_ && cost <= best_cost_ + margin_) ambiguous_ |= set ^ best_set_;
  } else if (cost < best_cost_) {
    best_cost_ = cost;
    best_set_ = set;
  }
}

template <typename Scalar>
void OutlierSearch<Scalar>::leverage_step() {
  const auto& r = fit_->factor();
  for (std::size_t i = 0; i < kOutlierLeveragePosesPerStep && next_ < poses_.size; ++i, ++next_) {
    const AlgebraicVector<Scalar> a = algebraic_row(poses_[next_]);
    AlgebraicVector<Scalar>& z = z_[next_];
    for (int k = 0; k < kAlgebraicUnknowns; ++k) {  // R^T z = a, R^T lower triangular
      Scalar v = a(k);
      for (int m = 0; m < k; ++m) v -= r(m, k) * z(m);
      z(k) = v / r(k, k);
    }
    e_[next_] = Scalar(1) - a.dot(x_);
    free_[next_] = Scalar(1) - z.squaredNorm();
    if (may_leave_one() && free_[next_] > kLeverageFloor<Scalar>) {
      consider(1u << next_, e_[next_] * e_[next_] / free_[next_], 1);
    }
  }
  if (next_ < poses_.size) return;
  next_ = 0;
  if (may_leave_two()) {
    stage_ = Stage::kPairs;
  } else {
    start_rivals();
  }
}

template <typename Scalar>
void OutlierSearch<Scalar>::start_rivals() {
  // The residual variance of the poses the best set keeps (at least kMinPoses + 1 of them).
  const std::size_t left = static_cast<std::size_t>(__builtin_popcount(best_set_));
  const Scalar rss = best_cost_ - static_cast<Scalar>(left) * penalty_;
  const Scalar dof =
      static_cast<Scalar>(poses_.size - left - static_cast<std::size_t>(kAlgebraicUnknowns));
  const Scalar sigmas = static_cast<Scalar>(kAmbiguitySigmas);
  Scalar margin = sigmas * sigmas * (rss > Scalar(0) ? rss : Scalar(0)) / dof;
  if (margin < penalty_ / Scalar(100)) margin = penalty_ / Scalar(100);
  if (margin > penalty_ / Scalar(2)) margin = penalty_ / Scalar(2);
  margin_ = margin;
  rivals_ = true;
  consider(0, Scalar(0), 0);  // leaving nothing out
  next_ = 0;
  stage_ = may_leave_one() ? Stage::kRivalSingles : Stage::kSolve;
}

template <typename Scalar>
void OutlierSearch<Scalar>::rival_singles_step() {
  for (std::size_t j = 0; j < poses_.size; ++j) {
    if (free_[j] > kLeverageFloor<Scalar>) consider(1u << j, e_[j] * e_[j] / free_[j], 1);
  }
  next_ = 0;
  stage_ = may_leave_two() ? Stage::kRivalPairs : Stage::kSolve;
}

template <typename Scalar>
void OutlierSearch<Scalar>::pairs_step() {
  // One row i of the pairs (i, j > i): e_S^T (I - H_SS)^-1 e_S by the 2x2 inverse.
  const std::size_t i = next_;
  const Scalar free_i = free_[i];
  for (std::size_t j = i + 1; j < poses_.size; ++j) {
    const Scalar free_j = free_[j];
    const Scalar h = z_[i].dot(z_[j]);
    const Scalar det = free_i * free_j - h * h;
    if (!(det > kLeverageFloor<Scalar>)) continue;
    const Scalar reduction =
        (free_j * e_[i] * e_[i] + Scalar(2) * h * e_[i] * e_[j] + free_i * e_[j] * e_[j]) / det;
    consider((1u << i) | (1u << j), reduction, 2);
  }
  if (++next_ + 1 < poses_.size) return;
  if (rivals_) {
    stage_ = Stage::kSolve;
  } else {
    start_rivals();
  }
}

template <typename Scalar>
void OutlierSearch<Scalar>::solve() {
  stage_ = Stage::kDone;
  if (best_set_ == 0) return;
  // w = (I - H_SS)^-1 e_S; x_S = x - R^-1 sum_k z_k w_k.
  std::size_t index[kMaxRejectedPoses] = {};
  std::size_t size = 0;
  for (std::size_t j = 0; j < poses_.size && size < kMaxRejectedPoses; ++j) {
    if (best_set_ & (1u << j)) index[size++] = j;
  }
  AlgebraicVector<Scalar> v;
  if (size == 1) {
    const std::size_t k = index[0];
    v = z_[k] * (e_[k] / free_[k]);
  } else {
    const std::size_t a = index[0], b = index[1];
    const Scalar free_a = free_[a];
    const Scalar free_b = free_[b];
    const Scalar h = z_[a].dot(z_[b]);
    const Scalar det = free_a * free_b - h * h;
    const Scalar wa = (free_b * e_[a] + h * e_[b]) / det;
    const Scalar wb = (h * e_[a] + free_a * e_[b]) / det;
    v = z_[a] * wa + z_[b] * wb;
  }
  const auto& r = fit_->factor();
  AlgebraicVector<Scalar> u;
  for (int k = kAlgebraicUnknowns - 1; k >= 0; --k) {  // R u = v
    Scalar s = v(k);
    for (int m = k + 1; m < kAlgebraicUnknowns; ++m) s -= r(k, m) * u(m);
    u(k) = s / r(k, k);
  }
  solution_ = x_ - u;
}

template <typename Scalar>
bool OutlierSearch<Scalar>::step() {
  switch (stage_) {
    case Stage::kLeverage: leverage_step(); break;
    case Stage::kPairs:
    case Stage::kRivalPairs: pairs_step(); break;
    case Stage::kRivalSingles: rival_singles_step(); break;
    case Stage::kSolve: solve(); break;
    case Stage::kDone: break;
  }
  return stage_ != Stage::kDone;
}

template class OutlierSearch<float>;
template class OutlierSearch<double>;

}  // namespace psocal
