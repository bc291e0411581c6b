#include "psocal/sim/methods.hpp"

#include "psocal/gauge.hpp"
#include "psocal/newton.hpp"

#include <chrono>
#include <limits>
#include <memory>
#include <random>

namespace psocal::sim {
namespace {

using Clock = std::chrono::steady_clock;

double microseconds_since(Clock::time_point start) {
  return std::chrono::duration<double, std::micro>(Clock::now() - start).count();
}

// Brings any (K, f0) in normalised coordinates to the canonical physical and forward forms.
bool set_canonical(const CalibrationProblem<double>& problem, const NormalisedModel<double>& model,
                   MethodOutcome& out) {
  if (!all_finite(model.K) || !all_finite(model.f0)) return false;
  InverseModel<double> canonical;
  if (canonicalise(problem.to_physical(model), canonical) != Status::kOk) return false;
  ForwardModel<double> forward;
  if (to_forward(canonical, forward) != Status::kOk) return false;
  forward.Ka.triangularView<Eigen::StrictlyLower>().setZero();
  out.inverse = canonical;
  out.forward = forward;
  out.normalised = problem.to_normalised(canonical);
  return true;
}

void solve_newton(const CalibrationProblem<double>& problem, MethodOutcome& out) {
  NewtonResult<double> result;
  out.status = newton_solve(problem, NewtonConfig<double>{}, result);
  out.evaluations = result.evaluations;
  out.jacobian_rank = result.jacobian_rank;
  out.has_estimate = set_canonical(problem, result.model, out);
  out.cost = out.has_estimate ? problem.cost(out.normalised) : result.cost;
}

void solve_swarm(const CalibrationProblem<double>& problem, const CalibratorConfig<double>& config,
                 std::uint32_t seed, MethodOutcome& out) {
  // The calibrator holds its swarm inline (a firmware object); keep it off the thread stack.
  auto calibrator = std::make_unique<Calibrator<double>>();
  out.status = calibrator->start(problem, config, seed);
  if (out.status != Status::kOk) return;
  out.status = calibrator->run();
  const CalibrationResult<double>& result = calibrator->result();
  out.evaluations = result.evaluations;
  out.cost = result.cost;
  out.certificate = result.certificate;
  out.used_swarm = result.used_swarm;
  out.has_estimate = calibrator->phase() == CalibrationPhase::kDone;
  if (out.has_estimate) {
    out.inverse = result.inverse;
    out.forward = result.forward;
    out.normalised = result.normalised;
  }
}

}  // namespace

CalibratorConfig<double> paper_config() {
  CalibratorConfig<double> config;
  config.search = Search::kSwarm;
  return config;
}

CalibratorConfig<double> swarm_only_config() {
  CalibratorConfig<double> config = paper_config();
  config.polish = false;
  config.swarm.max_iterations = 1500;
  config.swarm.schedule_iterations = 1500;
  config.swarm.stagnation_iterations = 100;
  config.swarm.stagnation_improvement = 1e-3;
  return config;
}

double many_start_minimum(const CalibrationProblem<double>& problem, int starts,
                          std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double lower[kMaxDimension];
  double upper[kMaxDimension];
  problem.search_box(Parameterization::kGaugeFixed9, lower, upper);
  PolishConfig<double> config;
  config.max_iterations = 200;
  double best = std::numeric_limits<double>::infinity();
  for (int start = 0; start < starts; ++start) {
    double theta[kMaxDimension];
    for (int d = 0; d < 9; ++d) theta[d] = lower[d] + (upper[d] - lower[d]) * unit(rng);
    LevenbergMarquardt<double> polish;
    if (polish.start(problem, Parameterization::kGaugeFixed9, theta, config) != Status::kOk)
      continue;
    polish.run();
    if (polish.cost() < best) best = polish.cost();
  }
  return best;
}

MethodOutcome solve(Method method, const CalibrationProblem<double>& problem, std::uint32_t seed,
                    const SolveSettings& settings) {
  const int repetitions = settings.repetitions;
  CalibratorConfig<double> closed_form_only;  // no polish; its swarm fallback never needed
  closed_form_only.polish = false;
  closed_form_only.fallback = false;
  MethodOutcome out;
  out.method = method;
  out.solve_us = std::numeric_limits<double>::infinity();
  for (int rep = 0; rep < (repetitions < 1 ? 1 : repetitions); ++rep) {
    MethodOutcome run;
    run.method = method;
    const Clock::time_point start = Clock::now();
    switch (method) {
      case Method::kNewton: solve_newton(problem, run); break;
      case Method::kPso: solve_swarm(problem, settings.swarm_only, seed, run); break;
      case Method::kPsoLm: solve_swarm(problem, paper_config(), seed, run); break;
      case Method::kClosedForm: solve_swarm(problem, closed_form_only, seed, run); break;
      case Method::kGuided: solve_swarm(problem, CalibratorConfig<double>{}, seed, run); break;
    }
    const double elapsed = microseconds_since(start);
    run.solve_us = elapsed < out.solve_us ? elapsed : out.solve_us;
    out = run;
  }
  return out;
}

}  // namespace psocal::sim
