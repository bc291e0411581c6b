#include "psocal/calibrator.hpp"

#include "psocal/gauge.hpp"

#include <cmath>
#include <new>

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
Scalar Calibrator<Scalar>::RobustCost::evaluate(const Scalar* x) const {
  const NormalisedModel<Scalar> m = unpack(p, x);
  const Scalar c2 = scale * scale;
  Scalar sum = Scalar(0);
  for (std::size_t j = 0; j < problem->pose_count(); ++j) {
    const Scalar r =
        residual(ResidualKind::kNorm, m, problem->normalised_pose(j), problem->gravity());
    const Scalar u = Scalar(1) - r * r / c2;
    sum += u > Scalar(0) ? Scalar(1) - u * u * u : Scalar(1);  // rho / (c^2 / 6)
  }
  return sum;
}

template <typename Scalar>
Status Calibrator<Scalar>::start(const CalibrationProblem<Scalar>& problem,
                                 const CalibratorConfig<Scalar>& config, std::uint32_t seed) {
  phase_ = CalibrationPhase::kIdle;
  result_ = CalibrationResult<Scalar>{};
  if (problem.pose_count() == 0) return Status::kBadState;
  Status status = validate(config.swarm);
  if (status != Status::kOk) return status;
  if (config.polish && (config.polish_config.max_iterations == 0 ||
                        !(config.polish_config.step_tolerance > Scalar(0)) ||
                        !(config.polish_config.initial_damping > Scalar(0)))) {
    return Status::kInvalidArgument;
  }
  if (!(config.certify_sigma > Scalar(0)) || !(config.robust_scale > Scalar(0))) {
    return Status::kInvalidArgument;
  }
  problem_ = &problem;
  config_ = config;
  seed_ = seed;
  cost_.problem = &problem;
  cost_.p = config.space;
  robust_cost_.problem = &problem;
  robust_cost_.p = config.space;
  robust_cost_.scale = config.robust_scale;
  active_ = &problem;
  stage_ = Stage::kLeastSquares;
  fit_.reset();
  folded_ = 0;
  certifying_ = false;
  keep_pending_ = false;
  kept_setting_ = false;
  polish_evaluations_ = 0;
  reported_ = 0;
  phase_ = CalibrationPhase::kClosedForm;
  return Status::kOk;
}

template <typename Scalar>
void Calibrator<Scalar>::fail(Status status) {
  result_.status = status;
  phase_ = CalibrationPhase::kFailed;
}

template <typename Scalar>
void Calibrator<Scalar>::fall_back(Status status) {
  if (config_.search == Search::kClosedForm && config_.fallback && !result_.used_swarm) {
    return start_swarm(result_.closed_form == Status::kOk ? &closed_model_ : nullptr);
  }
  fail(status);
}

template <typename Scalar>
void Calibrator<Scalar>::fold_poses() {
  const std::size_t count = active_->pose_count();
  for (std::size_t i = 0; i < kClosedFormPosesPerStep && folded_ < count; ++i, ++folded_) {
    fit_.add(active_->normalised_pose(folded_));
  }
  if (folded_ < count) return;
  Status status = fit_.solve(algebraic_);
  if (status == Status::kOk) {
    status = calibration_from_algebraic(algebraic_, active_->gravity(), closed_model_);
  }
  result_.closed_form = status;
  if (stage_ == Stage::kRobustRefit) {
    if (status != Status::kOk) return fail(status);
    return start_polish(closed_model_);
  }
  // The paper's method ignores the closed form's model; the certificate still uses its fit.
  if (config_.search == Search::kSwarm) return start_swarm(nullptr);
  if (status != Status::kOk) return fall_back(status);
  if (!config_.polish) return finish(closed_model_);
  start_polish(closed_model_);
}

template <typename Scalar>
SwarmOptimizer<Scalar, kMaxDimension, kSwarmSize>& Calibrator<Scalar>::swarm_work() {
  if (outliers_live_) {
    new (&search_.swarm) SwarmOptimizer<Scalar, kMaxDimension, kSwarmSize>();
    outliers_live_ = false;
  }
  return search_.swarm;
}

template <typename Scalar>
OutlierSearch<Scalar>& Calibrator<Scalar>::new_outlier_search() {
  new (&search_.outliers) OutlierSearch<Scalar>();
  outliers_live_ = true;
  return search_.outliers;
}

