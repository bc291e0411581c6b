// psocal-sim montecarlo --outliers: the robust fit against one or two corrupted poses.
//
// Each trial: a random sensor (random_sensor's bounds, noise 20-200 micro-g per pose norm),
// 12 to 24 poses (the schedule's twelve, then uniform random directions), and in four trials
// of five one or two poses whose specific force is scaled by 1 +- (5..50 mg): the norm error a
// steady acceleration along gravity makes, which no static detector sees. The fifth is clean.
#include "commands.hpp"
#include "json_models.hpp"

#include "psocal/calibrator.hpp"
#include "psocal/gauge.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/random_sensor.hpp"
#include "psocal/sim/seeding.hpp"
#include "psocal/sim/table2.hpp"
#include "psocal/small_linalg.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

namespace psocal::sim::tool {
namespace {

struct OutlierTrial {
  bool corrupted = false;   // one or two poses corrupted
  bool ok = false;          // the calibrator gave a model
  bool within_4_sigma = false;
  bool named = false;       // every corrupted pose rejected
  bool wrongly_rejected = false;  // a clean pose rejected
  bool certified = false;
};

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
  while (static_cast<std::size_t>(__builtin_popcount(corrupted)) < outliers) {
    corrupted |= 1u << (static_cast<std::size_t>(unit(rng) * static_cast<double>(poses)) % poses);
  }
  std::vector<Vec3<double>> counts;
  std::vector<Vec3<double>> clean_normalised;
  for (std::size_t j = 0; j < poses; ++j) {
    double norm = nominal.gravity;
    if (corrupted & (1u << j)) norm *= 1.0 + (unit(rng) < 0.5 ? -1 : 1) * (5e-3 + 45e-3 * unit(rng));
    // The pose's noise as a norm error of sigma `noise` plus isotropic per-axis noise.
    const Vec3<double> f = up[j] * (norm + noise * normal(rng));
    counts.push_back(predict(sensor.truth, f));
  }
  OutlierTrial t;
  t.corrupted = outliers > 0;
  CalibrationProblem<double> problem;
  if (problem.set({counts.data(), counts.size()}, nominal) != Status::kOk) return t;
  auto calibrator = std::make_unique<Calibrator<double>>();
  CalibratorConfig<double> config;
  config.robust = true;
  if (calibrator->start(problem, config, static_cast<std::uint32_t>(rng())) != Status::kOk) return t;
  calibrator->run();
  const CalibrationResult<double>& result = calibrator->result();
  t.ok = calibrator->phase() == CalibrationPhase::kDone;
  if (!t.ok) return t;
  t.certified = result.certificate.certified;
  t.named = (result.rejected_poses & corrupted) == corrupted;
  t.wrongly_rejected = (result.rejected_poses & ~corrupted) != 0;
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
  const Vec<double, 9> sigma = (noise * noise * cholesky_inverse<double, 9>(info).diagonal()).cwiseSqrt();
  double got[9];
  double want[9];
  pack(Parameterization::kGaugeFixed9, result.normalised, got);
  pack(Parameterization::kGaugeFixed9, truth, want);
  t.within_4_sigma = true;
  for (int k = 0; k < 9; ++k) t.within_4_sigma = t.within_4_sigma && std::abs(got[k] - want[k]) <= 4 * sigma(k);
  return t;
}

}  // namespace

int run_outlier_montecarlo(const MonteCarloOptions& options, std::ostream& out) {
  std::uint64_t corrupted = 0, clean = 0, ok = 0, within = 0, named = 0, wrong = 0, certified = 0;
  std::uint64_t within_clean = 0;
  for (std::uint64_t i = 0; i < options.trials; ++i) {
    const OutlierTrial t = run_outlier_trial(options.seed + i);
    ok += t.ok;
    certified += t.certified;
    if (t.corrupted) {
      ++corrupted;
      within += t.within_4_sigma;
      named += t.named;
    } else {
      ++clean;
      within_clean += t.within_4_sigma;
      wrong += t.wrongly_rejected;
    }
  }
  auto pct = [](std::uint64_t a, std::uint64_t b) { return b ? 100.0 * static_cast<double>(a) / static_cast<double>(b) : 0.0; };
  if (options.json) {
    Json j = Json::object();
    j["trials"] = options.trials;
    j["seed"] = options.seed;
    j["corrupted_trials"] = corrupted;
    j["clean_trials"] = clean;
    j["within_4_sigma_rate"] = pct(within, corrupted) / 100.0;
    j["corrupted_named_rate"] = pct(named, corrupted) / 100.0;
    j["clean_within_4_sigma_rate"] = pct(within_clean, clean) / 100.0;
    j["clean_wrongly_rejected_rate"] = pct(wrong, clean) / 100.0;
    j["certified_rate"] = pct(certified, options.trials) / 100.0;
    j["model_rate"] = pct(ok, options.trials) / 100.0;
    out << j.dump(2) << "\n";
    return 0;
  }
  char line[200];
  out << options.trials << " robust fits (random sensors, 12-24 poses, noise 20-200 micro-g; "
      << "4 in 5 trials with 1 or 2 poses off by 5-50 mg), seed " << options.seed << "\n";
  std::snprintf(line, sizeof line, "corrupted trials %llu: every parameter within 4 sigma (clean-pose bound) %.2f%%, corrupted poses named %.2f%%\n",
                static_cast<unsigned long long>(corrupted), pct(within, corrupted), pct(named, corrupted));
  out << line;
  std::snprintf(line, sizeof line, "clean trials %llu: within 4 sigma %.2f%%, a clean pose wrongly rejected %.2f%%\n",
                static_cast<unsigned long long>(clean), pct(within_clean, clean), pct(wrong, clean));
  out << line;
  std::snprintf(line, sizeof line, "model %.2f%%, certified on the kept poses %.2f%%\n", pct(ok, options.trials), pct(certified, options.trials));
  out << line;
  return 0;
}

}  // namespace psocal::sim::tool
