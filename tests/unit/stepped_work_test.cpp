// The long calls of a solve's start and end run in bounded steps for the poll loop: each
// stepped form ends within its step bound, does at most nine rotations of the eigenvalues a step,
// and gives exactly what the one-call form gives (which is itself checked against Eigen here).
#include "psocal/calibrator.hpp"
#include "psocal/pose_set.hpp"
#include "psocal/quality.hpp"
#include "psocal/schedule.hpp"
#include "psocal/small_linalg.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

namespace psocal {
namespace {

using test::TestRandom;

std::vector<Vec3<double>> table2_poses() {
  const auto counts = test::table2_counts<double>();
  return {counts.begin(), counts.end()};
}

Information<double> random_symmetric(TestRandom& random) {
  Information<double> a;
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) a(i, j) = random.uniform(-1.0, 1.0);
  }
  return a * a.transpose();
}

template <typename T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

TEST(SteppedWork, JacobiStepsEndWithinTheirBoundAtEigensEigenvalues) {
  TestRandom random(12);
  for (int trial = 0; trial < 20; ++trial) {
    const Information<double> a = random_symmetric(random);
    JacobiEigenvalues<double, 9> jacobi;
    jacobi.start(a);
    int steps = 1;
    while (jacobi.step()) ++steps;
    EXPECT_LE(steps, (JacobiEigenvalues<double, 9>::kMaxSteps));
    EXPECT_GT(steps, 1) << "a full matrix needs at least one sweep of several steps";
    EXPECT_TRUE(jacobi.done());
    EXPECT_FALSE(jacobi.step()) << "a finished run stays finished";
    const Vec<double, 9> stepped = jacobi.eigenvalues();
    const Eigen::SelfAdjointEigenSolver<Information<double>> reference(a);
    for (int i = 0; i < 9; ++i) {
      EXPECT_NEAR(stepped(i), reference.eigenvalues()(i), 1e-12 * reference.eigenvalues()(8));
    }
    EXPECT_TRUE(same_bits(stepped, symmetric_eigenvalues<double, 9>(a)));
  }
}

// begin_set/step_set against set() on a second problem: same outcome, same poses, the
// problem empty while it runs, and two runs interleaved do not disturb each other.
void expect_stepped_set_matches(const std::vector<Vec3<double>>& poses, Status expected) {
  const NominalSensor<double> nominal = sim::table2_nominal();
  CalibrationProblem<double> one_call;
  ASSERT_EQ(one_call.set({poses.data(), poses.size()}, nominal), expected);
  CalibrationProblem<double> stepped;
  CalibrationProblem<double> other;
  const std::vector<Vec3<double>> good = table2_poses();
  Status status = stepped.begin_set({poses.data(), poses.size()}, nominal);
  Status other_status = other.begin_set({good.data(), good.size()}, nominal);
  int steps = 0;
  while (status == Status::kBusy) {
    EXPECT_EQ(stepped.pose_count(), 0u) << "a problem being set is empty";
    status = stepped.step_set();
    if (other_status == Status::kBusy) other_status = other.step_set();
    ++steps;
  }
  while (other_status == Status::kBusy) other_status = other.step_set();
  EXPECT_LE(steps, CalibrationProblem<double>::kSetSteps);
  EXPECT_EQ(status, expected) << to_string(status);
  EXPECT_EQ(other_status, Status::kOk);
  ASSERT_EQ(stepped.pose_count(), one_call.pose_count());
  for (std::size_t j = 0; j < stepped.pose_count(); ++j) {
    EXPECT_TRUE(same_bits(stepped.normalised_pose(j), one_call.normalised_pose(j)));
  }
  EXPECT_EQ(stepped.step_set(), Status::kBadState) << "nothing left to step";
}

TEST(SteppedWork, TheProblemsSetInStepsGivesWhatSetGives) {
  const std::vector<Vec3<double>> good = table2_poses();
  expect_stepped_set_matches(good, Status::kOk);
  std::vector<Vec3<double>> ring;  // coplanar: z is never observed
  for (int k = 0; k < 12; ++k) {
    const double angle = 2 * M_PI * k / 12.0;
    ring.push_back(5.6e5 * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0));
  }
  expect_stepped_set_matches(ring, Status::kDegeneratePoses);
  // Refusals before the eigenvalues come from begin_set() at once.
  const std::vector<Vec3<double>> few(good.begin(), good.begin() + 8);
  expect_stepped_set_matches(few, Status::kTooFewPoses);
  std::vector<Vec3<double>> nan = good;
  nan[3](1) = std::nan("");
  expect_stepped_set_matches(nan, Status::kNonFiniteInput);
}

