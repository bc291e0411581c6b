// psocal-bench: what the calibration costs on the host, in double and in float.
//
// Every benchmark works on the seed paper's Table 2 sensor observed, noise free, in the twelve
// schedule poses (N_j = Ka u_j + Da). Names are <what>/<variant>/<scalar>:
//   calibrate/table2      Calibrator with its default configuration (the guided pipeline):
//                         closed form, polish, certificate; the swarm only if uncertified.
//   calibrate_paper/table2   search = kSwarm: the seed paper's swarm, then the polish.
//   calibrate_paper/table2/swarm_iterations:N   the same with the swarm cut to N iterations:
//                         how little search the polish needs to reach the target.
//   closed_form/table2    the closed form alone (closed_form()).
//   ceres_lm/table2       Ceres's Levenberg-Marquardt on eq. (7) from the nominal sensor (the
//                         nine gauge-fixed parameters, automatic derivatives), double only.
//   swarm/default_budget  the swarm alone (polish off), default stop rules.
//   swarm/long_budget     the swarm alone for kLongSwarmIterations, no stagnation stop.
//   newton/table2         the paper's Newton baseline (newton_solve).
//   polish/perturbed      the Levenberg-Marquardt polish alone, from the truth perturbed.
//   cost/12_poses, cost/32_poses   CalibrationProblem::cost, eq. (7).
// Before timing, each benchmark runs every seed it will time once and reports the worst
// relative error of the canonical result against the canonical truth (max_rel_error); the
// full calibration and the polish stop with an error when that misses kAccuracy<Scalar>.
// Counters ending in "/s" are rates; the others are averages per timed run.
#include "psocal/calibrator.hpp"
#include "psocal/closed_form.hpp"
#include "psocal/gauge.hpp"
#include "psocal/levenberg_marquardt.hpp"
#include "psocal/newton.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/table2.hpp"

#include <benchmark/benchmark.h>
#ifdef PSOCAL_BENCH_CERES
#include <ceres/ceres.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace {

using psocal::CalibrationProblem;
using psocal::ForwardModel;
using psocal::InverseModel;
using psocal::NormalisedModel;
using psocal::Parameterization;
using psocal::Status;
using psocal::Vec3;

// What "calibrated" means here: the worst relative error of the twelve canonical parameters.
// Double must reach the project's target; float is limited by its 24-bit mantissa (the
// smallest cross-axis terms are 4e-4 of the scale factors).
template <typename Scalar>
constexpr double kAccuracy = 1e-9;
template <>
constexpr double kAccuracy<float> = 1e-3;

// Seeds the swarm benchmarks cycle through, so a figure is an average over swarm draws
// rather than the cost of one lucky or unlucky run.
constexpr std::uint32_t kSeedCount = 16;

// The long swarm budget: ten times the default, with the stagnation stop disabled, to show
// where the swarm alone levels off.
constexpr std::uint32_t kLongSwarmIterations = 600;

// Relative perturbation of the polish's start: the size of a default swarm result's error.
constexpr double kPolishStartPerturbation = 1e-3;

template <typename Scalar>
const char* scalar_name();
template <>
const char* scalar_name<double>() {
  return "double";
}
template <>
const char* scalar_name<float>() {
  return "float";
}

// Unit directions beyond the schedule's twelve, spread over the sphere (a Fibonacci lattice),
// for problems with more poses.
std::vector<Vec3<double>> extra_directions(std::size_t count) {
  std::vector<Vec3<double>> directions;
  const double golden_angle = M_PI * (3.0 - std::sqrt(5.0));
  for (std::size_t i = 0; i < count; ++i) {
    const double z = 1.0 - 2.0 * (static_cast<double>(i) + 0.5) / static_cast<double>(count);
    const double radius = std::sqrt(1.0 - z * z);
    const double phi = golden_angle * static_cast<double>(i);
    directions.emplace_back(radius * std::cos(phi), radius * std::sin(phi), z);
  }
  return directions;
}

template <typename Scalar>
ForwardModel<Scalar> cast_model(const ForwardModel<double>& m) {
  return {m.Ka.cast<Scalar>(), m.Da.cast<Scalar>()};
}

