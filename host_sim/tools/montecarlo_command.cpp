// psocal-sim montecarlo: every method against many random sensors, judged by a success
// criterion derived from each trial's noise level (see metrics.hpp and docs/simulation.md).
#include "commands.hpp"
#include "json_models.hpp"
#include "plots.hpp"

#include "psocal/gauge.hpp"
#include "psocal/sim/crb.hpp"
#include "psocal/sim/methods.hpp"
#include "psocal/sim/metrics.hpp"
#include "psocal/sim/poses.hpp"
#include "psocal/sim/random_sensor.hpp"
#include "psocal/sim/seeding.hpp"
#include "psocal/sim/table2.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

namespace psocal::sim::tool {
namespace {

constexpr std::size_t kMethods = sizeof kAllMethods / sizeof kAllMethods[0];

struct MethodTrial {
  bool success = false;
  bool status_ok = false;
  double max_relative = std::numeric_limits<double>::infinity();
  double evaluations = 0.0;
  double solve_us = 0.0;
  bool has_estimate = false;
  bool certified = false;
  bool used_swarm = false;
  double region_sigma = 0.0;
  double relative_gap = 0.0;
  CanonicalArray standardised{};  ///< (estimate - truth) / sqrt(CRB), with an estimate.
};

struct Trial {
  std::array<MethodTrial, kMethods> methods{};
  bool checked = false;  ///< The default pipeline's certified result met the many-start search.
  bool beaten = false;   ///< ... and one of the starts found a lower cost.
  const MethodTrial& operator[](std::size_t m) const { return methods[m]; }
  MethodTrial& operator[](std::size_t m) { return methods[m]; }
};

Trial run_trial(const MonteCarloOptions& options, std::uint64_t index) {
  const bool quantise = options.quantise;
  Rng rng(derive_seed(options.seed + index, 0));
  const NominalSensor<double> nominal = table2_nominal();
  const RandomSensor random = random_sensor(nominal, RandomSensorBounds{}, rng);
  AccelerometerConfig sensor;
  sensor.truth = random.truth;
  sensor.noise = random.noise_counts;
  sensor.quantise = quantise;
  PoseOptions poses;
  poses.gravity = nominal.gravity;
  poses.orientation_error = random.orientation_error;
  const std::array<Vec3<double>, kSchedulePoses> counts = observe_schedule(sensor, poses, rng());
  const std::uint32_t swarm_seed = static_cast<std::uint32_t>(rng());

  Trial trial{};
  CalibrationProblem<double> problem;
  if (problem.set({counts.data(), counts.size()}, nominal) != Status::kOk) return trial;
  const double sigma = norm_residual_sigma(random.truth, random.noise_counts, sensor.gate_seconds,
                                           poses.gates_per_pose, quantise);
  const SuccessCriterion criterion = success_criterion(problem, random.truth, sigma);
  const CanonicalArray crb = crb_sigmas(problem, random.truth, sigma);
  ForwardModel<double> truth;
  if (canonicalise(random.truth, truth) != Status::kOk) return trial;
  SolveSettings settings;
  settings.swarm_only.swarm.max_iterations = options.pso_max_iterations;
  settings.swarm_only.swarm.schedule_iterations = options.pso_max_iterations;
  settings.swarm_only.swarm.stagnation_iterations = options.pso_stagnation_iterations;
  for (std::size_t m = 0; m < kMethods; ++m) {
    const MethodOutcome outcome = solve(kAllMethods[m], problem, swarm_seed, settings);
    MethodTrial& t = trial[m];
    t.status_ok = outcome.status == Status::kOk;
    t.evaluations = outcome.evaluations;
    t.solve_us = outcome.solve_us;
    t.certified = outcome.certificate.certified;
    t.used_swarm = outcome.used_swarm;
    t.region_sigma = outcome.certificate.region_sigma;
    t.relative_gap = outcome.certificate.relative_gap;
    if (outcome.has_estimate) {
      t.success = meets(criterion, outcome.normalised);
      t.max_relative = max_relative_error(outcome.forward, truth);
      t.has_estimate = true;
      t.standardised = standardised_errors(outcome.normalised, criterion.truth, crb);
    }
    if (kAllMethods[m] == Method::kGuided && t.certified && options.many_starts > 0) {
      // Certified: no start anywhere in the box may find a lower cost (beyond rounding).
      const double lowest = many_start_minimum(problem, options.many_starts, rng());
      trial.checked = true;
      trial.beaten = lowest < outcome.cost * (1.0 - 1e-9) - 1e-30;
    }
  }
  return trial;
}

void draw_progress(std::uint64_t done, std::uint64_t total) {
  constexpr int kWidth = 40;
  const int filled = static_cast<int>(kWidth * done / total);
  std::fprintf(stderr, "\r[%.*s%*s] %3d%% %llu/%llu", filled,
               "########################################", kWidth - filled, "",
               static_cast<int>(100 * done / total), static_cast<unsigned long long>(done),
               static_cast<unsigned long long>(total));
  std::fflush(stderr);
}

std::vector<Trial> run_trials(const MonteCarloOptions& options) {
  std::vector<Trial> trials(static_cast<std::size_t>(options.trials));
  std::atomic<std::uint64_t> next{0};
  std::atomic<std::uint64_t> done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr failure;  // written once, under the mutex, read after the joins
  std::mutex failure_mutex;
  auto worker = [&] {
    try {
      for (std::uint64_t i = next++; i < options.trials; i = next++) {
        trials[static_cast<std::size_t>(i)] = run_trial(options, i);
        ++done;
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      failed = true;
      next = options.trials;  // stop the others
    }
  };
  const unsigned count =
      static_cast<unsigned>(std::min<std::uint64_t>(options.threads, options.trials));
  std::vector<std::thread> workers;
  for (unsigned t = 0; t < count; ++t) workers.emplace_back(worker);
  if (isatty(STDERR_FILENO)) {
    while (done < options.trials && !failed) {
      draw_progress(done, options.trials);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  for (std::thread& w : workers) w.join();
  if (isatty(STDERR_FILENO)) {
    draw_progress(done, options.trials);
    std::fputc('\n', stderr);
  }
  if (failure) std::rethrow_exception(failure);
  return trials;
}

// Linear interpolation between order statistics; infinities (no estimate) sort last.
double quantile(const std::vector<double>& sorted, double q) {
  const double position = q * static_cast<double>(sorted.size() - 1);
  const std::size_t below = static_cast<std::size_t>(position);
  if (below + 1 >= sorted.size()) return sorted.back();
  const double fraction = position - static_cast<double>(below);
  if (fraction == 0.0) return sorted[below];
  return sorted[below] + fraction * (sorted[below + 1] - sorted[below]);
}

struct Summary {
  const char* name = "";
  double success_rate = 0.0;
  double ok_rate = 0.0;
  double median = 0.0;
  double p95 = 0.0;
  double max = 0.0;
  double evaluations_mean = 0.0;
  double solve_us_mean = 0.0;
  double certified_rate = 0.0;
  double swarm_rate = 0.0;
  double region_p95 = 0.0;
};

Summary summarise(const std::vector<Trial>& trials, std::size_t m) {
  Summary s;
  s.name = method_name(kAllMethods[m]);
  std::vector<double> errors;
  std::vector<double> regions;
  errors.reserve(trials.size());
  double successes = 0.0;
  double oks = 0.0;
  for (const Trial& trial : trials) {
    const MethodTrial& t = trial[m];
    successes += t.success ? 1.0 : 0.0;
    oks += t.status_ok ? 1.0 : 0.0;
    s.evaluations_mean += t.evaluations;
    s.solve_us_mean += t.solve_us;
    s.certified_rate += t.certified ? 1.0 : 0.0;
    s.swarm_rate += t.used_swarm ? 1.0 : 0.0;
    regions.push_back(std::isnan(t.region_sigma) ? std::numeric_limits<double>::infinity()
                                                 : t.region_sigma);
    errors.push_back(std::isnan(t.max_relative) ? std::numeric_limits<double>::infinity()
                                                : t.max_relative);
  }
  const double n = static_cast<double>(trials.size());
  std::sort(errors.begin(), errors.end());
  s.success_rate = successes / n;
  s.ok_rate = oks / n;
  s.median = quantile(errors, 0.5);
  s.p95 = quantile(errors, 0.95);
  s.max = errors.back();
  s.evaluations_mean /= n;
  s.solve_us_mean /= n;
  s.certified_rate /= n;
  s.swarm_rate /= n;
  std::sort(regions.begin(), regions.end());
  s.region_p95 = quantile(regions, 0.95);
  return s;
}

}  // namespace

int run_montecarlo(const MonteCarloOptions& options, std::ostream& out) {
  const std::vector<Trial> trials = run_trials(options);
  std::vector<Summary> summaries;
  for (std::size_t m = 0; m < kMethods; ++m) summaries.push_back(summarise(trials, m));
  if (!options.plot_dir.empty()) {
    std::vector<StandardisedErrors> errors(kMethods);
    for (std::size_t m = 0; m < kMethods; ++m) {
      errors[m].method = method_name(kAllMethods[m]);
      for (const Trial& trial : trials) {
        if (!trial[m].has_estimate) continue;
        errors[m].errors.insert(errors[m].errors.end(), trial[m].standardised.begin(),
                                trial[m].standardised.end());
      }
    }
    std::fprintf(stderr, "plot: %s\n", plot_montecarlo(options.plot_dir, errors).c_str());
  }

  std::uint64_t checked = 0;
  std::uint64_t beaten = 0;
  for (const Trial& t : trials) {
    checked += t.checked ? 1u : 0u;
    beaten += t.beaten ? 1u : 0u;
  }
  if (options.json) {
    Json report = Json::object();
    report["trials"] = options.trials;
    report["many_start"] = {
        {"starts", options.many_starts}, {"certified_checked", checked}, {"beaten", beaten}};
    report["seed"] = options.seed;
    report["methods"] = Json::array();
    for (const Summary& s : summaries) {
      Json m = Json::object();
      m["name"] = s.name;
      m["trials"] = options.trials;
      m["success_rate"] = s.success_rate;
      m["status_ok_rate"] = s.ok_rate;
      m["max_rel_err"] = {
          {"median", number(s.median)}, {"p95", number(s.p95)}, {"max", number(s.max)}};
      m["evaluations_mean"] = s.evaluations_mean;
      m["solve_us_mean"] = s.solve_us_mean;
      m["certified_rate"] = s.certified_rate;
      m["swarm_rate"] = s.swarm_rate;
      m["region_sigma_p95"] = number(s.region_p95);
      report["methods"].push_back(m);
    }
    out << report.dump(2) << "\n";
    return 0;
  }
  out << options.trials << " random sensors (scale +-10 %, misalignment +-1 deg, bias +-50 mg, "
      << "noise 0-500 micro-g, pose errors <= 10 deg), seed " << options.seed << ", "
      << (options.quantise ? "whole pulses per 1 s gate" : "ideal rates") << "\n";
  out << "Success: all nine canonical parameters within 5 sqrt(CRB) + 1e-9 |theta| + 1e-12 "
         "(normalised units).\n\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-11s %9s %9s %11s %11s %11s %12s %12s %10s %10s %10s\n",
                "method", "success", "status ok", "err median", "err p95", "err max", "evals mean",
                "time us mean", "certified", "swarm ran", "region p95");
  out << line;
  for (const Summary& s : summaries) {
    std::snprintf(
        line, sizeof line,
        "%-11s %8.2f%% %8.2f%% %11.2e %11.2e %11.2e %12.1f %12.1f %9.2f%% %9.2f%% %10.3f\n", s.name,
        100.0 * s.success_rate, 100.0 * s.ok_rate, s.median, s.p95, s.max, s.evaluations_mean,
        s.solve_us_mean, 100.0 * s.certified_rate, 100.0 * s.swarm_rate, s.region_p95);
    out << line;
  }
  out << "(err: max relative error over the nine canonical parameters; inf: no estimate. "
         "region: half-width, in 1-sigma, of the region any better calibration must lie in.)\n";
  std::snprintf(line, sizeof line,
                "Many-start check: %llu certified cf_lm results, each against %d polishes from "
                "random starts in the box: %llu beaten.\n",
                static_cast<unsigned long long>(checked), options.many_starts,
                static_cast<unsigned long long>(beaten));
  out << line;
  return 0;
}

}  // namespace psocal::sim::tool
