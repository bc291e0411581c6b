// The exact outlier search: its leave-out costs against refits, the sets it names, and the
// ties the twelve-position schedule leaves (sets no method can tell apart).
#include "psocal/closed_form.hpp"
#include "psocal/outlier_search.hpp"
#include "psocal/schedule.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace psocal {
namespace {

// Normalised poses of the calibration K = I + small, f0 small, at norm 1 (scaled by `scale`
// for poses in `corrupted`), in the directions `up`, with norm noise `noise`.
std::vector<Vec3<double>> poses_along(const std::vector<Vec3<double>>& up, std::uint32_t corrupted,
                                      double scale, double noise, test::TestRandom& random) {
  Mat3<double> k = Mat3<double>::Identity();
  k(0, 1) = 0.01;
  k(1, 2) = -0.02;
  k(2, 2) = 1.03;
  const Vec3<double> f0(0.02, -0.01, 0.03);
  std::vector<Vec3<double>> poses;
  for (std::size_t j = 0; j < up.size(); ++j) {
    const double norm = ((corrupted >> j) & 1u ? scale : 1.0) + random.normal(noise);
    poses.push_back(k.inverse() * (norm * up[j] + f0));
  }
  return poses;
}

std::vector<Vec3<double>> random_directions(std::size_t count, test::TestRandom& random) {
  std::vector<Vec3<double>> up;
  for (std::size_t j = 0; j < count; ++j) up.push_back(random.unit_vector());
  return up;
}

// RSS of the fit refitted without `set`.
double refit_minimum(const std::vector<Vec3<double>>& poses, std::uint32_t set) {
  AlgebraicFit<double> fit;
  for (std::size_t j = 0; j < poses.size(); ++j) {
    if (!((set >> j) & 1u)) fit.add(poses[j]);
  }
  return fit.minimum();
}

struct Searched {
  std::uint32_t rejected;
  double cost;
  AlgebraicVector<double> solution;
};

Searched search(const std::vector<Vec3<double>>& poses, double penalty) {
  AlgebraicFit<double> fit;
  for (const auto& n : poses) fit.add(n);
  AlgebraicVector<double> x;
  EXPECT_EQ(fit.solve(x), Status::kOk);
  OutlierSearch<double> s;
  EXPECT_EQ(s.start({poses.data(), poses.size()}, fit, x, penalty), Status::kOk);
  int steps = 0;
  while (s.step()) ++steps;
  EXPECT_LE(steps, 40);
  return {s.rejected(), s.cost(), s.solution()};
}

TEST(OutlierSearch, FindsTheGlobalMinimumOfEveryRefit) {
  test::TestRandom random(5);
  int named = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const std::size_t n = 12 + static_cast<std::size_t>(trial) % 8;
    const std::vector<Vec3<double>> up = random_directions(n, random);
    const std::uint32_t bad = (1u << (trial % n)) | (1u << ((trial + 5) % n));
    const std::vector<Vec3<double>> poses = poses_along(up, bad, 1.02, 1e-4, random);
    const double penalty = 4e-6;  // (2 x 1 mg)^2: the calibrator's penalty at g = 1
    const Searched got = search(poses, penalty);
    named += got.rejected == bad;
    // Every set of at most two poses, refitted from scratch.
    double best = refit_minimum(poses, 0);
    std::uint32_t best_set = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i; j < n; ++j) {
        const std::uint32_t set = (1u << i) | (1u << j);
        const double cost = refit_minimum(poses, set) + (i == j ? 1 : 2) * penalty;
        if (cost < best) best = cost, best_set = set;
      }
    }
    EXPECT_EQ(got.rejected, best_set) << trial;
    EXPECT_NEAR(got.cost, best, 1e-12) << trial;
    AlgebraicFit<double> fit;
    for (std::size_t j = 0; j < n; ++j) {
      if (!((got.rejected >> j) & 1u)) fit.add(poses[j]);
    }
    AlgebraicVector<double> x;
    ASSERT_EQ(fit.solve(x), Status::kOk);
    EXPECT_LT((got.solution - x).norm(), 1e-9 * x.norm()) << trial;
  }
  EXPECT_GE(named, 17);  // random directions: a few sets are not identifiable
}

TEST(OutlierSearch, LeavesCleanPosesInAndNamesOneOutlier) {
  test::TestRandom random(9);
  const std::vector<Vec3<double>> up = random_directions(12, random);
  EXPECT_EQ(search(poses_along(up, 0, 1.0, 2e-4, random), 4e-6).rejected, 0u);
  EXPECT_EQ(search(poses_along(up, 1u << 4, 0.99, 2e-4, random), 4e-6).rejected, 1u << 4);
}

TEST(OutlierSearch, RefusesABadPenaltyOrAPoseCountOtherThanTheFits) {
  test::TestRandom random(2);
  const std::vector<Vec3<double>> poses = poses_along(random_directions(12, random), 0, 1, 0, random);
  AlgebraicFit<double> fit;
  for (const auto& n : poses) fit.add(n);
  AlgebraicVector<double> x;
  ASSERT_EQ(fit.solve(x), Status::kOk);
  OutlierSearch<double> s;
  EXPECT_EQ(s.start({poses.data(), poses.size()}, fit, x, 0.0), Status::kInvalidArgument);
  EXPECT_EQ(s.start({poses.data(), 11}, fit, x, 1e-6), Status::kInvalidArgument);
  EXPECT_FALSE(s.step());
}

TEST(OutlierSearch, TheTwelvePositionScheduleCannotTellPosesSixAndSevenApart) {
  // P12 is seen by poses 6 and 7 alone: an error in either leaves the same residuals, so the
  // fits without pose 6 and without pose 7 are equally good (docs/calibration.md).
  test::TestRandom random(1);
  std::vector<Vec3<double>> up;
  for (const auto& u : twelve_position_schedule<double>()) up.push_back(u);
  const std::vector<Vec3<double>> poses = poses_along(up, 1u << 6, 1.02, 0.0, random);
  EXPECT_NEAR(refit_minimum(poses, 1u << 6), 0.0, 1e-20);
  EXPECT_NEAR(refit_minimum(poses, 1u << 7), 0.0, 1e-20);
  EXPECT_GT(refit_minimum(poses, 1u << 5), 1e-6);
}

}  // namespace
}  // namespace psocal
