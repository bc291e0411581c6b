// CalibrationProblem::set on good and bad input: every documented refusal, and its order.
#include "psocal/calibration_problem.hpp"
#include "psocal/gauge.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace psocal {
namespace {

using test::TestRandom;

std::vector<Vec3<double>> table2_pose_list() {
  const auto counts = test::table2_counts<double>();
  return {counts.begin(), counts.end()};
}

// A problem that holds poses, so that a refused set() must visibly empty it.
class ProblemInput : public ::testing::Test {
 protected:
  void SetUp() override {
    poses_ = table2_pose_list();
    nominal_ = sim::table2_nominal();
    ASSERT_EQ(set(poses_), Status::kOk);
    ASSERT_EQ(problem_.pose_count(), kSchedulePoses);
  }
  Status set(const std::vector<Vec3<double>>& poses) { return set(poses, nominal_); }
  Status set(const std::vector<Vec3<double>>& poses, const NominalSensor<double>& nominal) {
    return problem_.set({poses.data(), poses.size()}, nominal);
  }
  // Checks a refusal and that it left the problem empty, then restores a good problem.
  void expect_refused(Status status, Status expected) {
    EXPECT_EQ(status, expected) << to_string(status) << " instead of " << to_string(expected);
    EXPECT_EQ(problem_.pose_count(), 0u);
    EXPECT_EQ(problem_.normalised_poses().size, 0u);
    ASSERT_EQ(set(table2_pose_list(), sim::table2_nominal()), Status::kOk);
  }

  std::vector<Vec3<double>> poses_;
  NominalSensor<double> nominal_;
  CalibrationProblem<double> problem_;
};

TEST_F(ProblemInput, AcceptsTheTable2PosesAndNormalisesThem) {
  EXPECT_EQ(problem_.gravity(), 1.0);
  EXPECT_EQ(problem_.nominal().scale, nominal_.scale);
  const Span<Vec3<double>> normalised = problem_.normalised_poses();
  ASSERT_EQ(normalised.size, kSchedulePoses);
  for (std::size_t j = 0; j < normalised.size; ++j) {
    EXPECT_LT((normalised[j] - poses_[j] / 5.6e5).norm(), 1e-15);
    // Table 2's scale factors are within 2 % of the data sheet and the bias below 0.03 g.
    EXPECT_NEAR(normalised[j].norm(), 1.0, 0.05);
  }
}

TEST_F(ProblemInput, TooFewPoses) {
  std::vector<Vec3<double>> eight(poses_.begin(), poses_.begin() + 8);
  expect_refused(set(eight), Status::kTooFewPoses);
  expect_refused(set({}), Status::kTooFewPoses);
}

TEST_F(ProblemInput, NineAndThirtyTwoPosesAreAccepted) {
  // Six axis poses and one 45-degree pose per plane: the fewest that observe all nine.
  std::vector<Vec3<double>> nine(poses_.begin(), poses_.begin() + 6);
  nine.push_back(poses_[6]);
  nine.push_back(poses_[8]);
  nine.push_back(poses_[10]);
  EXPECT_EQ(set(nine), Status::kOk);
  EXPECT_EQ(problem_.pose_count(), 9u);

  TestRandom random(30);
  std::vector<Vec3<double>> many = poses_;
  while (many.size() < kMaxPoses) many.push_back(5.6e5 * random.unit_vector());
  EXPECT_EQ(set(many), Status::kOk);
  EXPECT_EQ(problem_.pose_count(), kMaxPoses);
}

TEST_F(ProblemInput, MoreThanCapacity) {
  TestRandom random(31);
  std::vector<Vec3<double>> many = poses_;
  while (many.size() < kMaxPoses + 1) many.push_back(5.6e5 * random.unit_vector());
  expect_refused(set(many), Status::kCapacityExceeded);
}

TEST_F(ProblemInput, NonFiniteCounts) {
  for (const double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity()}) {
    std::vector<Vec3<double>> poses = poses_;
    poses[7](1) = bad;
    expect_refused(set(poses), Status::kNonFiniteInput);
  }
  NominalSensor<double> nominal = nominal_;
  nominal.zero_g(2) = std::numeric_limits<double>::quiet_NaN();
  expect_refused(set(poses_, nominal), Status::kNonFiniteInput);
  nominal = nominal_;
  nominal.gravity = std::numeric_limits<double>::infinity();
  expect_refused(set(poses_, nominal), Status::kNonFiniteInput);
}

