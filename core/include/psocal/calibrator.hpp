// The whole calibration, incremental. By default: the closed form (closed_form.hpp), the
// Levenberg-Marquardt polish from it, the certificate (certificate.hpp); the swarm, seeded with
// the closed form, only when the closed form fails or the result is not certified. With
// `search = Search::kSwarm`, the seed paper's method exactly: the swarm from a random start,
// then the polish (and the certificate beside it). step() does bounded work (a few poses of
// the fit, a few particles of a swarm iteration, one polish iteration, one part of the
// certificate, or nine rotations of the kept poses' observability check), so it can run inside a
// poll loop.
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/certificate.hpp"
#include "psocal/levenberg_marquardt.hpp"
#include "psocal/outlier_search.hpp"
#include "psocal/swarm_optimizer.hpp"

namespace psocal {

/// Particles in the calibrator's swarm; sizes its static footprint.
constexpr int kSwarmSize = 20;
/// Poses the closed form folds in per step(): bounds the step on the MCU.
constexpr std::size_t kClosedFormPosesPerStep = 4;
/// Pose terms of the cost the swarm evaluates per step() (particles x poses, at least one
/// particle): bounds the swarm's step on the MCU whatever the number of poses.
constexpr std::size_t kSwarmPoseTermsPerStep = 48;

/// How the calibrator looks for the minimum.
enum class Search : std::uint8_t {
  kClosedForm,  ///< Closed form, polish, certificate; the seeded swarm only when needed.
  kSwarm,       ///< The seed paper's method: the swarm from a random start, then the polish.
};

template <typename Scalar>
struct CalibratorConfig {
  Search search = Search::kClosedForm;  ///< Closed form first, or the paper's swarm.
  Parameterization space = Parameterization::kGaugeFixed9;  ///< Space the swarm searches.
  SwarmConfig<Scalar> swarm{};                              ///< Swarm coefficients and stop rules.
  bool polish = true;                    ///< Run the Levenberg-Marquardt polish after the search.
  PolishConfig<Scalar> polish_config{};  ///< Polish settings.
  /// Certified when every better calibration lies within this many 1-sigma, > 0.
  Scalar certify_sigma = Scalar(1);
  /// With kClosedForm: run the seeded swarm when the closed form fails or is not certified.
  bool fallback = true;
  /// Outlier-robust fit: after the least-squares result, the swarm (seeded with it, and with
  /// the exact search's fit when robust_exact) minimises Tukey's biweight of the norm
  /// residuals; poses beyond robust_scale are rejected, and the closed form, polish and
  /// certificate run again on the poses kept.
  bool robust = false;
  Scalar robust_scale =
      Scalar(1e-3);  ///< Tukey's c, g: residuals beyond it count as outliers, > 0.
  /// Robust fit: seed the swarm with the exact search's best fit (outlier_search.hpp: every
  /// set of one or two poses left out, penalty robust_scale^2 per pose); false seeds it with
  /// the least-squares result alone.
  bool robust_exact = true;
};

enum class CalibrationPhase : std::uint8_t {
  kIdle,        ///< Nothing started.
  kSwarm,       ///< Global search running.
  kPolish,      ///< Local polish running.
  kDone,        ///< result() holds a calibration.
  kFailed,      ///< result().status says why.
  kClosedForm,  ///< Folding poses into the algebraic fit.
  kCertify,     ///< Computing the certificate of the polished result.
  /// Robust fit: the exact outlier search (a bounded part per step), the swarm's seed.
  kRobustSeed,
};

template <typename Scalar>
struct CalibrationResult {
  Status status = Status::kBadState;     ///< kOk with a usable calibration.
  InverseModel<Scalar> inverse{};        ///< Canonical K (g per count), f0 (g).
  ForwardModel<Scalar> forward{};        ///< Canonical Ka (counts per g), Da (counts).
  NormalisedModel<Scalar> normalised{};  ///< Canonical calibration in normalised coordinates.
  Scalar cost = Scalar(0);               ///< Eq. (7) at the result, g^4.
  SwarmStop swarm_stop = SwarmStop::kNotStarted;  ///< Which stop rule ended the swarm.
  std::uint32_t swarm_iterations = 0;             ///< Swarm iterations.
  std::uint32_t polish_iterations = 0;            ///< Polish iterations (all polishes).
  std::uint32_t evaluations = 0;                  ///< Cost evaluations, swarm and polish.
  Status closed_form = Status::kBadState;         ///< The closed form's own outcome.
  bool used_swarm = false;                        ///< The swarm ran (fallback, or search = kSwarm).
  Certificate<Scalar> certificate{};              ///< Bound, gap and region of the final result.
  bool robust = false;                            ///< The outlier-robust fit produced the result.
  std::uint32_t rejected_poses = 0;  ///< Robust fit: bit j set when pose j was left out.
  /// Robust fit with robust_exact: the poses the exact search alone would leave out.
  std::uint32_t exact_rejected_poses = 0;
  /// Robust fit with robust_exact: bit j set when another set of poses left out explains the
  /// poses as well as the chosen one within the noise and differs from it at pose j
  /// (OutlierSearch::ambiguous); nonzero: the verdict is ambiguous, and only fresh
  /// measurements of these poses can decide it.
  std::uint32_t ambiguous_poses = 0;
  /// True when the robust fit's verdict is ambiguous (ambiguous_poses names the poses).
  bool ambiguous() const { return ambiguous_poses != 0; }
};

template <typename Scalar>
class Calibrator {
 public:
  Calibrator() = default;
  Calibrator(const Calibrator&) = delete;
  Calibrator& operator=(const Calibrator&) = delete;

