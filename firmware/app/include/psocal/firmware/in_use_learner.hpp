// The in-use candidate: a calibration solved from chance static poses while the unit is idle,
// judged on poses it was not fitted to against the active calibration before it may replace
// it. The Application decides when poses reach it and what a winner does (commit or wait).
#pragma once

#include "psocal/firmware/calibration_record.hpp"
#include "psocal/model.hpp"

#include <cstdint>

namespace psocal::firmware {

/// What one held-out pose left the candidate's judgement at.
enum class CandidateVerdict : std::uint8_t {
  kJudging,    ///< Fewer held-out poses scored than the judgement needs.
  kBetter,     ///< Its held-out RMS is below the improvement ratio times the active's.
  kNotBetter,  ///< Judged, and not better than the active calibration.
};

/// | |f| | - gravity of `model` applied to the mean counts `counts`, g.
template <typename Scalar>
Scalar gravity_error_g(const InverseModel<Scalar>& model, const Vec3<Scalar>& counts,
                       Scalar gravity) {
  return apply(model, counts).norm() - gravity;
}

template <typename Scalar>
class InUseLearner {
 public:
  /// True while the solver runs for a candidate (begin_solving() without end_solving()).
  bool solving() const { return solving_; }
  /// The solver was started for a candidate.
  void begin_solving() { solving_ = true; }
  /// The solver's run ended: true when it was a candidate's (solving() is false after).
  bool end_solving();
  /// Forgets the candidate and any candidate solve (a calibration run takes the solver).
  void reset();
  /// True when a candidate is held (being judged, or judged better and awaiting a commit).
  bool has_candidate() const { return has_candidate_; }
  /// The candidate's record (valid when has_candidate()).
  const CalibrationRecord& candidate() const { return candidate_; }
  /// Holds `record`, whose inverse model is `model`, as the candidate; nothing scored yet.
  void adopt(const CalibrationRecord& record, const InverseModel<Scalar>& model);
  /// Forgets the candidate (committed, or not better).
  void discard() { has_candidate_ = false; }
  /// Scores one held-out pose with mean counts `counts`: the squared gravity errors of `active`
  /// and of the candidate add up. kJudging until `holdout` (>= 1) poses are scored, then, for
  /// this and every later pose, kBetter when the candidate's held-out RMS is below `improvement`
  /// times the active's, else kNotBetter. Needs has_candidate().
  CandidateVerdict judge(const InverseModel<Scalar>& active, const Vec3<Scalar>& counts,
                         Scalar gravity, std::uint32_t holdout, Scalar improvement);

 private:
  CalibrationRecord candidate_{};
  InverseModel<Scalar> model_{};
  std::uint32_t holdout_seen_ = 0;
  Scalar holdout_active_sq_ = Scalar(0);
  Scalar holdout_candidate_sq_ = Scalar(0);
  bool solving_ = false;
  bool has_candidate_ = false;
};

}  // namespace psocal::firmware
