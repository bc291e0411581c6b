#include "psocal/calibrator.hpp"

#include "psocal/gauge.hpp"

#include <cmath>

namespace psocal {
namespace {

// The gauge acts on the normalised model exactly as on the physical one (scaling counts on the
// right commutes with rotating f on the left), so canonicalise it directly.
template <typename Scalar>
Status canonical_normalised(const NormalisedModel<Scalar>& in, NormalisedModel<Scalar>& out) {
  InverseModel<Scalar> m{in.K, in.f0};
  const Status status = canonicalise(m, m);
  if (status == Status::kOk) out = NormalisedModel<Scalar>{m.K, m.f0};
  return status;
}

}  // namespace

template <typename Scalar>
Status Calibrator<Scalar>::start(const CalibrationProblem<Scalar>& problem,
                                 const CalibratorConfig<Scalar>& config, std::uint32_t seed) {
  phase_ = CalibrationPhase::kIdle;
  result_ = CalibrationResult<Scalar>{};
  if (problem.pose_count() == 0) return Status::kBadState;
  problem_ = &problem;
  config_ = config;
  cost_.problem = &problem;
  cost_.p = config.search;
  Scalar lower[kMaxDimension];
  Scalar upper[kMaxDimension];
  problem.search_box(config.search, lower, upper);
  const Status status = swarm_.start(cost_, lower, upper, config.swarm, seed);
  if (status != Status::kOk) return status;
  phase_ = CalibrationPhase::kSwarm;
  return Status::kOk;
}

template <typename Scalar>
void Calibrator<Scalar>::fail(Status status) {
  result_.status = status;
  phase_ = CalibrationPhase::kFailed;
}

template <typename Scalar>
void Calibrator<Scalar>::finish(const NormalisedModel<Scalar>& model,
                                std::uint32_t polish_evaluations) {
  NormalisedModel<Scalar> canonical;
  Status status = canonical_normalised(model, canonical);
  if (status != Status::kOk) return fail(status);
  result_.normalised = canonical;
  result_.inverse = problem_->to_physical(canonical);
  status = to_forward(result_.inverse, result_.forward);
  if (status != Status::kOk) return fail(status);
  result_.forward.Ka.template triangularView<Eigen::StrictlyLower>().setZero();
  result_.cost = problem_->cost(canonical);
  // Poses of enormous counts can overflow the cost: never ok without a finite one.
  if (!std::isfinite(result_.cost)) return fail(Status::kDiverged);
  result_.evaluations = swarm_.evaluations() + polish_evaluations;
  result_.status = Status::kOk;
  phase_ = CalibrationPhase::kDone;
}

template <typename Scalar>
void Calibrator<Scalar>::finish_swarm() {
  result_.swarm_stop = swarm_.stop_reason();
  result_.swarm_iterations = swarm_.iterations();
  const NormalisedModel<Scalar> best = unpack(config_.search, swarm_.best_position());
  if (!config_.polish) return finish(best, 0);
  // The polish runs in the gauge-fixed nine, where the minimum is isolated.
  NormalisedModel<Scalar> canonical;
  Status status = canonical_normalised(best, canonical);
  if (status != Status::kOk) return fail(status);
  Scalar theta[kMaxDimension];
  pack(Parameterization::kGaugeFixed9, canonical, theta);
  status = polish_.start(*problem_, Parameterization::kGaugeFixed9, theta, config_.polish_config);
  if (status != Status::kOk) return fail(status);
  phase_ = CalibrationPhase::kPolish;
}

template <typename Scalar>
CalibrationPhase Calibrator<Scalar>::step() {
  if (phase_ == CalibrationPhase::kSwarm) {
    if (swarm_.step() != SwarmStop::kRunning) finish_swarm();
  } else if (phase_ == CalibrationPhase::kPolish) {
    if (!polish_.step()) {
      result_.polish_iterations = polish_.iterations();
      if (polish_.status() == Status::kDiverged) return fail(Status::kDiverged), phase_;
      // A polish that used its whole budget still holds the best point it found; only a
      // divergence loses the result.
      finish(unpack(Parameterization::kGaugeFixed9, polish_.position()), polish_.evaluations());
      if (phase_ == CalibrationPhase::kDone && polish_.status() != Status::kOk) {
        result_.status = polish_.status();
      }
    }
  }
  return phase_;
}

template <typename Scalar>
Status Calibrator<Scalar>::run() {
  while (phase_ == CalibrationPhase::kSwarm || phase_ == CalibrationPhase::kPolish) step();
  return result_.status;
}

template <typename Scalar>
void Calibrator<Scalar>::abort() {
  phase_ = CalibrationPhase::kIdle;
  result_ = CalibrationResult<Scalar>{};
}

template <typename Scalar>
std::uint8_t Calibrator<Scalar>::progress_percent() const {
  switch (phase_) {
    case CalibrationPhase::kIdle: return 0;
    case CalibrationPhase::kSwarm: {
      const std::uint32_t budget = config_.swarm.max_iterations;
      return static_cast<std::uint8_t>(90u * swarm_.iterations() / (budget ? budget : 1u));
    }
    case CalibrationPhase::kPolish: {
      const std::uint32_t budget = config_.polish_config.max_iterations;
      return static_cast<std::uint8_t>(90u + 9u * polish_.iterations() / (budget ? budget : 1u));
    }
    case CalibrationPhase::kDone:
    case CalibrationPhase::kFailed: return 100;
  }
  return 0;
}

template class Calibrator<float>;
template class Calibrator<double>;

}  // namespace psocal
