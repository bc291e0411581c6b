#include "psocal/quality.hpp"
#include "psocal/gauge.hpp"
#include "psocal/schedule.hpp"

#include "psocal/sim/table2.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <random>
#include <vector>

namespace psocal {
namespace {

constexpr double kScale = 5.6e5;

NominalSensor<double> nominal() {
  NominalSensor<double> n;
  n.scale.setConstant(kScale);
  return n;
}

std::vector<Vec3<double>> noisy_poses(const ForwardModel<double>& truth,
                                      const std::vector<Vec3<double>>& ups, double sigma_counts,
                                      std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, sigma_counts);
  std::vector<Vec3<double>> poses;
  for (const auto& u : ups) {
    poses.push_back(predict(truth, Vec3<double>(u.normalized())) +
                    Vec3<double>(noise(rng), noise(rng), noise(rng)));
  }
  return poses;
}

std::vector<Vec3<double>> schedule_times(int repeats) {
  std::vector<Vec3<double>> ups;
  const auto s = twelve_position_schedule<double>();
  for (int r = 0; r < repeats; ++r) ups.insert(ups.end(), s.begin(), s.end());
  return ups;
}

struct Solved {
  CalibrationProblem<double> problem;
  Calibrator<double> calibrator;
  QualityReport<double> quality;
};

void solve(const std::vector<Vec3<double>>& poses, const NominalSensor<double>& nom, Solved& out,
           std::uint32_t seed = 1) {
  ASSERT_EQ(out.problem.set({poses.data(), poses.size()}, nom), Status::kOk);
  ASSERT_EQ(out.calibrator.start(out.problem, CalibratorConfig<double>{}, seed), Status::kOk);
  ASSERT_EQ(out.calibrator.run(), Status::kOk);
  ASSERT_EQ(assess(out.problem, out.calibrator.result(), QualityConfig<double>{}, out.quality),
            Status::kOk);
}

// The reported 1-sigma must be the real scatter: over many noisy repetitions, the empirical
// standard deviation of each canonical parameter matches the mean reported sigma, and the
// total error matches the Cramer-Rao bound computed independently at the truth.
TEST(QualityHeavy, UncertaintyIsCalibratedAndErrorsReachTheCramerRaoBound) {
  const ForwardModel<double> truth = sim::table2_truth();
  InverseModel<double> canonical_truth;
  ASSERT_EQ(to_inverse(truth, canonical_truth), Status::kOk);
  ASSERT_EQ(canonicalise(canonical_truth, canonical_truth), Status::kOk);
  const double sigma_g = 200e-6;
  const auto ups = schedule_times(2);  // 24 poses: 15 degrees of freedom for the residual
  std::mt19937_64 rng(2024);
  const int trials = 1000;
  Vec<double, 9> sum = Vec<double, 9>::Zero(), sum_sq = sum, reported_var = sum;
  double squared_error = 0, bound = 0;
  auto solved = std::make_unique<Solved>();
  for (int t = 0; t < trials; ++t) {
    const auto poses = noisy_poses(truth, ups, sigma_g * kScale, rng);
    solve(poses, nominal(), *solved, static_cast<std::uint32_t>(t));
    const NormalisedModel<double> true_n = solved->problem.to_normalised(canonical_truth);
    double truth_theta[kMaxDimension], estimate[kMaxDimension];
    pack(Parameterization::kGaugeFixed9, true_n, truth_theta);
    pack(Parameterization::kGaugeFixed9, solved->calibrator.result().normalised, estimate);
    const FisherReport<double> fisher =
        fisher_information(solved->problem.normalised_poses(), true_n, 1.0);
    const Information<double> crb = sigma_g * sigma_g * fisher.information.inverse();
    for (int k = 0; k < 9; ++k) {
      const double e = estimate[k] - truth_theta[k];
      sum(k) += e;
      sum_sq(k) += e * e;
      reported_var(k) += std::pow(solved->quality.sigma_normalised(k), 2);
      squared_error += e * e;
      bound += crb(k, k);
    }
  }
  for (int k = 0; k < 9; ++k) {
    const double mean = sum(k) / trials;
    const double empirical = std::sqrt(sum_sq(k) / trials - mean * mean);
    const double reported = std::sqrt(reported_var(k) / trials);
    EXPECT_NEAR(empirical / reported, 1.0, 0.10) << "parameter " << k;
  }
  EXPECT_NEAR(std::sqrt(squared_error / bound), 1.0, 0.10);
}

TEST(Quality, CleanCalibrationPasses) {
  std::mt19937_64 rng(5);
  Solved s;
  solve(noisy_poses(sim::table2_truth(), schedule_times(1), 100e-6 * kScale, rng), nominal(), s);
  EXPECT_TRUE(s.quality.pass()) << verdict_name(s.quality.failures);
  EXPECT_GT(s.quality.residual_rms_ug, 5.0);
  EXPECT_LT(s.quality.residual_rms_ug, 300.0);
  // Physical sigmas are the normalised ones mapped through the scale: Da's is about
  // sigma(f0) * scale, which at 100 micro-g noise is tens of counts per second.
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(s.quality.sigma_forward.Da(i), 1.0);
    EXPECT_LT(s.quality.sigma_forward.Da(i), 500.0);
    EXPECT_GT(s.quality.sigma_forward.Ka(i, i), 1.0);
  }
  EXPECT_EQ(s.quality.sigma_forward.Ka(2, 0), 0.0);  // zero by construction, no uncertainty
}