// The Table 2 sensor seen in the schedule's twelve poses, then in `extra_poses` more.
template <typename Scalar>
class Table2Scenario {
 public:
  explicit Table2Scenario(std::size_t extra_poses) {
    const ForwardModel<double> truth = psocal::sim::table2_truth();
    std::vector<Vec3<Scalar>> counts;
    for (const Vec3<double>& up : psocal::twelve_position_schedule<double>()) {
      counts.push_back(psocal::predict(truth, up).cast<Scalar>());
    }
    for (const Vec3<double>& up : extra_directions(extra_poses)) {
      counts.push_back(psocal::predict(truth, up).cast<Scalar>());
    }
    status_ =
        problem_.set({counts.data(), counts.size()}, psocal::sim::table2_nominal_as<Scalar>());
    if (status_ == Status::kOk) status_ = psocal::canonicalise(truth, canonical_truth_);
  }

  Status status() const { return status_; }
  const CalibrationProblem<Scalar>& problem() const { return problem_; }
  const ForwardModel<double>& canonical_truth() const { return canonical_truth_; }

  // Worst relative error of the canonical form of `estimate` over the twelve parameters the
  // canonical truth has (Ka upper triangle and Da); +inf when it has no canonical form.
  double max_relative_error(const ForwardModel<Scalar>& estimate) const {
    ForwardModel<Scalar> canonical;
    if (psocal::canonicalise(estimate, canonical) != Status::kOk) return INFINITY;
    double worst = 0.0;
    for (int i = 0; i < 3; ++i) {
      for (int j = i; j < 3; ++j) {
        const double truth = canonical_truth_.Ka(i, j);
        worst = std::max(worst, std::abs(double(canonical.Ka(i, j)) - truth) / std::abs(truth));
      }
      const double truth = canonical_truth_.Da(i);
      worst = std::max(worst, std::abs(double(canonical.Da(i)) - truth) / std::abs(truth));
    }
    return std::isnan(worst) ? INFINITY : worst;
  }

  // Same, for a calibration in normalised coordinates of this problem.
  double max_relative_error(const NormalisedModel<Scalar>& estimate) const {
    ForwardModel<Scalar> forward;
    if (psocal::to_forward(problem_.to_physical(estimate), forward) != Status::kOk) {
      return INFINITY;
    }
    return max_relative_error(forward);
  }

  // The canonical truth in this problem's normalised coordinates.
  NormalisedModel<Scalar> normalised_truth() const {
    InverseModel<Scalar> inverse;
    psocal::to_inverse(cast_model<Scalar>(canonical_truth_), inverse);
    return problem_.to_normalised(inverse);
  }

 private:
  CalibrationProblem<Scalar> problem_;
  ForwardModel<double> canonical_truth_;
  Status status_ = Status::kBadState;
};

template <typename Scalar>
const Table2Scenario<Scalar>& twelve_pose_scenario() {
  static const Table2Scenario<Scalar> scenario(0);
  return scenario;
}

template <typename Scalar>
const Table2Scenario<Scalar>& thirty_two_pose_scenario() {
  static const Table2Scenario<Scalar> scenario(psocal::kMaxPoses - psocal::kSchedulePoses);
  return scenario;
}

bool scenario_ok(benchmark::State& state, Status status) {
  if (status == Status::kOk) return true;
  state.SkipWithError("the Table 2 scenario did not set up");
  return false;
}

// Averages per timed run of what the calibrations did.
struct RunTally {
  double evaluations = 0;
  double swarm_iterations = 0;
  double polish_iterations = 0;
  double certified = 0;
  double swarm_runs = 0;

  template <typename Scalar>
  void add(const psocal::CalibrationResult<Scalar>& r) {
    evaluations += r.evaluations;
    swarm_iterations += r.swarm_iterations;
    polish_iterations += r.polish_iterations;
    certified += r.certificate.certified ? 1 : 0;
    swarm_runs += r.used_swarm ? 1 : 0;
  }
  void report(benchmark::State& state, bool with_polish) const {
    using benchmark::Counter;
    state.counters["evaluations"] = Counter(evaluations, Counter::kAvgIterations);
    state.counters["evaluations/s"] = Counter(evaluations, Counter::kIsRate);
    // A counter that is 0 in every repetition has a NaN coefficient of variation, which the
    // JSON output writes as invalid NaN: leave a counter out when it is 0 (never certified,
    // swarm never ran).
    if (certified > 0) state.counters["certified"] = Counter(certified, Counter::kAvgIterations);
    if (swarm_runs > 0) {
      state.counters["swarm_iterations"] = Counter(swarm_iterations, Counter::kAvgIterations);
      state.counters["swarm_ran"] = Counter(swarm_runs, Counter::kAvgIterations);
    }
    if (with_polish) {
      state.counters["polish_iterations"] = Counter(polish_iterations, Counter::kAvgIterations);
    }
  }
};