  /// Starts a calibration of `problem` (which must outlive it) with the PRNG seeded by `seed`.
  /// kBadState for an empty problem; the swarm's and polish's configuration errors and
  /// kInvalidArgument for certify_sigma otherwise.
  Status start(const CalibrationProblem<Scalar>& problem, const CalibratorConfig<Scalar>& config,
               std::uint32_t seed);
  /// One bounded unit of work; returns the phase after it.
  CalibrationPhase step();
  /// Steps to the end; returns result().status.
  Status run();
  /// Abandons the run; result() keeps status kBadState.
  void abort();

  CalibrationPhase phase() const { return phase_; }
  /// True while step() has work left.
  bool running() const;
  /// 0..100, monotonic within a run.
  std::uint8_t progress_percent() const;
  /// The outcome once phase() is kDone or kFailed.
  const CalibrationResult<Scalar>& result() const { return result_; }
  /// The swarm's state (for progress and cost traces): the last swarm run's, except while the
  /// robust fit's exact outlier search runs (phase kRobustSeed before its swarm), which
  /// shares the swarm's storage.
  const SwarmOptimizerBase<Scalar>& swarm() const { return search_.swarm; }
  /// The poses the result was fitted to: the problem given to start(), or after the robust
  /// fit the poses it kept (judge the result's quality on these).
  const CalibrationProblem<Scalar>& fitted_problem() const { return *active_; }

 private:
  class Cost final : public Objective<Scalar> {
   public:
    const CalibrationProblem<Scalar>* problem = nullptr;
    Parameterization p = Parameterization::kGaugeFixed9;
    int dimension() const override { return psocal::dimension(p); }
    Scalar evaluate(const Scalar* x) const override { return problem->cost(p, x); }
  };
  // Tukey's biweight of the norm residuals over every pose: redescending, several minima.
  class RobustCost final : public Objective<Scalar> {
   public:
    const CalibrationProblem<Scalar>* problem = nullptr;
    Parameterization p = Parameterization::kGaugeFixed9;
    Scalar scale = Scalar(1e-3);
    int dimension() const override { return psocal::dimension(p); }
    Scalar evaluate(const Scalar* x) const override;
  };
  enum class Stage : std::uint8_t { kLeastSquares, kRobustSearch, kRobustRefit };
  void fold_poses();
  void start_robust_search();
  void robust_seed_step();
  void finish_robust_search();
  void reject_and_refit(const NormalisedModel<Scalar>& model);
  void refit_kept();
  void start_swarm(const NormalisedModel<Scalar>* seed_model);
  void start_polish(const NormalisedModel<Scalar>& model);
  void finish_swarm();
  void finish_polish();
  void finish(const NormalisedModel<Scalar>& model);
  void certify_step();
  void judge_certificate();
  void swarm_step();
  // After a failure of the closed-form path: the swarm if it has not run, else `status`.
  void fall_back(Status status);
  // The shared storage as the swarm (made so when the outlier search held it) or as a new
  // outlier search.
  SwarmOptimizer<Scalar, kMaxDimension, kSwarmSize>& swarm_work();
  OutlierSearch<Scalar>& new_outlier_search();
  void fail(Status status);
  std::uint8_t phase_progress() const;

  const CalibrationProblem<Scalar>* problem_ = nullptr;
  CalibratorConfig<Scalar> config_{};
  std::uint32_t seed_ = 0;
  Cost cost_{};
  RobustCost robust_cost_{};
  const CalibrationProblem<Scalar>* active_ = nullptr;  // the poses being fitted
  CalibrationProblem<Scalar> kept_{};                   // the robust fit's kept poses
  Stage stage_ = Stage::kLeastSquares;
  std::uint32_t refits_ = 0;
  CertificateWork<Scalar> certificate_work_{};
  bool certifying_ = false;    // certificate_work_ started for the current result
  bool keep_pending_ = false;  // a rejection made: the kept poses' problem is the next step
  bool kept_setting_ = false;  // the kept poses' problem is being set, a step at a time
  std::array<Vec3<Scalar>, kMaxPoses> kept_counts_{};  // the poses a rejection keeps, counts
  std::size_t kept_count_ = 0;
  std::uint32_t kept_rejected_ = 0;
  NormalisedModel<Scalar> seed_model_{};
  // The exact outlier search and the swarm are never live at once: the search runs only in
  // the least-squares stage, before the robust swarm it seeds, and nothing reads it once
  // that swarm starts. They share one storage (the search's z_ table is most of its size).
  union SearchWork {
    SearchWork() : swarm() {}
    SwarmOptimizer<Scalar, kMaxDimension, kSwarmSize> swarm;
    OutlierSearch<Scalar> outliers;
  };
  SearchWork search_{};
  bool outliers_live_ = false;  // search_ holds the outlier search, not the swarm
  LevenbergMarquardt<Scalar> polish_{};
  AlgebraicFit<Scalar> fit_{};
  AlgebraicVector<Scalar> algebraic_ = AlgebraicVector<Scalar>::Zero();
  NormalisedModel<Scalar> closed_model_{};
  std::size_t folded_ = 0;
  std::uint32_t polish_evaluations_ = 0;
  mutable std::uint8_t reported_ = 0;  // progress_percent() so far: it never goes back
  CalibrationPhase phase_ = CalibrationPhase::kIdle;
  CalibrationResult<Scalar> result_{};
};

}  // namespace psocal
