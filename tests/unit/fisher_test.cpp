// Fisher information of pose schedules: the seed's section 3 rule, checked numerically.
#include "psocal/fisher.hpp"
#include "psocal/schedule.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace psocal {
namespace {

using Info = Eigen::Matrix<double, 9, 9>;

// At the nominal sensor (K = I, f0 = 0) a pose of up-direction u and gravity g has n = g u and
// f = g u, so r = g - |f| has d r / d K_ab = -u_a g u_b and d r / d f0_a = u_a. Written out here
// in the canonical nine: K11 K12 K13 K22 K23 K33 f0x f0y f0z.
Info reference_information(const std::vector<Eigen::Vector3d>& up, double g) {
  Info info = Info::Zero();
  for (const Eigen::Vector3d& v : up) {
    const Eigen::Vector3d u = v.normalized();
    Eigen::Matrix<double, 9, 1> row;
    row << -g * u(0) * u(0), -g * u(0) * u(1), -g * u(0) * u(2), -g * u(1) * u(1), -g * u(1) * u(2),
        -g * u(2) * u(2), u(0), u(1), u(2);
    info += row * row.transpose();
  }
  return info;
}

std::vector<Eigen::Vector3d> twelve() {
  const auto schedule = twelve_position_schedule<double>();
  return {schedule.begin(), schedule.end()};
}

std::vector<Eigen::Vector3d> axis_only() {
  auto poses = twelve();
  poses.resize(6);  // Table 1 lists the six axis poses first
  return poses;
}

FisherReport<double> score(const std::vector<Eigen::Vector3d>& up, double g = 1.0) {
  return score_schedule(Span<Vec3<double>>{up.data(), up.size()}, g);
}

TEST(Schedule, TwelvePositionsAreSixAxisAndSixDiagonalUnitVectors) {
  const auto poses = twelve();
  ASSERT_EQ(poses.size(), kSchedulePoses);
  int axis = 0;
  int diagonal = 0;
  for (const auto& u : poses) {
    EXPECT_NEAR(u.norm(), 1.0, 1e-15);
    const int nonzero = static_cast<int>((u.array().abs() > 1e-12).count());
    if (nonzero == 1) ++axis;
    if (nonzero == 2) {
      ++diagonal;
      EXPECT_NEAR(u.cwiseAbs().maxCoeff(), M_SQRT1_2, 1e-15);
    }
  }
  EXPECT_EQ(axis, 6);
  EXPECT_EQ(diagonal, 6);
  // Each axis is up once and down once.
  for (int a = 0; a < 3; ++a) {
    int up = 0;
    int down = 0;
    for (std::size_t j = 0; j < 6; ++j) {
      if (poses[j](a) > 0.5) ++up;
      if (poses[j](a) < -0.5) ++down;
    }
    EXPECT_EQ(up, 1) << a;
    EXPECT_EQ(down, 1) << a;
  }
  for (std::size_t i = 0; i < kSchedulePoses; ++i) {
    EXPECT_NE(std::string(schedule_pose_name(i)), "unknown pose");
  }
  EXPECT_EQ(std::string(schedule_pose_name(kSchedulePoses)), "unknown pose");
}

TEST(Fisher, TwelvePositionScheduleObservesAllNineParameters) {
  const FisherReport<double> report = score(twelve());
  EXPECT_GT(report.determinant, 0.0);
  EXPECT_TRUE(std::isfinite(report.condition));
  EXPECT_GE(report.condition, 1.0);
  EXPECT_LT(report.condition, 1e3);
  // The information itself, against the hand-derived rows.
  const Info expected = reference_information(twelve(), 1.0);
  EXPECT_LT((report.information - expected).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_NEAR(report.determinant, expected.determinant(), 1e-10 * expected.determinant());
  std::printf("twelve-position schedule: det %.6g, condition %.6g\n", report.determinant,
              report.condition);
}

TEST(Fisher, AxisOnlyPosesLeaveTheCrossTermsUnobserved) {
  const FisherReport<double> report = score(axis_only());
  // With one axis along gravity, f_a n_b = 0 for a != b: K12, K13, K23 have zero rows.
  for (int k : {1, 2, 4}) {
    EXPECT_LT(report.information.row(k).cwiseAbs().maxCoeff(), 1e-15) << k;
  }
  EXPECT_TRUE(report.determinant < 1e-12 || report.condition > 1e12)
      << "det " << report.determinant << " condition " << report.condition;
}

TEST(Fisher, DiagonalPosesAddInformation) {
  std::vector<Eigen::Vector3d> poses = axis_only();
  const double axis_det = score(poses).determinant;
  // One 45-degree pose per plane makes every cross term observable ...
  const auto all = twelve();
  poses.push_back(all[6]);   // x-y
  poses.push_back(all[8]);   // x-z
  poses.push_back(all[10]);  // y-z
  const FisherReport<double> nine = score(poses);
  EXPECT_GT(nine.determinant, 0.0);
  EXPECT_GT(nine.determinant, axis_det);
  EXPECT_TRUE(std::isfinite(nine.condition));
  // ... and the second pose per plane adds more (information only accumulates).
  const FisherReport<double> full = score(all);
  EXPECT_GT(full.determinant, nine.determinant);
  EXPECT_LT(full.condition, nine.condition);
}

TEST(Fisher, ScheduleScoreNormalisesDirectionsAndScalesWithGravity) {
  std::vector<Eigen::Vector3d> scaled = twelve();
  for (auto& u : scaled) u *= 3.0;  // not unit: score_schedule must normalise
  const FisherReport<double> a = score(twelve(), 0.98);
  const FisherReport<double> b = score(scaled, 0.98);
  EXPECT_LT((a.information - b.information).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((a.information - reference_information(twelve(), 0.98)).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Fisher, InformationAtNominalEqualsTheScheduleScore) {
  for (const double g : {1.0, 0.9806}) {
    const auto up = twelve();
    std::vector<Vec3<double>> poses;
    for (const auto& u : up) poses.push_back(g * u);
    const FisherReport<double> from_poses = fisher_information(
        Span<Vec3<double>>{poses.data(), poses.size()}, NormalisedModel<double>{}, g);
    const FisherReport<double> from_schedule = score(up, g);
    EXPECT_LT((from_poses.information - from_schedule.information).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_NEAR(from_poses.determinant, from_schedule.determinant,
                1e-10 * from_schedule.determinant);
    EXPECT_NEAR(from_poses.condition, from_schedule.condition, 1e-10 * from_schedule.condition);
  }
}

TEST(Fisher, SummariseReportsDeterminantAndCondition) {
  FisherReport<double> report;
  report.information = Info::Identity();
  report.information(0, 0) = 4.0;
  report.information(8, 8) = 0.5;
  summarise(report);
  EXPECT_NEAR(report.determinant, 2.0, 1e-14);
  EXPECT_NEAR(report.condition, 8.0, 1e-13);
  report.information(3, 3) = 0.0;
  summarise(report);
  EXPECT_EQ(report.determinant, 0.0);
  EXPECT_TRUE(std::isinf(report.condition) || report.condition > 1e15) << report.condition;
}

TEST(Fisher, FloatScheduleScoreMatchesDouble) {
  const auto up_f = twelve_position_schedule<float>();
  const FisherReport<float> f = score_schedule(Span<Vec3<float>>{up_f.data(), up_f.size()}, 1.0f);
  const FisherReport<double> d = score(twelve());
  EXPECT_NEAR(f.determinant, d.determinant, 1e-4 * d.determinant);
  EXPECT_NEAR(f.condition, d.condition, 1e-4 * d.condition);
}

}  // namespace
}  // namespace psocal