TEST_F(ProblemInput, AllPosesAlike) {
  std::vector<Vec3<double>> same(12, poses_[0]);
  expect_refused(set(same), Status::kDegeneratePoses);
  // Nearly alike (tiny jitter) is just as unobservable.
  TestRandom random(32);
  for (auto& pose : same) pose += random.vector(-1.0, 1.0);
  expect_refused(set(same), Status::kDegeneratePoses);
}

TEST_F(ProblemInput, CoplanarPoses) {
  // Twelve up-directions around the horizon of the x-y plane: nothing ever moves z.
  std::vector<Vec3<double>> ring;
  for (int k = 0; k < 12; ++k) {
    const double angle = 2 * M_PI * k / 12.0;
    ring.push_back(5.6e5 * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0));
  }
  expect_refused(set(ring), Status::kDegeneratePoses);
  // The six axis-only poses repeated: the cross terms are never observed.
  std::vector<Vec3<double>> axes(poses_.begin(), poses_.begin() + 6);
  axes.insert(axes.end(), poses_.begin(), poses_.begin() + 6);
  expect_refused(set(axes), Status::kDegeneratePoses);
}

TEST_F(ProblemInput, ZeroNorms) {
  NominalSensor<double> nominal = nominal_;
  nominal.scale(1) = 0.0;
  expect_refused(set(poses_, nominal), Status::kZeroNorm);
  nominal = nominal_;
  nominal.scale(0) = -5.6e5;
  expect_refused(set(poses_, nominal), Status::kZeroNorm);
  nominal = nominal_;
  nominal.gravity = 0.0;
  expect_refused(set(poses_, nominal), Status::kZeroNorm);

  std::vector<Vec3<double>> poses = poses_;
  poses[3] = nominal_.zero_g;
  expect_refused(set(poses), Status::kZeroNorm);
  // And with a nonzero zero-g offset: the pose at zero_g is zero force, not zero counts.
  nominal = nominal_;
  nominal.zero_g << 100.0, -200.0, 300.0;
  poses = poses_;
  poses[5] = nominal.zero_g;
  expect_refused(set(poses, nominal), Status::kZeroNorm);
}

TEST_F(ProblemInput, OutOfRangeTolerancesAndBounds) {
  for (const double tolerance : {1.0, 1.5, 0.0, -0.1}) {
    NominalSensor<double> nominal = nominal_;
    nominal.scale_tolerance = tolerance;
    expect_refused(set(poses_, nominal), Status::kInvalidArgument);
  }
  NominalSensor<double> nominal = nominal_;
  nominal.cross_axis_bound = 0.0;
  expect_refused(set(poses_, nominal), Status::kInvalidArgument);
  nominal = nominal_;
  nominal.bias_bound = -0.1;
  expect_refused(set(poses_, nominal), Status::kInvalidArgument);
  nominal = nominal_;
  nominal.scale_tolerance = 0.999;
  EXPECT_EQ(set(poses_, nominal), Status::kOk);
}