// Runs the Calibrator with `config` over the seeds: once per seed untimed for the accuracy
// (an error when `required_accuracy` is set and missed), then timed, cycling the seeds.
template <typename Scalar>
void run_calibrator(benchmark::State& state, const psocal::CalibratorConfig<Scalar>& config,
                    bool require_accuracy) {
  const Table2Scenario<Scalar>& scenario = twelve_pose_scenario<Scalar>();
  if (!scenario_ok(state, scenario.status())) return;
  psocal::Calibrator<Scalar> calibrator;

  double worst_error = 0.0;
  for (std::uint32_t seed = 0; seed < kSeedCount; ++seed) {
    if (calibrator.start(scenario.problem(), config, seed) != Status::kOk) {
      return state.SkipWithError("the calibrator refused to start");
    }
    const Status status = calibrator.run();
    const double error = status == Status::kOk || !config.polish
                             ? scenario.max_relative_error(calibrator.result().forward)
                             : INFINITY;
    worst_error = std::max(worst_error, error);
  }
  state.counters["max_rel_error"] = worst_error;
  if (require_accuracy && !(worst_error <= kAccuracy<Scalar>)) {
    return state.SkipWithError("the calibration missed its accuracy target");
  }

  RunTally tally;
  std::uint32_t seed = 0;
  for (auto _ : state) {
    calibrator.start(scenario.problem(), config, seed);
    calibrator.run();
    benchmark::DoNotOptimize(calibrator.result());
    tally.add(calibrator.result());
    seed = (seed + 1) % kSeedCount;
  }
  tally.report(state, config.polish);
}

template <typename Scalar>
void calibrate_table2(benchmark::State& state) {
  run_calibrator<Scalar>(state, psocal::CalibratorConfig<Scalar>{}, true);
}

template <typename Scalar>
void calibrate_paper_table2(benchmark::State& state) {
  psocal::CalibratorConfig<Scalar> config;
  config.search = psocal::Search::kSwarm;
  run_calibrator<Scalar>(state, config, true);
}

template <typename Scalar>
void closed_form_table2(benchmark::State& state) {
  const Table2Scenario<Scalar>& scenario = twelve_pose_scenario<Scalar>();
  if (!scenario_ok(state, scenario.status())) return;
  const CalibrationProblem<Scalar>& problem = scenario.problem();
  NormalisedModel<Scalar> model;
  if (psocal::closed_form(problem.normalised_poses(), problem.gravity(), model) != Status::kOk) {
    return state.SkipWithError("the closed form failed");
  }
  state.counters["max_rel_error"] = scenario.max_relative_error(model);
  for (auto _ : state) {
    psocal::closed_form(problem.normalised_poses(), problem.gravity(), model);
    benchmark::DoNotOptimize(model);
  }
}

#ifdef PSOCAL_BENCH_CERES
// One pose's residual of eq. (7) in the gauge-fixed nine: K upper triangular, then f0.
struct ModulusResidual {
  Vec3<double> n;
  double g2;
  template <typename T>
  bool operator()(const T* theta, T* residual) const {
    const T f0 = theta[0] * n(0) + theta[1] * n(1) + theta[2] * n(2) - theta[6];
    const T f1 = theta[3] * n(1) + theta[4] * n(2) - theta[7];
    const T f2 = theta[5] * n(2) - theta[8];
    residual[0] = T(g2) - (f0 * f0 + f1 * f1 + f2 * f2);
    return true;
  }
};

