// The exact outlier search: its leave-out costs against refits, the sets it names, and the
// ties the twelve-position schedule leaves (sets no method can tell apart).
#include "psocal/outlier_search.hpp"
#include "psocal/closed_form.hpp"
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
  std::uint32_t ambiguous;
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
  EXPECT_LE(steps, 80);  // two passes of at most 40 bounded steps
  return {s.rejected(), s.cost(), s.solution(), s.ambiguous()};
}

std::vector<Vec3<double>> schedule_directions() {
  std::vector<Vec3<double>> up;
  for (const auto& u : twelve_position_schedule<double>()) up.push_back(u);
  return up;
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
  const std::vector<Vec3<double>> poses =
      poses_along(random_directions(12, random), 0, 1, 0, random);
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

TEST(OutlierSearch, NamesATwinPairAmbiguousAndADistinguishablePoseNot) {
  // Pose 6 is 20 mg off: leaving out 6 or its twin 7 fits equally well, so the verdict names
  // one of them and marks both ambiguous; pose 5 off is told apart from every other set.
  test::TestRandom random(3);
  const std::uint32_t twins = (1u << 6) | (1u << 7);
  for (int trial = 0; trial < 10; ++trial) {
    const Searched got =
        search(poses_along(schedule_directions(), 1u << 6, 1.02, 1e-4, random), 4e-6);
    EXPECT_TRUE(got.rejected == 1u << 6 || got.rejected == 1u << 7) << trial;
    EXPECT_EQ(got.ambiguous, twins) << trial;
    const Searched other =
        search(poses_along(schedule_directions(), 1u << 5, 1.02, 1e-4, random), 4e-6);
    EXPECT_EQ(other.rejected, 1u << 5) << trial;
    EXPECT_EQ(other.ambiguous, 0u) << trial;
  }
}

TEST(OutlierSearch, FloatFindsTheSameAmbiguity) {
  test::TestRandom random(4);
  const std::vector<Vec3<double>> poses =
      poses_along(schedule_directions(), 1u << 8, 0.98, 1e-4, random);
  std::vector<Vec3<float>> narrow;
  for (const auto& n : poses) narrow.push_back(n.cast<float>());
  AlgebraicFit<float> fit;
  for (const auto& n : narrow) fit.add(n);
  AlgebraicVector<float> x;
  ASSERT_EQ(fit.solve(x), Status::kOk);
  OutlierSearch<float> s;
  ASSERT_EQ(s.start({narrow.data(), narrow.size()}, fit, x, 4e-6f), Status::kOk);
  while (s.step()) {
  }
  EXPECT_TRUE(s.rejected() == 1u << 8 || s.rejected() == 1u << 9);
  EXPECT_EQ(s.ambiguous(), (1u << 8) | (1u << 9));
}

TEST(OutlierSearch, CleanPosesAreNotAmbiguous) {
  // Noise of a tenth of a milli-g (norm) against the calibrator's 1 mg scale: a clean set of
  // poses names nothing and leaves nothing in doubt (the target: at most 1 % of clean sets).
  test::TestRandom random(11);
  int ambiguous = 0, rejected = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const std::vector<Vec3<double>> up =
        trial % 2 ? schedule_directions() : random_directions(12 + trial % 13, random);
    const Searched got = search(poses_along(up, 0, 1.0, 1e-4, random), 4e-6);
    ambiguous += got.ambiguous != 0;
    rejected += got.rejected != 0;
  }
  EXPECT_LE(ambiguous, 2);
  EXPECT_LE(rejected, 2);
}

}  // namespace
}  // namespace psocal