TEST_F(ProblemInput, RefusalsComeInTheDocumentedOrder) {
  // Each pair breaks two rules; the one earlier in the documented order must be reported.
  std::vector<Vec3<double>> nan_poses = poses_;
  nan_poses[0](0) = std::numeric_limits<double>::quiet_NaN();
  std::vector<Vec3<double>> eight_nan(nan_poses.begin(), nan_poses.begin() + 8);
  expect_refused(set(eight_nan), Status::kTooFewPoses);

  std::vector<Vec3<double>> zero_pose = poses_;
  zero_pose[0] = nominal_.zero_g;
  std::vector<Vec3<double>> zero_and_nan = zero_pose;
  zero_and_nan[1](2) = std::numeric_limits<double>::infinity();
  expect_refused(set(zero_and_nan), Status::kNonFiniteInput);

  std::vector<Vec3<double>> same(12, poses_[0]);
  same[4] = nominal_.zero_g;
  expect_refused(set(same), Status::kZeroNorm);

  NominalSensor<double> bad_tolerance = nominal_;
  bad_tolerance.scale_tolerance = 2.0;
  expect_refused(set(std::vector<Vec3<double>>(12, poses_[0]), bad_tolerance),
                 Status::kInvalidArgument);
}

TEST_F(ProblemInput, NominalRangeErrorsDoNotHidePoseErrors) {
  NominalSensor<double> bad_tolerance = nominal_;
  bad_tolerance.scale_tolerance = 2.0;
  std::vector<Vec3<double>> nan_poses = poses_;
  nan_poses[0](0) = std::numeric_limits<double>::quiet_NaN();
  expect_refused(set(nan_poses, bad_tolerance), Status::kNonFiniteInput);
  std::vector<Vec3<double>> zero_pose = poses_;
  zero_pose[0] = nominal_.zero_g;
  expect_refused(set(zero_pose, bad_tolerance), Status::kZeroNorm);
}

TEST_F(ProblemInput, SearchBoxFollowsTheDataSheetAndHoldsTheTruth) {
  double lower[9];
  double upper[9];
  problem_.search_box(Parameterization::kGaugeFixed9, lower, upper);
  // Diagonal of Kn: nominal over true scale, for a true scale within +-15 %.
  for (const int k : {0, 3, 5}) {
    EXPECT_NEAR(lower[k], 1.0 / 1.15, 1e-15);
    EXPECT_NEAR(upper[k], 1.0 / 0.85, 1e-15);
  }
  for (const int k : {1, 2, 4}) {
    EXPECT_DOUBLE_EQ(lower[k], -0.05);
    EXPECT_DOUBLE_EQ(upper[k], 0.05);
  }
  for (const int k : {6, 7, 8}) {
    EXPECT_DOUBLE_EQ(lower[k], -0.1);
    EXPECT_DOUBLE_EQ(upper[k], 0.1);
  }
  InverseModel<double> truth;
  ASSERT_EQ(to_inverse(sim::table2_truth(), truth), Status::kOk);
  ASSERT_EQ(canonicalise(truth, truth), Status::kOk);
  double theta[9];
  pack(Parameterization::kGaugeFixed9, problem_.to_normalised(truth), theta);
  for (int k = 0; k < 9; ++k) {
    EXPECT_GT(theta[k], lower[k]) << k;
    EXPECT_LT(theta[k], upper[k]) << k;
  }
  double lower12[12];
  double upper12[12];
  problem_.search_box(Parameterization::kFull12, lower12, upper12);
  EXPECT_DOUBLE_EQ(lower12[3], -0.05);  // K21, absent from the gauge-fixed layout
  EXPECT_NEAR(upper12[4], 1.0 / 0.85, 1e-15);
  EXPECT_DOUBLE_EQ(upper12[11], 0.1);
}

TEST(ProblemInputFloat, AcceptsTheTable2PosesInFloat) {
  const auto counts = test::table2_counts<float>();
  CalibrationProblem<float> problem;
  EXPECT_EQ(problem.set(test::span_of(counts), test::table2_nominal_as<float>()), Status::kOk);
  EXPECT_EQ(problem.pose_count(), kSchedulePoses);
  std::vector<Vec3<float>> same(12, counts[0]);
  EXPECT_EQ(problem.set({same.data(), same.size()}, test::table2_nominal_as<float>()),
            Status::kDegeneratePoses);
  EXPECT_EQ(problem.pose_count(), 0u);
}

}  // namespace
}  // namespace psocal