// Ceres's Levenberg-Marquardt (dense QR, its defaults otherwise) from the nominal sensor
// (K = I, f0 = 0 in normalised coordinates), on the same twelve poses the calibrator sees.
void ceres_lm_table2(benchmark::State& state) {
  const Table2Scenario<double>& scenario = twelve_pose_scenario<double>();
  if (!scenario_ok(state, scenario.status())) return;
  const CalibrationProblem<double>& problem = scenario.problem();
  auto solve = [&](double* theta) {
    const NormalisedModel<double> nominal;
    psocal::pack(Parameterization::kGaugeFixed9, nominal, theta);
    ceres::Problem::Options problem_options;
    ceres::Problem ceres_problem(problem_options);
    for (std::size_t j = 0; j < problem.pose_count(); ++j) {
      ceres_problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ModulusResidual, 1, 9>(new ModulusResidual{
              problem.normalised_pose(j), problem.gravity() * problem.gravity()}),
          nullptr, theta);
    }
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.function_tolerance = 1e-16;
    options.gradient_tolerance = 1e-16;
    options.parameter_tolerance = 1e-16;
    options.max_num_iterations = 100;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &ceres_problem, &summary);
    return summary.iterations.size();
  };
  double theta[9];
  const std::size_t iterations = solve(theta);
  const NormalisedModel<double> model = psocal::unpack(Parameterization::kGaugeFixed9, theta);
  state.counters["max_rel_error"] = scenario.max_relative_error(model);
  state.counters["iterations"] = static_cast<double>(iterations);
  for (auto _ : state) {
    benchmark::DoNotOptimize(solve(theta));
    benchmark::DoNotOptimize(theta);
  }
}
#endif

template <typename Scalar>
void calibrate_table2_short_swarm(benchmark::State& state) {
  psocal::CalibratorConfig<Scalar> config;
  config.search = psocal::Search::kSwarm;
  config.swarm.max_iterations = static_cast<std::uint32_t>(state.range(0));
  config.swarm.schedule_iterations =
      std::min(config.swarm.schedule_iterations, config.swarm.max_iterations);
  run_calibrator<Scalar>(state, config, true);
}

template <typename Scalar>
void swarm_default_budget(benchmark::State& state) {
  psocal::CalibratorConfig<Scalar> config;
  config.search = psocal::Search::kSwarm;
  config.polish = false;
  run_calibrator<Scalar>(state, config, false);
}

template <typename Scalar>
void swarm_long_budget(benchmark::State& state) {
  psocal::CalibratorConfig<Scalar> config;
  config.search = psocal::Search::kSwarm;
  config.polish = false;
  config.swarm.max_iterations = kLongSwarmIterations;
  config.swarm.stagnation_iterations = kLongSwarmIterations;
  run_calibrator<Scalar>(state, config, false);
}

template <typename Scalar>
void newton_table2(benchmark::State& state) {
  const Table2Scenario<Scalar>& scenario = twelve_pose_scenario<Scalar>();
  if (!scenario_ok(state, scenario.status())) return;
  const psocal::NewtonConfig<Scalar> config;
  psocal::NewtonResult<Scalar> result;
  const Status status = psocal::newton_solve(scenario.problem(), config, result);
  state.counters["converged"] = status == Status::kOk ? 1 : 0;
  state.counters["jacobian_rank"] = result.jacobian_rank;
  state.counters["max_rel_error"] = scenario.max_relative_error(result.model);

  double evaluations = 0;
  for (auto _ : state) {
    psocal::newton_solve(scenario.problem(), config, result);
    benchmark::DoNotOptimize(result);
    evaluations += result.evaluations;
  }
  using benchmark::Counter;
  state.counters["evaluations"] = Counter(evaluations, Counter::kAvgIterations);
  state.counters["iterations"] = result.iterations;
}

template <typename Scalar>
void polish_perturbed(benchmark::State& state) {
  const Table2Scenario<Scalar>& scenario = twelve_pose_scenario<Scalar>();
  if (!scenario_ok(state, scenario.status())) return;
  constexpr Parameterization kLayout = Parameterization::kGaugeFixed9;
  Scalar start[psocal::kMaxDimension];
  psocal::pack(kLayout, scenario.normalised_truth(), start);
  // Alternating signs, so no single direction of the start error is special.
  for (int k = 0; k < psocal::dimension(kLayout); ++k) {
    const double sign = k % 2 == 0 ? 1.0 : -1.0;
    const double magnitude = std::max(std::abs(double(start[k])), 0.01);
    start[k] += static_cast<Scalar>(sign * kPolishStartPerturbation * magnitude);
  }
  const psocal::PolishConfig<Scalar> config;
  psocal::LevenbergMarquardt<Scalar> polish;
  if (polish.start(scenario.problem(), kLayout, start, config) != Status::kOk) {
    return state.SkipWithError("the polish refused to start");
  }
  const Status status = polish.run();
  const double error = status == Status::kOk
                           ? scenario.max_relative_error(psocal::unpack(kLayout, polish.position()))
                           : INFINITY;
  state.counters["max_rel_error"] = error;
  if (!(error <= kAccuracy<Scalar>)) {
    return state.SkipWithError("the polish missed its accuracy target");
  }

  double evaluations = 0;
  for (auto _ : state) {
    polish.start(scenario.problem(), kLayout, start, config);
    polish.run();
    benchmark::DoNotOptimize(polish.position());
    evaluations += polish.evaluations();
  }
  using benchmark::Counter;
  state.counters["evaluations"] = Counter(evaluations, Counter::kAvgIterations);
  state.counters["iterations"] = polish.iterations();
}