template <typename Scalar>
void Calibrator<Scalar>::start_swarm(const NormalisedModel<Scalar>* seed_model) {
  result_.used_swarm = true;
  Scalar lower[kMaxDimension];
  Scalar upper[kMaxDimension];
  Scalar initial[kMaxDimension];
  problem_->search_box(config_.space, lower, upper);
  if (seed_model != nullptr) pack(config_.space, *seed_model, initial);
  const Status status = swarm_work().start(cost_, lower, upper, config_.swarm, seed_,
                                           seed_model != nullptr ? initial : nullptr);
  if (status != Status::kOk) return fail(status);
  phase_ = CalibrationPhase::kSwarm;
}

template <typename Scalar>
void Calibrator<Scalar>::start_polish(const NormalisedModel<Scalar>& model) {
  // The polish runs in the gauge-fixed nine, where the minimum is isolated.
  NormalisedModel<Scalar> canonical;
  Status status = canonical_normalised(model, canonical);
  if (status != Status::kOk) return fall_back(status);
  Scalar theta[kMaxDimension];
  pack(Parameterization::kGaugeFixed9, canonical, theta);
  status = polish_.start(*active_, Parameterization::kGaugeFixed9, theta, config_.polish_config);
  if (status != Status::kOk) return fall_back(status);
  phase_ = CalibrationPhase::kPolish;
}

template <typename Scalar>
void Calibrator<Scalar>::finish(const NormalisedModel<Scalar>& model) {
  NormalisedModel<Scalar> canonical;
  Status status = canonical_normalised(model, canonical);
  if (status != Status::kOk) return fall_back(status);
  // A result outside the bias box ran away: towards the trap K = 0, |f0| = g, for one.
  if (!(canonical.f0.norm() <= active_->bias_norm_bound())) return fall_back(Status::kDiverged);
  result_.normalised = canonical;
  result_.inverse = active_->to_physical(canonical);
  status = to_forward(result_.inverse, result_.forward);
  if (status != Status::kOk) return fall_back(status);
  result_.forward.Ka.template triangularView<Eigen::StrictlyLower>().setZero();
  result_.cost = active_->cost(canonical);
  // Poses of enormous counts can overflow the cost: never ok without a finite one.
  if (!std::isfinite(result_.cost)) return fail(Status::kDiverged);
  result_.evaluations =
      (result_.used_swarm ? search_.swarm.evaluations() : 0u) + polish_evaluations_;
  result_.status = Status::kOk;
  phase_ = CalibrationPhase::kCertify;
}

template <typename Scalar>
void Calibrator<Scalar>::finish_swarm() {
  result_.swarm_stop = search_.swarm.stop_reason();
  result_.swarm_iterations += search_.swarm.iterations();
  if (stage_ == Stage::kRobustSearch) return finish_robust_search();
  const NormalisedModel<Scalar> best = unpack(config_.space, search_.swarm.best_position());
  if (!config_.polish) return finish(best);
  start_polish(best);
}

template <typename Scalar>
void Calibrator<Scalar>::finish_polish() {
  result_.polish_iterations += polish_.iterations();
  polish_evaluations_ += polish_.evaluations();
  if (polish_.status() == Status::kDiverged) return fall_back(Status::kDiverged);
  // A polish that used its whole budget still holds the best point it found; only a
  // divergence loses the result.
  finish(unpack(Parameterization::kGaugeFixed9, polish_.position()));
  if (phase_ == CalibrationPhase::kCertify && polish_.status() != Status::kOk) {
    result_.status = polish_.status();
  }
}

template <typename Scalar>
void Calibrator<Scalar>::certify_step() {
  // Three bounded parts (certificate.hpp); an uncomputable certificate is an uncertified one.
  if (!certifying_) {
    result_.certificate = Certificate<Scalar>{};
    certifying_ = result_.closed_form == Status::kOk &&
                  certificate_work_.start(active_->normalised_poses(), active_->gravity(),
                                          active_->bias_norm_bound(), fit_, algebraic_,
                                          result_.normalised, config_.certify_sigma) == Status::kOk;
    if (!certifying_) return judge_certificate();
  }
  if (certificate_work_.step()) return;
  certifying_ = false;
  result_.certificate = certificate_work_.certificate();
  judge_certificate();
}