TEST(Quality, APoseTakenWhileMovingFailsTheResidualCheck) {
  std::mt19937_64 rng(6);
  auto poses = noisy_poses(sim::table2_truth(), schedule_times(1), 50e-6 * kScale, rng);
  poses[7] *= 1.03;  // 3 % extra specific force: the unit was not at rest
  Solved s;
  solve(poses, nominal(), s);
  EXPECT_TRUE(s.quality.failures & kResidualTooHigh) << verdict_name(s.quality.failures);
}

TEST(Quality, AClusteredPoseSetIsPoorlyConditioned) {
  // Twelve poses within about 35 degrees of z up, on three cones (two cones alone would be
  // exactly degenerate: a pencil of quadrics passes through two circles).
  std::vector<Vec3<double>> ups;
  for (int i = 0; i < 12; ++i) {
    const double a = i * 2.399963229728653;
    const double tilt = 0.2 + 0.2 * (i % 3);
    ups.emplace_back(std::sin(tilt) * std::cos(a), std::sin(tilt) * std::sin(a), std::cos(tilt));
  }
  std::mt19937_64 rng(7);
  Solved s;
  solve(noisy_poses(sim::table2_truth(), ups, 0.0, rng), nominal(), s);
  EXPECT_TRUE(s.quality.failures & kPoorlyConditioned) << s.quality.condition;
}

TEST(Quality, ABiasBeyondTheDataSheetIsOutOfBounds) {
  ForwardModel<double> biased = sim::table2_truth();
  biased.Da = biased.Ka * Vec3<double>(0.0, 0.15, 0.0);  // 150 mg against a 100 mg bound
  std::mt19937_64 rng(8);
  Solved s;
  solve(noisy_poses(biased, schedule_times(1), 0.0, rng), nominal(), s);
  EXPECT_TRUE(s.quality.failures & kParameterOutOfBounds) << verdict_name(s.quality.failures);
}

TEST(Quality, TooFewPosesForAResidualCheck) {
  std::mt19937_64 rng(9);
  auto ups = schedule_times(1);
  ups.resize(11);
  Solved s;
  solve(noisy_poses(sim::table2_truth(), ups, 20e-6 * kScale, rng), nominal(), s);
  EXPECT_TRUE(s.quality.failures & kTooFewPosesForQuality);
  EXPECT_STREQ(verdict_name(s.quality.failures), "too_few_poses");
}

TEST(Quality, RefusesAFailedResult) {
  CalibrationProblem<double> problem;
  CalibrationResult<double> failed;
  QualityReport<double> report;
  EXPECT_EQ(assess(problem, failed, QualityConfig<double>{}, report), Status::kBadState);
  QualityConfig<double> bad;
  bad.min_poses = 9;
  EXPECT_EQ(assess(problem, failed, bad, report), Status::kInvalidArgument);
}

}  // namespace
}  // namespace psocal
