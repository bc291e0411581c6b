// psocal-sim montecarlo --outliers: the robust fit against one or two corrupted poses.
//
// Each trial: a random sensor (random_sensor's bounds, noise 20-200 micro-g per pose norm),
// 12 to 24 poses (the schedule's twelve, then uniform random directions), and in four trials
// of five one or two poses whose specific force is scaled by 1 +- (5..50 mg): the norm error a
// steady acceleration along gravity makes, which no static detector sees. The fifth is clean.
// Each trial is judged twice: the single pass (what an unattended unit gets), and the guided
// flow (firmware robust_guided): the rejected and ambiguous poses measured again, up to
// guided_reasks rounds, each fresh measurement clean (the bump or drift that spoiled a dwell
// does not repeat when the operator sets the pose again) with fresh noise from its own stream,
// so the single-pass figures do not change.
#include "commands.hpp"
#include "json_models.hpp"

#include "psocal/calibrator.hpp"
#include "psocal/firmware/application.hpp"
#include "psocal/gauge.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/random_sensor.hpp"
#include "psocal/sim/seeding.hpp"
#include "psocal/sim/table2.hpp"
#include "psocal/small_linalg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

namespace psocal::sim::tool {
namespace {

struct OutlierTrial {
  bool corrupted = false;  // one or two poses corrupted
  bool ok = false;         // the calibrator gave a model
  bool within_4_sigma = false;
  bool named = false;             // every corrupted pose rejected
  bool wrongly_rejected = false;  // a clean pose rejected
  bool certified = false;
  bool exact_named = false;       // the exact search alone names the corrupted poses exactly
  bool swarm_only_named = false;  // the swarm seeded with the least-squares result alone
  bool swarm_only_within = false;
  std::size_t poses = 0;
  std::size_t outliers = 0;
  double smallest_error = 0;  // smallest norm error among the corrupted poses, g
  // Identifiability: on the noise-free poses, how much better the true set of outliers explains
  // them than any other set the search may choose (robust cost, square root, g), in units of
  // the trial's noise. Negative when another set explains them at least as well.
  double margin_sigma = 0;
  bool ambiguous = false;           // the single pass's verdict is ambiguous
  bool asked_again = false;         // the guided flow measured at least one pose again
  std::uint32_t reask_rounds = 0;   // rounds of measuring again
  std::uint32_t reasked_poses = 0;  // poses measured again, over every round
  bool guided_ok = false;           // the guided flow's last fit gave a model
  bool guided_named = false;        // every corrupted pose measured again or rejected at the end
  bool guided_within = false;       // the guided flow's result within 4 sigma
  bool guided_wrongly_rejected = false;  // its last fit rejects a pose measured clean
};

// Truncated-quadratic cost of leaving out `set` from noise-free normalised poses, in norm
// units squared (g^2): the algebraic fit of the rest, refitted, plus penalty per pose left out.
double leave_out_cost(const std::vector<Vec3<double>>& poses, std::uint32_t set, double to_norm,
                      double penalty) {
  AlgebraicFit<double> fit;
  int left = 0;
  for (std::size_t j = 0; j < poses.size(); ++j) {
    if (set & (1u << j)) ++left;
    else fit.add(poses[j]);
  }
  AlgebraicVector<double> x;
  if (fit.solve(x) != Status::kOk) return HUGE_VAL;
  return fit.minimum() * to_norm + left * penalty;
}

// The identifiability margin of the true set `truth_set` (see OutlierTrial::margin_sigma).
double identifiability_margin(const std::vector<Vec3<double>>& poses, std::uint32_t truth_set,
                              double to_norm, double penalty, double noise) {
  const std::size_t n = poses.size();
  const double truth = leave_out_cost(poses, truth_set, to_norm, penalty);
  double rival = HUGE_VAL;
  auto consider = [&](std::uint32_t set) {
    if (set != truth_set) rival = std::min(rival, leave_out_cost(poses, set, to_norm, penalty));
  };
  consider(0);
  for (std::size_t i = 0; i < n && n >= kMinPoses + 2; ++i) {
    consider(1u << i);
    for (std::size_t j = i + 1; j < n && n >= kMinPoses + 3; ++j) consider((1u << i) | (1u << j));
  }
  const double gap = rival - truth;
  return (gap < 0 ? -std::sqrt(-gap) : std::sqrt(gap)) / noise;
}

OutlierTrial run_outlier_trial(std::uint64_t seed) {
  std::mt19937_64 rng(derive_seed(seed, 7));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const NominalSensor<double> nominal = table2_nominal();
  RandomSensorBounds bounds;
  const RandomSensor sensor = random_sensor(nominal, bounds, rng);
  const double noise = 20e-6 + 180e-6 * unit(rng);
  const std::size_t poses = 12 + static_cast<std::size_t>(unit(rng) * 13.0) % 13;
  const bool corrupt = unit(rng) < 0.8;
  const std::size_t outliers = corrupt ? (unit(rng) < 0.5 ? 1 : 2) : 0;
  std::vector<Vec3<double>> up;
  for (const Vec3<double>& u : twelve_position_schedule<double>()) up.push_back(u);
  while (up.size() < poses) {
    up.push_back(Vec3<double>(normal(rng), normal(rng), normal(rng)).normalized());
  }
  std::uint32_t corrupted = 0;
  double smallest_error = 1.0;
  while (static_cast<std::size_t>(__builtin_popcount(corrupted)) < outliers) {
    corrupted |= 1u << (static_cast<std::size_t>(unit(rng) * static_cast<double>(poses)) % poses);
  }
  std::vector<Vec3<double>> counts;
  std::vector<Vec3<double>> noise_free_counts;
  // The counts of pose j measured with norm `norm` and norm noise drawn from `source`.
  auto measure = [&](std::size_t j, double norm, std::mt19937_64& source) {
    return predict(sensor.truth, Vec3<double>(up[j] * (norm + noise * normal(source))));
  };
  std::vector<Vec3<double>> clean_normalised;
  for (std::size_t j = 0; j < poses; ++j) {
    double norm = nominal.gravity;
    if (corrupted & (1u << j)) {
      const double error = 5e-3 + 45e-3 * unit(rng);
      smallest_error = std::min(smallest_error, error);
      norm *= 1.0 + (unit(rng) < 0.5 ? -1 : 1) * error;
    }
    // The pose's noise as a norm error of sigma `noise` plus isotropic per-axis noise.
    counts.push_back(measure(j, norm, rng));
    noise_free_counts.push_back(predict(sensor.truth, Vec3<double>(up[j] * norm)));
  }
  OutlierTrial t;
  t.corrupted = outliers > 0;
  t.poses = poses;
  t.outliers = outliers;
  t.smallest_error = smallest_error;
  CalibrationProblem<double> problem;
  if (problem.set({counts.data(), counts.size()}, nominal) != Status::kOk) return t;
  const std::uint32_t calibrator_seed = static_cast<std::uint32_t>(rng());
  // The bound of the clean poses: sigma^2 I^-1 at the truth over the poses not corrupted.
  InverseModel<double> truth_inverse;
  if (to_inverse(sensor.truth, truth_inverse) != Status::kOk) return t;
  InverseModel<double> truth_canonical;
  if (canonicalise(truth_inverse, truth_canonical) != Status::kOk) return t;
  const NormalisedModel<double> truth = problem.to_normalised(truth_canonical);
  for (std::size_t j = 0; j < poses; ++j) {
    if (!(corrupted & (1u << j))) clean_normalised.push_back(problem.normalised_pose(j));
  }
  Information<double> info = information_matrix<double>(
      {clean_normalised.data(), clean_normalised.size()}, truth, nominal.gravity);
  if (!cholesky<double, 9>(info)) return t;
  const Vec<double, 9> sigma =
      (noise * noise * cholesky_inverse<double, 9>(info).diagonal()).cwiseSqrt();
  double want[9];
  pack(Parameterization::kGaugeFixed9, truth, want);
  CalibrationProblem<double> noise_free;
  if (t.corrupted && noise_free.set({noise_free_counts.data(), noise_free_counts.size()},
                                    nominal) == Status::kOk) {
    std::vector<Vec3<double>> normalised(noise_free.normalised_poses().begin(),
                                         noise_free.normalised_poses().end());
    // Norm residual r = -d e / (2 g) of the algebraic one e.
    const double g = nominal.gravity;
    const double d = g * g - truth.f0.squaredNorm();
    const double scale = CalibratorConfig<double>{}.robust_scale;
    t.margin_sigma =
        identifiability_margin(normalised, corrupted, d * d / (4 * g * g), scale * scale, noise);
  }
  auto calibrator = std::make_unique<Calibrator<double>>();
  // One robust fit; false when it gave no model.
  auto fit_problem = [&](const CalibrationProblem<double>& poses_given, bool exact,
                         std::uint32_t outlying, bool& named, bool& within) {
    CalibratorConfig<double> config;
    config.robust = true;
    config.robust_exact = exact;
    if (calibrator->start(poses_given, config, calibrator_seed) != Status::kOk) return false;
    calibrator->run();
    if (calibrator->phase() != CalibrationPhase::kDone) return false;
    const CalibrationResult<double>& result = calibrator->result();
    named = (result.rejected_poses & outlying) == outlying;
    double got[9];
    pack(Parameterization::kGaugeFixed9, result.normalised, got);
    within = true;
    for (int k = 0; k < 9; ++k) within = within && std::abs(got[k] - want[k]) <= 4 * sigma(k);
    return true;
  };
  auto fit = [&](bool exact, bool& named, bool& within) {
    return fit_problem(problem, exact, corrupted, named, within);
  };
  bool swarm_only_ok = fit(false, t.swarm_only_named, t.swarm_only_within);
  t.swarm_only_named = swarm_only_ok && t.swarm_only_named;
  t.swarm_only_within = swarm_only_ok && t.swarm_only_within;
  t.ok = fit(true, t.named, t.within_4_sigma);
  if (!t.ok) {
    t.named = t.within_4_sigma = false;
    return t;
  }
  const CalibrationResult<double>& result = calibrator->result();
  t.certified = result.certificate.certified;
  t.wrongly_rejected = (result.rejected_poses & ~corrupted) != 0;
  t.exact_named = result.exact_rejected_poses == corrupted;
  t.ambiguous = result.ambiguous();
  // The guided flow: ask again for the rejected and ambiguous poses (application.cpp).
  std::mt19937_64 reask_rng(derive_seed(seed, 8));
  std::uint32_t outlying = corrupted;  // corrupted poses not measured again yet
  std::uint32_t ask = result.rejected_poses | result.ambiguous_poses;
  t.guided_ok = true;
  t.guided_named = t.named;
  t.guided_within = t.within_4_sigma;
  t.guided_wrongly_rejected = t.wrongly_rejected;
  CalibrationProblem<double> again;
  const std::uint8_t rounds = firmware::AppConfig<double>{}.guided_reasks;
  while (ask != 0 && t.reask_rounds < rounds) {
    ++t.reask_rounds;
    t.asked_again = true;
    for (std::size_t j = 0; j < poses; ++j) {
      if (!(ask & (1u << j))) continue;
      counts[j] = measure(j, nominal.gravity, reask_rng);
      outlying &= ~(1u << j);
      ++t.reasked_poses;
    }
    t.guided_ok = again.set({counts.data(), counts.size()}, nominal) == Status::kOk &&
                  fit_problem(again, true, outlying, t.guided_named, t.guided_within);
    if (!t.guided_ok) break;
    const CalibrationResult<double>& next = calibrator->result();
    t.guided_wrongly_rejected = (next.rejected_poses & ~outlying) != 0;
    ask = next.rejected_poses | next.ambiguous_poses;
  }
  if (!t.guided_ok) t.guided_named = t.guided_within = false;
  return t;
}

}  // namespace

int run_outlier_montecarlo(const MonteCarloOptions& options, std::ostream& out) {
  std::uint64_t corrupted = 0, clean = 0, ok = 0, within = 0, named = 0, wrong = 0, certified = 0;
  std::uint64_t within_clean = 0, exact_named = 0, swarm_named = 0, swarm_within = 0;
  // The guided flow (rejected and ambiguous poses measured again).
  std::uint64_t ambiguous = 0, clean_ambiguous = 0, guided_named = 0, guided_within = 0,
                clean_asked = 0, clean_guided_wrong = 0, clean_guided_within = 0, reasked_poses = 0,
                reask_rounds = 0, corrupted_reasked_poses = 0, tied_guided_named = 0;
  // Corrupted trials by identifiability margin: tied (another set explains the noise-free
  // poses as well: < 0.01 sigma), below kMargin sigma, and identifiable (>= kMargin sigma).
  constexpr double kMargin = 8.0;
  std::uint64_t tied = 0, weak = 0, weak_named = 0, identifiable = 0, identifiable_named = 0,
                identifiable_within = 0;
  // The corrupted trials by class: [one or two outliers][12-15 or 16-24 poses].
  std::uint64_t class_trials[2][2] = {}, class_named[2][2] = {}, class_within[2][2] = {};
  for (std::uint64_t i = 0; i < options.trials; ++i) {
    const OutlierTrial t = run_outlier_trial(options.seed + i);
    if (t.corrupted) {
      const std::size_t a = t.outliers - 1, b = t.poses >= 16 ? 1 : 0;
      ++class_trials[a][b];
      class_named[a][b] += t.named;
      class_within[a][b] += t.within_4_sigma;
      if (!t.guided_named && std::getenv("PSOCAL_OUTLIER_TRACE"))
        std::fprintf(stderr,
                     "guided miss: trial %llu poses %zu outliers %zu smallest %.4f margin %.2f "
                     "ambiguous %d rounds %u model %d\n",
                     (unsigned long long)i, t.poses, t.outliers, t.smallest_error, t.margin_sigma,
                     t.ambiguous, t.reask_rounds, t.ok);
      if (!t.named && std::getenv("PSOCAL_OUTLIER_TRACE"))
        std::fprintf(
            stderr,
            "trial %llu poses %zu outliers %zu smallest %.4f within %d margin %.2f exact %d\n",
            (unsigned long long)i, t.poses, t.outliers, t.smallest_error, t.within_4_sigma,
            t.margin_sigma, t.exact_named);
    }
    ok += t.ok;
    certified += t.certified;
    reasked_poses += t.reasked_poses;
    reask_rounds += t.reask_rounds;
    if (t.corrupted) {
      ++corrupted;
      ambiguous += t.ambiguous;
      guided_named += t.guided_named;
      guided_within += t.guided_within;
      corrupted_reasked_poses += t.reasked_poses;
      within += t.within_4_sigma;
      named += t.named;
      exact_named += t.exact_named;
      swarm_named += t.swarm_only_named;
      swarm_within += t.swarm_only_within;
      if (t.margin_sigma >= kMargin) {
        ++identifiable;
        identifiable_named += t.named;
        identifiable_within += t.within_4_sigma;
      } else if (t.margin_sigma < 0.01) {
        ++tied;
        tied_guided_named += t.guided_named;
      } else {
        ++weak;
        weak_named += t.named;
      }
    } else {
      ++clean;
      within_clean += t.within_4_sigma;
      wrong += t.wrongly_rejected;
      clean_ambiguous += t.ambiguous;
      clean_asked += t.asked_again;
      clean_guided_wrong += t.guided_wrongly_rejected;
      clean_guided_within += t.guided_within;
    }
  }
  auto mean = [](std::uint64_t a, std::uint64_t b) {
    return b ? static_cast<double>(a) / static_cast<double>(b) : 0.0;
  };
  auto pct = [](std::uint64_t a, std::uint64_t b) {
    return b ? 100.0 * static_cast<double>(a) / static_cast<double>(b) : 0.0;
  };
  if (options.json) {
    Json j = Json::object();
    j["trials"] = options.trials;
    j["seed"] = options.seed;
    j["corrupted_trials"] = corrupted;
    j["clean_trials"] = clean;
    j["within_4_sigma_rate"] = pct(within, corrupted) / 100.0;
    j["corrupted_named_rate"] = pct(named, corrupted) / 100.0;
    j["exact_search_named_rate"] = pct(exact_named, corrupted) / 100.0;
    j["swarm_from_least_squares_named_rate"] = pct(swarm_named, corrupted) / 100.0;
    j["swarm_from_least_squares_within_4_sigma_rate"] = pct(swarm_within, corrupted) / 100.0;
    j["identifiable_trials"] = identifiable;
    j["identifiable_named_rate"] = pct(identifiable_named, identifiable) / 100.0;
    j["identifiable_within_4_sigma_rate"] = pct(identifiable_within, identifiable) / 100.0;
    j["unidentifiable_trials"] = tied;
    j["weakly_identifiable_trials"] = weak;
    j["clean_within_4_sigma_rate"] = pct(within_clean, clean) / 100.0;
    j["clean_wrongly_rejected_rate"] = pct(wrong, clean) / 100.0;
    j["certified_rate"] = pct(certified, options.trials) / 100.0;
    j["model_rate"] = pct(ok, options.trials) / 100.0;
    j["ambiguous_rate"] = pct(ambiguous, corrupted) / 100.0;
    j["clean_ambiguous_rate"] = pct(clean_ambiguous, clean) / 100.0;
    Json guided = Json::object();
    guided["reasks"] = firmware::AppConfig<double>{}.guided_reasks;
    guided["corrupted_named_rate"] = pct(guided_named, corrupted) / 100.0;
    guided["within_4_sigma_rate"] = pct(guided_within, corrupted) / 100.0;
    guided["unidentifiable_named_rate"] = pct(tied_guided_named, tied) / 100.0;
    guided["poses_asked_again_per_trial"] = mean(reasked_poses, options.trials);
    guided["poses_asked_again_per_corrupted_trial"] = mean(corrupted_reasked_poses, corrupted);
    guided["rounds_per_trial"] = mean(reask_rounds, options.trials);
    guided["clean_asked_again_rate"] = pct(clean_asked, clean) / 100.0;
    guided["clean_wrongly_rejected_rate"] = pct(clean_guided_wrong, clean) / 100.0;
    guided["clean_within_4_sigma_rate"] = pct(clean_guided_within, clean) / 100.0;
    j["guided"] = guided;
    out << j.dump(2) << "\n";
    return 0;
  }
  char line[400];
  out << options.trials << " robust fits (random sensors, 12-24 poses, noise 20-200 micro-g; "
      << "4 in 5 trials with 1 or 2 poses off by 5-50 mg), seed " << options.seed << "\n";
  std::snprintf(line, sizeof line,
                "corrupted trials %llu: every parameter within 4 sigma (clean-pose bound) %.2f%%, "
                "corrupted poses named %.2f%%\n",
                static_cast<unsigned long long>(corrupted), pct(within, corrupted),
                pct(named, corrupted));
  out << line;
  std::snprintf(line, sizeof line,
                "  the exact search alone names exactly the corrupted poses in %.2f%%; the swarm "
                "seeded with the least-squares result alone: named %.2f%%, within 4 sigma %.2f%%\n",
                pct(exact_named, corrupted), pct(swarm_named, corrupted),
                pct(swarm_within, corrupted));
  out << line;
  std::snprintf(line, sizeof line,
                "  identifiable (noise-free margin >= %.0f sigma): %llu trials, named %.2f%%, "
                "within 4 sigma %.2f%%\n",
                kMargin, static_cast<unsigned long long>(identifiable),
                pct(identifiable_named, identifiable), pct(identifiable_within, identifiable));
  out << line;
  std::snprintf(line, sizeof line,
                "  not identifiable (another set explains the noise-free poses as well or better): "
                "%llu trials; margin 0.01-%.0f sigma: %llu trials, named %.2f%%\n",
                static_cast<unsigned long long>(tied), kMargin,
                static_cast<unsigned long long>(weak), pct(weak_named, weak));
  out << line;
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) {
      std::snprintf(
          line, sizeof line,
          "  %d corrupted, %s poses: %llu trials, named %.2f%%, within 4 sigma %.2f%%\n", a + 1,
          b ? "16-24" : "12-15", static_cast<unsigned long long>(class_trials[a][b]),
          pct(class_named[a][b], class_trials[a][b]), pct(class_within[a][b], class_trials[a][b]));
      out << line;
    }
  }
  std::snprintf(line, sizeof line,
                "clean trials %llu: within 4 sigma %.2f%%, a clean pose wrongly rejected %.2f%%\n",
                static_cast<unsigned long long>(clean), pct(within_clean, clean),
                pct(wrong, clean));
  out << line;
  std::snprintf(line, sizeof line, "model %.2f%%, certified on the kept poses %.2f%%\n",
                pct(ok, options.trials), pct(certified, options.trials));
  out << line;
  std::snprintf(line, sizeof line,
                "ambiguous verdict: corrupted trials %.2f%%, clean trials %.2f%%\n",
                pct(ambiguous, corrupted), pct(clean_ambiguous, clean));
  out << line;
  std::snprintf(line, sizeof line,
                "guided (rejected and ambiguous poses measured again, clean, up to %u rounds): "
                "corrupted poses named or measured again %.2f%%, within 4 sigma %.2f%%; not "
                "identifiable: named %.2f%%\n",
                static_cast<unsigned>(firmware::AppConfig<double>{}.guided_reasks),
                pct(guided_named, corrupted), pct(guided_within, corrupted),
                pct(tied_guided_named, tied));
  out << line;
  std::snprintf(line, sizeof line,
                "  poses measured again per trial %.3f (per corrupted trial %.3f), rounds per "
                "trial %.3f; clean trials: asked again %.2f%%, a pose wrongly rejected at the end "
                "%.2f%%, within 4 sigma %.2f%%\n",
                mean(reasked_poses, options.trials), mean(corrupted_reasked_poses, corrupted),
                mean(reask_rounds, options.trials), pct(clean_asked, clean),
                pct(clean_guided_wrong, clean), pct(clean_guided_within, clean));
  out << line;
  return 0;
}

}  // namespace psocal::sim::tool