template <typename Scalar>
void Calibrator<Scalar>::judge_certificate() {
  const Certificate<Scalar>& certificate = result_.certificate;
  // Judged again against the fit of the kept poses, an outlier the first fit hid shows.
  if (stage_ == Stage::kRobustRefit && result_.status == Status::kOk) {
    return reject_and_refit(result_.normalised);
  }
  if (config_.robust && stage_ == Stage::kLeastSquares) {
    // The swarm's seed: the least-squares result, or the exact search's best leave-out fit.
    stage_ = Stage::kRobustSearch;
    seed_model_ = result_.normalised;
    if (!config_.robust_exact || result_.closed_form != Status::kOk) return start_robust_search();
    // The norm residual r and the algebraic one e: r = -d e / (2 g), d = g^2 - |f0|^2.
    const Scalar g = active_->gravity();
    const Scalar d = g * g - result_.normalised.f0.squaredNorm();
    const Scalar c = Scalar(2) * g * config_.robust_scale / d;
    if (new_outlier_search().start(active_->normalised_poses(), fit_, algebraic_, c * c) !=
        Status::kOk) {
      return start_robust_search();
    }
    phase_ = CalibrationPhase::kRobustSeed;
    return;
  }
  if (config_.search == Search::kClosedForm && config_.fallback && !certificate.certified &&
      !result_.used_swarm) {
    // Seeded with the closed form; the polished result it failed to certify is forgotten.
    result_.status = Status::kBadState;
    return start_swarm(&closed_model_);
  }
  phase_ = CalibrationPhase::kDone;
}

template <typename Scalar>
void Calibrator<Scalar>::robust_seed_step() {
  if (keep_pending_) return refit_kept();
  if (search_.outliers.step()) return;
  result_.exact_rejected_poses = search_.outliers.rejected();
  result_.ambiguous_poses = search_.outliers.ambiguous();
  NormalisedModel<Scalar> model;
  if (search_.outliers.rejected() != 0 &&
      calibration_from_algebraic(search_.outliers.solution(), problem_->gravity(), model) ==
          Status::kOk) {
    seed_model_ = model;
  }
  start_robust_search();
}

template <typename Scalar>
void Calibrator<Scalar>::start_robust_search() {
  stage_ = Stage::kRobustSearch;
  result_.used_swarm = true;
  Scalar lower[kMaxDimension];
  Scalar upper[kMaxDimension];
  Scalar initial[kMaxDimension];
  problem_->search_box(config_.space, lower, upper);
  pack(config_.space, seed_model_, initial);
  const Status status =
      swarm_work().start(robust_cost_, lower, upper, config_.swarm, seed_, initial);
  if (status != Status::kOk) return fail(status);
  phase_ = CalibrationPhase::kSwarm;
}

template <typename Scalar>
void Calibrator<Scalar>::finish_robust_search() {
  // The swarm's best point says which poses are outliers; the least-squares fit of the rest
  // (closed form, polish, certificate) is the result.
  result_.robust = true;
  refits_ = 0;
  reject_and_refit(unpack(config_.space, search_.swarm.best_position()));
}

template <typename Scalar>
void Calibrator<Scalar>::reject_and_refit(const NormalisedModel<Scalar>& best) {
  std::size_t count = 0;
  std::uint32_t rejected = 0;
  const NominalSensor<Scalar>& nominal = problem_->nominal();
  for (std::size_t j = 0; j < problem_->pose_count(); ++j) {
    const Vec3<Scalar>& n = problem_->normalised_pose(j);
    const Scalar r = residual(ResidualKind::kNorm, best, n, problem_->gravity());
    if (std::abs(r) > config_.robust_scale) {
      rejected |= 1u << j;
    } else {
      kept_counts_[count++] = n.cwiseProduct(nominal.scale) + nominal.zero_g;  // back to counts
    }
  }
  // Nothing (more) to reject, or too little left to judge: the latest fit stands.
  if (rejected == result_.rejected_poses || count < kMinPoses + 1 || ++refits_ > 3) {
    phase_ = CalibrationPhase::kDone;
    return;
  }
  // The kept poses' problem (its observability check) is the next step's work.
  kept_count_ = count;
  kept_rejected_ = rejected;
  keep_pending_ = true;
  phase_ = CalibrationPhase::kRobustSeed;
}

