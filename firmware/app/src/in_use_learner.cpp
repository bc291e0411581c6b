#include "psocal/firmware/in_use_learner.hpp"

namespace psocal::firmware {

template <typename Scalar>
bool InUseLearner<Scalar>::end_solving() {
  const bool candidate = solving_;
  solving_ = false;
  return candidate;
}

template <typename Scalar>
void InUseLearner<Scalar>::reset() {
  solving_ = false;
  has_candidate_ = false;
}

template <typename Scalar>
void InUseLearner<Scalar>::adopt(const CalibrationRecord& record,
                                 const InverseModel<Scalar>& model) {
  candidate_ = record;
  model_ = model;
  has_candidate_ = true;
  holdout_seen_ = 0;
  holdout_active_sq_ = Scalar(0);
  holdout_candidate_sq_ = Scalar(0);
}

template <typename Scalar>
CandidateVerdict InUseLearner<Scalar>::judge(const InverseModel<Scalar>& active,
                                             const Vec3<Scalar>& counts, Scalar gravity,
                                             std::uint32_t holdout, Scalar improvement) {
  // The candidate is judged on poses it was not fitted to.
  const Scalar ea = gravity_error_g(active, counts, gravity);
  const Scalar ec = gravity_error_g(model_, counts, gravity);
  holdout_active_sq_ += ea * ea;
  holdout_candidate_sq_ += ec * ec;
  if (++holdout_seen_ < holdout) return CandidateVerdict::kJudging;
  // Sums of squares over the same poses: the RMS ratio is compared squared.
  const Scalar ratio2 = improvement * improvement;
  return holdout_candidate_sq_ < ratio2 * holdout_active_sq_ ? CandidateVerdict::kBetter
                                                             : CandidateVerdict::kNotBetter;
}

template class InUseLearner<float>;
template class InUseLearner<double>;

}  // namespace psocal::firmware
