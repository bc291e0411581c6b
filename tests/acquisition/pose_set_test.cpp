#include "psocal/pose_set.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace psocal {
namespace {

PoseSetConfig<double> unit_config() {
  PoseSetConfig<double> c;
  c.scale = Vec3<double>::Ones();
  c.zero_g = Vec3<double>::Zero();
  return c;
}

PoseObservation<double> ideal(const Vec3<double>& up, double standard_error = 1e-4) {
  PoseObservation<double> p;
  p.mean = up.normalized();
  p.standard_error = Vec3<double>::Constant(standard_error);
  p.duration_s = 5.0;
  p.samples = 500;
  return p;
}

TEST(PoseSet, WhichPoseNextWalksThroughAllTwelve) {
  PoseSet<double> set;
  ASSERT_EQ(set.configure(unit_config()), Status::kOk);
  const auto schedule = twelve_position_schedule<double>();
  std::set<std::size_t> asked;
  for (int round = 0; round < 12; ++round) {
    EXPECT_FALSE(set.sufficient());
    const std::size_t next = set.next_pose();
    ASSERT_LT(next, kSchedulePoses);
    EXPECT_FALSE((set.coverage() >> next) & 1u) << "asked again for pose " << next;
    asked.insert(next);
    ASSERT_EQ(set.add(ideal(schedule[next])), Status::kOk);
  }
  EXPECT_EQ(asked.size(), 12u);
  EXPECT_EQ(set.covered_count(), 12u);
  EXPECT_TRUE(set.sufficient());
}

TEST(PoseSet, ANearDuplicateKeepsTheMorePrecisePose) {
  PoseSet<double> set;
  ASSERT_EQ(set.configure(unit_config()), Status::kOk);
  PoseAdded what{};
  ASSERT_EQ(set.add(ideal({0, 0, 1}, 2e-4), &what), Status::kOk);
  EXPECT_EQ(what, PoseAdded::kAdded);
  // Two degrees away: the same pose taken again, more precisely.
  const Vec3<double> tilted(std::sin(0.035), 0, std::cos(0.035));
  ASSERT_EQ(set.add(ideal(tilted, 1e-4), &what), Status::kOk);
  EXPECT_EQ(what, PoseAdded::kReplaced);
  EXPECT_EQ(set.size(), 1u);
  EXPECT_NEAR(set.pose(0).mean(0), tilted(0), 1e-12);
  ASSERT_EQ(set.add(ideal({0, 0, 1}, 5e-4), &what), Status::kOk);
  EXPECT_EQ(what, PoseAdded::kKeptExisting);
  EXPECT_EQ(set.size(), 1u);
  EXPECT_NEAR(set.pose(0).mean(0), tilted(0), 1e-12);
}

TEST(PoseSet, FullSetRefusesNewDirectionsAndKeepsItsPoses) {
  PoseSet<double> set;
  ASSERT_EQ(set.configure(unit_config()), Status::kOk);
  // Fibonacci sphere: 40 directions, neighbours about 30 degrees apart.
  const int n = 40;
  int added = 0;
  Status last = Status::kOk;
  for (int i = 0; i < n && last == Status::kOk; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt(1 - z * z);
    const double phi = i * 2.399963229728653;
    last = set.add(ideal({r * std::cos(phi), r * std::sin(phi), z}));
    if (last == Status::kOk) ++added;
  }
  EXPECT_EQ(last, Status::kCapacityExceeded);
  EXPECT_EQ(added, static_cast<int>(kMaxPoses));
  EXPECT_EQ(set.size(), kMaxPoses);
}

TEST(PoseSet, RefusesBadPosesAndConfiguration) {
  PoseSet<double> set;
  ASSERT_EQ(set.configure(unit_config()), Status::kOk);
  PoseObservation<double> nan_pose = ideal({0, 0, 1});
  nan_pose.mean(1) = std::nan("");
  EXPECT_EQ(set.add(nan_pose), Status::kNonFiniteInput);
  PoseObservation<double> zero = ideal({0, 0, 1});
  zero.mean.setZero();
  EXPECT_EQ(set.add(zero), Status::kZeroNorm);
  EXPECT_EQ(set.size(), 0u);
  PoseSetConfig<double> c = unit_config();
  c.min_poses = 3;
  EXPECT_EQ(set.configure(c), Status::kInvalidArgument);
  c = unit_config();
  c.scale(2) = -1;
  EXPECT_EQ(set.configure(c), Status::kZeroNorm);
}

}  // namespace
}  // namespace psocal