template <typename Scalar>
void Calibrator<Scalar>::refit_kept() {
  // The kept poses' observability check, nine rotations a step (calibration_problem.hpp).
  const Status status =
      kept_setting_ ? kept_.step_set()
                    : kept_.begin_set({kept_counts_.data(), kept_count_}, problem_->nominal());
  kept_setting_ = status == Status::kBusy;
  if (kept_setting_) return;
  keep_pending_ = false;
  if (status != Status::kOk) {
    phase_ =
        CalibrationPhase::kDone;  // the kept poses do not observe the nine: the latest fit stands
    return;
  }
  result_.rejected_poses = kept_rejected_;
  active_ = &kept_;
  stage_ = Stage::kRobustRefit;
  fit_.reset();
  folded_ = 0;
  phase_ = CalibrationPhase::kClosedForm;
}

template <typename Scalar>
void Calibrator<Scalar>::swarm_step() {
  const std::size_t poses = problem_->pose_count();  // both costs run over every pose
  const std::size_t particles = poses > 0 ? kSwarmPoseTermsPerStep / poses : 1;
  if (search_.swarm.advance(static_cast<int>(particles)) != SwarmStop::kRunning) finish_swarm();
}

template <typename Scalar>
CalibrationPhase Calibrator<Scalar>::step() {
  switch (phase_) {
    case CalibrationPhase::kClosedForm: fold_poses(); break;
    case CalibrationPhase::kSwarm: swarm_step(); break;
    case CalibrationPhase::kPolish:
      if (!polish_.step()) finish_polish();
      break;
    case CalibrationPhase::kCertify: certify_step(); break;
    case CalibrationPhase::kRobustSeed: robust_seed_step(); break;
    case CalibrationPhase::kIdle:
    case CalibrationPhase::kDone:
    case CalibrationPhase::kFailed: break;
  }
  return phase_;
}

template <typename Scalar>
bool Calibrator<Scalar>::running() const {
  return phase_ == CalibrationPhase::kClosedForm || phase_ == CalibrationPhase::kSwarm ||
         phase_ == CalibrationPhase::kPolish || phase_ == CalibrationPhase::kCertify ||
         phase_ == CalibrationPhase::kRobustSeed;
}

template <typename Scalar>
Status Calibrator<Scalar>::run() {
  while (running()) step();
  return result_.status;
}

template <typename Scalar>
void Calibrator<Scalar>::abort() {
  phase_ = CalibrationPhase::kIdle;
  certifying_ = false;
  keep_pending_ = false;
  kept_setting_ = false;
  result_ = CalibrationResult<Scalar>{};
}

template <typename Scalar>
std::uint8_t Calibrator<Scalar>::progress_percent() const {
  // Never backwards, though a fallback swarm runs after a polish.
  const std::uint8_t now = phase_progress();
  if (phase_ == CalibrationPhase::kIdle) return reported_ = 0;
  if (now > reported_) reported_ = now;
  return reported_;
}

template <typename Scalar>
std::uint8_t Calibrator<Scalar>::phase_progress() const {
  // Closed form 1, swarm 5..90, polish 90..98, certificate 99.
  switch (phase_) {
    case CalibrationPhase::kIdle: return 0;
    case CalibrationPhase::kClosedForm: return 1;
    case CalibrationPhase::kSwarm: {
      const std::uint32_t budget = config_.swarm.max_iterations;
      return static_cast<std::uint8_t>(5u +
                                       85u * search_.swarm.iterations() / (budget ? budget : 1u));
    }
    case CalibrationPhase::kPolish: {
      const std::uint32_t budget = config_.polish_config.max_iterations;
      return static_cast<std::uint8_t>(90u + 8u * polish_.iterations() / (budget ? budget : 1u));
    }
    case CalibrationPhase::kCertify: return 99;
    case CalibrationPhase::kRobustSeed: return 3;
    case CalibrationPhase::kDone:
    case CalibrationPhase::kFailed: return 100;
  }
  return 0;
}

template class Calibrator<float>;
template class Calibrator<double>;

}  // namespace psocal
