#include "psocal/pose_set.hpp"

#include "psocal/fisher.hpp"

#include "psocal/small_linalg.hpp"

#include <algorithm>
#include <limits>

namespace psocal {
namespace {

template <typename Scalar>
Scalar cos_deg(Scalar degrees) {
  return std::cos(degrees * Scalar(0.017453292519943295));
}

}  // namespace

template <typename Scalar>
Status validate(const PoseSetConfig<Scalar>& c) {
  if (!all_finite(c.scale) || !all_finite(c.zero_g) || !std::isfinite(c.gravity) ||
      !std::isfinite(c.min_separation_deg) || !std::isfinite(c.coverage_deg) ||
      !std::isfinite(c.max_condition)) {
    return Status::kNonFiniteInput;
  }
  if (!(c.scale.minCoeff() > Scalar(0)) || !(c.gravity > Scalar(0))) return Status::kZeroNorm;
  if (!(c.min_separation_deg > Scalar(0) && c.min_separation_deg < Scalar(90)) ||
      !(c.coverage_deg > Scalar(0) && c.coverage_deg < Scalar(90)) || c.min_poses < kMinPoses ||
      c.min_poses > kMaxPoses || !(c.max_condition >= Scalar(1))) {
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

template <typename Scalar>
Status PoseSet<Scalar>::configure(const PoseSetConfig<Scalar>& c) {
  const Status status = validate(c);
  if (status != Status::kOk) return status;
  config_ = c;
  clear();
  return Status::kOk;
}

template <typename Scalar>
void PoseSet<Scalar>::clear() {
  count_ = 0;
  coverage_ = 0;
  next_valid_ = false;
  search_begun_ = false;
}

template <typename Scalar>
void PoseSet<Scalar>::remove(std::uint32_t poses) {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < count_; ++i) {
    if (i < 32 && ((poses >> i) & 1u)) continue;
    poses_[kept] = poses_[i];
    means_[kept] = means_[i];
    directions_[kept] = directions_[i];
    ++kept;
  }
  count_ = kept;
  update_coverage();
}

template <typename Scalar>
Vec3<Scalar> PoseSet<Scalar>::direction(const Vec3<Scalar>& mean) const {
  return (mean - config_.zero_g).cwiseQuotient(config_.scale);
}

template <typename Scalar>
Status PoseSet<Scalar>::add(const PoseObservation<Scalar>& pose, PoseAdded* what) {
  if (!all_finite(pose.mean) || !all_finite(pose.standard_error)) return Status::kNonFiniteInput;
  const Vec3<Scalar> n = direction(pose.mean);
  const Scalar norm = n.norm();
  if (!(norm > Scalar(1e-6) * config_.gravity)) return Status::kZeroNorm;
  const Vec3<Scalar> u = n / norm;
  const Scalar near = cos_deg(config_.min_separation_deg);
  for (std::size_t i = 0; i < count_; ++i) {
    if (directions_[i].dot(u) > near) {
      // One direction, two measurements: keep the more precise, judged in g.
      const Scalar held = poses_[i].standard_error.cwiseQuotient(config_.scale).norm();
      const Scalar offered = pose.standard_error.cwiseQuotient(config_.scale).norm();
      const bool better =
          offered < held || (offered == held && pose.duration_s > poses_[i].duration_s);
      if (better) {
        poses_[i] = pose;
        means_[i] = pose.mean;
        directions_[i] = u;
        update_coverage();
      }
      if (what) *what = better ? PoseAdded::kReplaced : PoseAdded::kKeptExisting;
      return Status::kOk;
    }
  }
  if (count_ == kMaxPoses) return Status::kCapacityExceeded;
  poses_[count_] = pose;
  means_[count_] = pose.mean;
  directions_[count_] = u;
  ++count_;
  update_coverage();
  if (what) *what = PoseAdded::kAdded;
  return Status::kOk;
}

template <typename Scalar>
void PoseSet<Scalar>::update_coverage() {
  next_valid_ = false;  // every change of the set passes through here
  search_begun_ = false;
  const auto schedule = twelve_position_schedule<Scalar>();
  const Scalar within = cos_deg(config_.coverage_deg);
  coverage_ = 0;
  for (std::size_t k = 0; k < kSchedulePoses; ++k) {
    for (std::size_t i = 0; i < count_; ++i) {
      if (directions_[i].dot(schedule[k]) > within) {
        coverage_ = static_cast<std::uint16_t>(coverage_ | (1u << k));
        break;
      }
    }
  }
}

template <typename Scalar>
std::uint32_t PoseSet<Scalar>::covered_count() const {
  std::uint32_t n = 0;
  for (std::size_t k = 0; k < kSchedulePoses; ++k) n += (coverage_ >> k) & 1u;
  return n;
}

template <typename Scalar>
std::size_t PoseSet<Scalar>::next_pose() const {
  search_next(std::numeric_limits<std::size_t>::max());
  return next_;
}

template <typename Scalar>
bool PoseSet<Scalar>::advance_next_pose(std::size_t units) {
  return search_next(units);
}

template <typename Scalar>
bool PoseSet<Scalar>::search_next(std::size_t units) const {
  if (next_valid_) return true;
  if (!search_begun_) {
    search_begun_ = true;
    search_k_ = 0;
    search_summed_ = 0;
    search_best_ = 0;
    search_best_log_det_ = -std::numeric_limits<Scalar>::infinity();
    // A small ridge keeps the determinant informative while the set is still rank-deficient
    // (regularised D-optimal design).
    search_ridge_ = Scalar(1e-3) * Information<Scalar>::Identity();
  }
  const NormalisedModel<Scalar> nominal;
  Vec<Scalar, 9> row;
  std::size_t n = 0;  // units of work done: held poses summed, schedule poses scored
  for (; search_summed_ < count_ && n < units; ++search_summed_, ++n) {
    residual_row(ResidualKind::kNorm, Parameterization::kGaugeFixed9, nominal,
                 Vec3<Scalar>(config_.gravity * directions_[search_summed_]), config_.gravity,
                 row.data());
    search_ridge_.noalias() += row * row.transpose();
  }
  if (search_summed_ < count_) return false;
  const auto schedule = twelve_position_schedule<Scalar>();
  const bool all_covered = covered_count() == kSchedulePoses;
  for (; search_k_ < kSchedulePoses && n < units; ++search_k_) {
    const std::size_t k = search_k_;
    if (!all_covered && ((coverage_ >> k) & 1u)) continue;
    ++n;
    residual_row(ResidualKind::kNorm, Parameterization::kGaugeFixed9, nominal,
                 Vec3<Scalar>(config_.gravity * schedule[k]), config_.gravity, row.data());
    Information<Scalar> factor = search_ridge_ + row * row.transpose();
    if (!cholesky<Scalar, 9>(factor)) continue;  // cannot happen: the ridge keeps it definite
    const Scalar log_det = cholesky_log_det<Scalar, 9>(factor);
    if (log_det > search_best_log_det_) {
      search_best_log_det_ = log_det;
      search_best_ = k;
    }
  }
  if (search_k_ < kSchedulePoses) return false;
  next_ = search_best_;
  next_valid_ = true;
  search_begun_ = false;
  return true;
}

template <typename Scalar>
bool PoseSet<Scalar>::sufficient() const {
  SufficiencyCheck<Scalar> check;
  check.start(*this);
  while (check.step()) {
  }
  return check.sufficient();
}

template <typename Scalar>
void SufficiencyCheck<Scalar>::start(const PoseSet<Scalar>& set) {
  sufficient_ = false;
  running_ = set.count_ >= set.config_.min_poses;
  if (!running_) return;
  max_condition_ = set.config_.max_condition;
  // schedule_information() of the set, summed a few poses a step into the Jacobi's matrix.
  directions_ = Span<Vec3<Scalar>>{set.directions_.data(), set.count_};
  gravity_ = set.config_.gravity;
  summed_ = 0;
  jacobi_.matrix().setZero();
}

template <typename Scalar>
bool SufficiencyCheck<Scalar>::step() {
  if (!running_) return false;
  if (summed_ < directions_.size) {
    const std::size_t n = std::min(kInformationPosesPerStep, directions_.size - summed_);
    add_schedule_information(jacobi_.matrix(), Span<Vec3<Scalar>>{directions_.data + summed_, n},
                             gravity_);
    summed_ += n;
    if (summed_ == directions_.size) jacobi_.start();
    return true;
  }
  if (jacobi_.step()) return true;
  running_ = false;
  FisherReport<Scalar> report;
  summarise(report, jacobi_.eigenvalues());
  sufficient_ = report.condition <= max_condition_;
  return false;
}

template Status validate(const PoseSetConfig<float>&);
template Status validate(const PoseSetConfig<double>&);
template class PoseSet<float>;
template class PoseSet<double>;
template class SufficiencyCheck<float>;
template class SufficiencyCheck<double>;

}  // namespace psocal
