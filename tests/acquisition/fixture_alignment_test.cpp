#include "psocal/fixture_alignment.hpp"
#include "psocal/schedule.hpp"

#include "psocal/sim/table2.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <memory>
#include <random>
#include <vector>

namespace psocal {
namespace {

struct AlignedRun {
  CalibrationProblem<double> problem;
  Calibrator<double> calibrator;
  QualityReport<double> quality;
  FixtureAlignment<double> alignment;
  std::vector<Vec3<double>> fixture_up;
};

// Poses on a fixture whose orientations are off by `fixture_sigma` per axis, counts noisy.
Status calibrate_on_fixture(double fixture_sigma, double noise_g, std::mt19937_64& rng,
                            AlignedRun& run) {
  const ForwardModel<double> truth = sim::table2_truth();
  std::normal_distribution<double> angle(0.0, fixture_sigma);
  std::normal_distribution<double> noise(0.0, noise_g * 5.6e5);
  std::vector<Vec3<double>> poses;
  run.fixture_up.clear();
  const auto schedule = twelve_position_schedule<double>();
  for (int repeat = 0; repeat < 2; ++repeat) {
    for (const auto& u : schedule) {
      const Vec3<double> err(angle(rng), angle(rng), angle(rng));
      const Vec3<double> actual =
          Eigen::AngleAxisd(err.norm(), err.normalized()).toRotationMatrix() * u;
      poses.push_back(predict(truth, actual) + Vec3<double>(noise(rng), noise(rng), noise(rng)));
      run.fixture_up.push_back(u);
    }
  }
  NominalSensor<double> nominal;
  nominal.scale.setConstant(5.6e5);
  Status s = run.problem.set({poses.data(), poses.size()}, nominal);
  if (s != Status::kOk) return s;
  s = run.calibrator.start(run.problem, CalibratorConfig<double>{}, 3);
  if (s != Status::kOk) return s;
  s = run.calibrator.run();
  if (s != Status::kOk) return s;
  s = assess(run.problem, run.calibrator.result(), QualityConfig<double>{}, run.quality);
  if (s != Status::kOk) return s;
  return align_to_fixture(run.problem, run.calibrator.result(), run.quality,
                          {run.fixture_up.data(), run.fixture_up.size()}, fixture_sigma,
                          run.alignment);
}

TEST(FixtureAlignment, RecoversAllTwelveParametersOnAPreciseFixture) {
  std::mt19937_64 rng(11);
  auto run = std::make_unique<AlignedRun>();
  ASSERT_EQ(calibrate_on_fixture(1e-7, 0.0, rng, *run), Status::kOk);
  const ForwardModel<double> truth = sim::table2_truth();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(run->alignment.forward.Ka(i, j), truth.Ka(i, j), 0.2) << i << j;
    }
    EXPECT_NEAR(run->alignment.forward.Da(i), truth.Da(i), 0.5);
  }
  EXPECT_LT(run->alignment.rms_angle_rad, 1e-6);
}

TEST(FixtureAlignment, UncertaintyIncludesTheFixturePrecision) {
  const double fixture_sigma = 0.002;  // about 0.1 degree
  std::mt19937_64 rng(12);
  auto run = std::make_unique<AlignedRun>();
  const int trials = 300;
  const ForwardModel<double> truth = sim::table2_truth();
  double sum_sq = 0.0, reported_sq = 0.0;
  for (int t = 0; t < trials; ++t) {
    ASSERT_EQ(calibrate_on_fixture(fixture_sigma, 50e-6, rng, *run), Status::kOk);
    // A cross-axis entry that only the rotation decides (zero in the canonical form).
    const double e = run->alignment.forward.Ka(2, 0) - truth.Ka(2, 0);
    sum_sq += e * e;
    reported_sq += std::pow(run->alignment.sigma_forward.Ka(2, 0), 2);
  }
  const double ratio = std::sqrt(sum_sq / reported_sq);
  EXPECT_GT(ratio, 0.8);
  EXPECT_LT(ratio, 1.25);
  // The rotation's share dominates: far above what the count noise alone would give.
  EXPECT_GT(std::sqrt(reported_sq / trials), 0.5 * fixture_sigma * 5.6e5 / std::sqrt(12.0));
}

TEST(FixtureAlignment, RefusesMismatchedDirections) {
  std::mt19937_64 rng(13);
  auto run = std::make_unique<AlignedRun>();
  ASSERT_EQ(calibrate_on_fixture(1e-4, 0.0, rng, *run), Status::kOk);
  FixtureAlignment<double> out;
  EXPECT_EQ(align_to_fixture(run->problem, run->calibrator.result(), run->quality,
                             {run->fixture_up.data(), run->fixture_up.size() - 1}, 1e-4, out),
            Status::kInvalidArgument);
  std::vector<Vec3<double>> parallel(run->fixture_up.size(), Vec3<double>(0, 0, 1));
  EXPECT_EQ(align_to_fixture(run->problem, run->calibrator.result(), run->quality,
                             {parallel.data(), parallel.size()}, 1e-4, out),
            Status::kDegeneratePoses);
}

}  // namespace
}  // namespace psocal