TEST(SteppedWork, TheInformationSummedInPartsIsTheOneCallSumBitForBit) {
  TestRandom random(11);
  std::vector<Vec3<double>> poses;
  for (int j = 0; j < 23; ++j) {
    poses.push_back(Vec3<double>(random.uniform(-1.0, 1.0), random.uniform(-1.0, 1.0),
                                 random.uniform(-1.0, 1.0)));
  }
  NormalisedModel<double> m;
  m.K(0, 1) = 0.01;
  m.f0 = Vec3<double>(0.002, -0.001, 0.003);
  // The one loop over every pose, as the sum is defined.
  Information<double> reference = Information<double>::Zero();
  Vec<double, 9> row;
  for (const Vec3<double>& n : poses) {
    residual_row(ResidualKind::kNorm, Parameterization::kGaugeFixed9, m, n, 1.0, row.data());
    reference.noalias() += row * row.transpose();
  }
  const Span<Vec3<double>> all{poses.data(), poses.size()};
  EXPECT_TRUE(same_bits(information_matrix(all, m, 1.0), reference));
  Information<double> parts = Information<double>::Zero();
  Information<double> schedule_parts = Information<double>::Zero();
  for (std::size_t done = 0; done < poses.size(); done += kInformationPosesPerStep) {
    const std::size_t n = std::min(kInformationPosesPerStep, poses.size() - done);
    add_information(parts, Span<Vec3<double>>{poses.data() + done, n}, m, 1.0);
    add_schedule_information(schedule_parts, Span<Vec3<double>>{poses.data() + done, n}, 1.0);
  }
  EXPECT_TRUE(same_bits(parts, reference));
  EXPECT_TRUE(same_bits(schedule_parts, schedule_information(all, 1.0)));
}

PoseObservation<double> ideal(const Vec3<double>& up) {
  PoseObservation<double> p;
  p.mean = up.normalized();
  p.standard_error = Vec3<double>::Constant(1e-4);
  p.duration_s = 5.0;
  p.samples = 500;
  return p;
}

TEST(SteppedWork, TheSufficiencyCheckAndTheNextPoseSearchInStepsMatchTheirOneCallForms) {
  PoseSetConfig<double> config;
  PoseSet<double> set;
  ASSERT_EQ(set.configure(config), Status::kOk);
  const auto schedule = twelve_position_schedule<double>();
  bool became_sufficient = false;
  for (int round = 0; round < 12; ++round) {
    // The search four units a call (a held pose summed or a schedule pose weighed): known
    // within ceil((poses + 12) / 4) calls, the same answer as a fresh set's one-call search.
    PoseSet<double> fresh = set;
    const std::size_t expected = fresh.next_pose();
    EXPECT_FALSE(set.next_pose_known());
    int calls = 1;
    while (!set.advance_next_pose(4)) ++calls;
    EXPECT_LE(calls, static_cast<int>((set.size() + 12 + 3) / 4));
    EXPECT_TRUE(set.next_pose_known());
    EXPECT_EQ(set.next_pose(), expected);

    SufficiencyCheck<double> check;
    check.start(set);
    int steps = 1;
    while (check.step()) ++steps;
    EXPECT_LE(steps, SufficiencyCheck<double>::kSteps);
    EXPECT_EQ(check.sufficient(), set.sufficient());
    became_sufficient = became_sufficient || check.sufficient();
    ASSERT_EQ(set.add(ideal(schedule[expected])), Status::kOk);
  }
  SufficiencyCheck<double> check;
  check.start(set);
  while (check.step()) {
  }
  EXPECT_TRUE(check.sufficient()) << "the twelve schedule poses suffice";
  EXPECT_FALSE(became_sufficient) << "fewer than twelve do not (min_poses)";
}

TEST(SteppedWork, TheAssessmentInStepsGivesWhatAssessGives) {
  TestRandom random(7);
  std::vector<Vec3<double>> poses = table2_poses();
  for (auto& pose : poses) pose += random.vector(-50.0, 50.0);  // counts of noise
  CalibrationProblem<double> problem;
  ASSERT_EQ(problem.set({poses.data(), poses.size()}, sim::table2_nominal()), Status::kOk);
  Calibrator<double> calibrator;
  ASSERT_EQ(calibrator.start(problem, CalibratorConfig<double>{}, 3), Status::kOk);
  ASSERT_EQ(calibrator.run(), Status::kOk);
  const QualityConfig<double> config;
  QualityReport<double> one_call;
  ASSERT_EQ(assess(problem, calibrator.result(), config, one_call), Status::kOk);
  EXPECT_GT(one_call.condition, 1.0);

  QualityWork<double> work;
  Status status = work.start(problem, calibrator.result(), config);
  int steps = 0;
  while (status == Status::kBusy) {
    status = work.step();
    ++steps;
  }
  EXPECT_EQ(status, Status::kOk);
  EXPECT_LE(steps, QualityWork<double>::kSteps);
  const QualityReport<double>& stepped = work.report();
  EXPECT_TRUE(same_bits(stepped.residual_rms_ug, one_call.residual_rms_ug));
  EXPECT_TRUE(same_bits(stepped.condition, one_call.condition));
  EXPECT_TRUE(same_bits(stepped.covariance, one_call.covariance));
  EXPECT_TRUE(same_bits(stepped.sigma_forward, one_call.sigma_forward));
  EXPECT_EQ(stepped.failures, one_call.failures);
  EXPECT_EQ(stepped.poses, one_call.poses);
  EXPECT_EQ(work.step(), Status::kBadState) << "nothing left to step";

  CalibrationResult<double> failed;
  failed.status = Status::kDiverged;
  EXPECT_EQ(work.start(problem, failed, config), Status::kBadState);
}

}  // namespace
}  // namespace psocal