// Eq. (7) at the truth, through the same entry point the swarm uses for each particle.
template <typename Scalar>
void cost_throughput(benchmark::State& state, const Table2Scenario<Scalar>& scenario) {
  if (!scenario_ok(state, scenario.status())) return;
  constexpr Parameterization kLayout = Parameterization::kGaugeFixed9;
  Scalar theta[psocal::kMaxDimension];
  psocal::pack(kLayout, scenario.normalised_truth(), theta);
  for (auto _ : state) {
    benchmark::DoNotOptimize(theta);  // the compiler must assume theta changed
    Scalar cost = scenario.problem().cost(kLayout, theta);
    benchmark::DoNotOptimize(cost);
  }
  using benchmark::Counter;
  const double evaluations = static_cast<double>(state.iterations());
  state.counters["evaluations/s"] = Counter(evaluations, Counter::kIsRate);
  state.counters["pose_residuals/s"] =
      Counter(evaluations * static_cast<double>(scenario.problem().pose_count()), Counter::kIsRate);
}

template <typename Scalar>
void cost_12_poses(benchmark::State& state) {
  cost_throughput(state, twelve_pose_scenario<Scalar>());
}

template <typename Scalar>
void cost_32_poses(benchmark::State& state) {
  cost_throughput(state, thirty_two_pose_scenario<Scalar>());
}

template <typename Scalar>
void register_all() {
  const std::string suffix = std::string("/") + scalar_name<Scalar>();
  using benchmark::RegisterBenchmark;
  RegisterBenchmark(("calibrate/table2" + suffix).c_str(), calibrate_table2<Scalar>)
      ->Unit(benchmark::kMicrosecond);
  RegisterBenchmark(("calibrate_paper/table2" + suffix).c_str(), calibrate_paper_table2<Scalar>)
      ->Unit(benchmark::kMicrosecond);
  RegisterBenchmark(("closed_form/table2" + suffix).c_str(), closed_form_table2<Scalar>)
      ->Unit(benchmark::kMicrosecond);
#ifdef PSOCAL_BENCH_CERES
  if (std::is_same<Scalar, double>::value) {
    RegisterBenchmark("ceres_lm/table2/double", ceres_lm_table2)->Unit(benchmark::kMicrosecond);
  }
#endif
  RegisterBenchmark(("calibrate_paper/table2" + suffix).c_str(),
                    calibrate_table2_short_swarm<Scalar>)
      ->ArgName("swarm_iterations")
      ->Arg(5)
      ->Arg(10)
      ->Arg(20)
      ->Unit(benchmark::kMicrosecond);
  RegisterBenchmark(("swarm/default_budget" + suffix).c_str(), swarm_default_budget<Scalar>)
      ->Unit(benchmark::kMicrosecond);
  RegisterBenchmark(("swarm/long_budget" + suffix).c_str(), swarm_long_budget<Scalar>)
      ->Unit(benchmark::kMicrosecond);
  RegisterBenchmark(("newton/table2" + suffix).c_str(), newton_table2<Scalar>)
      ->Unit(benchmark::kMicrosecond);
  RegisterBenchmark(("polish/perturbed" + suffix).c_str(), polish_perturbed<Scalar>)
      ->Unit(benchmark::kMicrosecond);
  RegisterBenchmark(("cost/12_poses" + suffix).c_str(), cost_12_poses<Scalar>);
  RegisterBenchmark(("cost/32_poses" + suffix).c_str(), cost_32_poses<Scalar>);
}

}  // namespace

int main(int argc, char** argv) {
  register_all<double>();
  register_all<float>();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
