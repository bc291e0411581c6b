// The whole calibration, incremental: swarm search without an initial guess, then a
// Levenberg-Marquardt polish, then the canonical gauge. step() does bounded work (one swarm
// iteration or one polish iteration), so it can run inside a poll loop.
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/levenberg_marquardt.hpp"
#include "psocal/swarm_optimizer.hpp"

namespace psocal {

/// Particles in the calibrator's swarm; sizes its static footprint.
constexpr int kSwarmSize = 20;

template <typename Scalar>
struct CalibratorConfig {
  Parameterization search = Parameterization::kGaugeFixed9;  ///< Space the swarm searches.
  SwarmConfig<Scalar> swarm{};     ///< Swarm coefficients and stop rules.
  bool polish = true;              ///< Run the Levenberg-Marquardt polish after the swarm.
  PolishConfig<Scalar> polish_config{};  ///< Polish settings.
};

enum class CalibrationPhase : std::uint8_t {
  kIdle,    ///< Nothing started.
  kSwarm,   ///< Global search running.
  kPolish,  ///< Local polish running.
  kDone,    ///< result() holds a calibration.
  kFailed,  ///< result().status says why.
};

template <typename Scalar>
struct CalibrationResult {
  Status status = Status::kBadState;  ///< kOk with a usable calibration.
  InverseModel<Scalar> inverse{};     ///< Canonical K (g per count), f0 (g).
  ForwardModel<Scalar> forward{};     ///< Canonical Ka (counts per g), Da (counts).
  NormalisedModel<Scalar> normalised{};  ///< Canonical calibration in normalised coordinates.
  Scalar cost = Scalar(0);            ///< Eq. (7) at the result, g^4.
  SwarmStop swarm_stop = SwarmStop::kRunning;  ///< Which stop rule ended the swarm.
  std::uint32_t swarm_iterations = 0;  ///< Swarm iterations.
  std::uint32_t polish_iterations = 0; ///< Polish iterations.
  std::uint32_t evaluations = 0;       ///< Cost evaluations, swarm and polish.
};

template <typename Scalar>
class Calibrator {
 public:
  Calibrator() = default;
  Calibrator(const Calibrator&) = delete;
  Calibrator& operator=(const Calibrator&) = delete;

  /// Starts a calibration of `problem` (which must outlive it) with the PRNG seeded by `seed`.
  /// kBadState for an empty problem; the swarm's and polish's configuration errors otherwise.
  Status start(const CalibrationProblem<Scalar>& problem, const CalibratorConfig<Scalar>& config,
               std::uint32_t seed);
  /// One bounded unit of work; returns the phase after it.
  CalibrationPhase step();
  /// Steps to the end; returns result().status.
  Status run();
  /// Abandons the run; result() keeps status kBadState.
  void abort();

  CalibrationPhase phase() const { return phase_; }
  /// 0..100, monotonic within a run.
  std::uint8_t progress_percent() const;
  /// The outcome once phase() is kDone or kFailed.
  const CalibrationResult<Scalar>& result() const { return result_; }
  /// The swarm's state (for progress and cost traces).
  const SwarmOptimizerBase<Scalar>& swarm() const { return swarm_; }

 private:
  class Cost final : public Objective<Scalar> {
   public:
    const CalibrationProblem<Scalar>* problem = nullptr;
    Parameterization p = Parameterization::kGaugeFixed9;
    int dimension() const override { return psocal::dimension(p); }
    Scalar evaluate(const Scalar* x) const override { return problem->cost(p, x); }
  };
  void finish_swarm();
  void finish(const NormalisedModel<Scalar>& model, std::uint32_t polish_evaluations);
  void fail(Status status);

  const CalibrationProblem<Scalar>* problem_ = nullptr;
  CalibratorConfig<Scalar> config_{};
  Cost cost_{};
  SwarmOptimizer<Scalar, kMaxDimension, kSwarmSize> swarm_{};
  LevenbergMarquardt<Scalar> polish_{};
  CalibrationPhase phase_ = CalibrationPhase::kIdle;
  CalibrationResult<Scalar> result_{};
};

}  // namespace psocal
