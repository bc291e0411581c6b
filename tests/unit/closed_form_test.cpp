// The closed form of the modulus cost, its identity, its statuses, the trap K = 0 with
// |f0| = g, and the certificate (its lower bound tested against sampled calibrations and a
// many-start search).
#include "psocal/closed_form.hpp"
#include "psocal/calibrator.hpp"
#include "psocal/certificate.hpp"
#include "psocal/gauge.hpp"
#include "table2_fixture.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace psocal {
namespace {

// Direct eq. (7) of (K, f0) over normalised poses.
double direct_cost(const std::vector<Vec3<double>>& poses, const NormalisedModel<double>& m,
                   double g) {
  double sum = 0;
  for (const Vec3<double>& n : poses) {
    const double e = g * g - (m.K * n - m.f0).squaredNorm();
    sum += e * e;
  }
  return sum;
}

Vec3<double> random_direction(test::TestRandom& random) {
  Vec3<double> v(random.normal(1.0), random.normal(1.0), random.normal(1.0));
  return v.normalized();
}

NormalisedModel<double> random_model(test::TestRandom& random, double bias) {
  NormalisedModel<double> m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m.K(i, j) = (i == j ? 1.0 : 0.0) + random.normal(0.03);
    m.f0(i) = random.normal(bias);
  }
  return m;
}

// Normalised poses a sensor `truth` (f = K n - f0) reports for specific force of norm g.
std::vector<Vec3<double>> poses_of(const NormalisedModel<double>& truth, test::TestRandom& random,
                                   std::size_t count, double g, double noise) {
  std::vector<Vec3<double>> poses;
  const Mat3<double> k_inverse = truth.K.inverse();
  for (std::size_t j = 0; j < count; ++j) {
    const Vec3<double> f = g * random_direction(random);
    Vec3<double> n = k_inverse * (f + truth.f0);
    for (int a = 0; a < 3; ++a) n(a) += random.normal(noise);
    poses.push_back(n);
  }
  return poses;
}

TEST(ClosedForm, TheCostIsDSquaredTimesTheAlgebraicCost) {
  test::TestRandom random(131);
  for (int trial = 0; trial < 200; ++trial) {
    const double g = 0.9 + 0.2 * std::abs(random.normal(1.0)) / 3.0;
    const NormalisedModel<double> m = random_model(random, 0.2);
    const std::vector<Vec3<double>> poses =
        poses_of(random_model(random, 0.1), random, 12, 1.0, 0.01);
    const double d = g * g - m.f0.squaredNorm();
    const double lhs = direct_cost(poses, m, g);
    const double rhs =
        d * d * algebraic_cost<double>({poses.data(), poses.size()}, algebraic_parameters(m, g));
    EXPECT_NEAR(lhs, rhs, 1e-12 * (lhs + 1e-300)) << trial;
  }
}

template <typename Scalar>
void expect_recovers_noise_free(double tolerance) {
  test::TestRandom random(7);
  const NormalisedModel<double> truth = random_model(random, 0.05);
  const std::vector<Vec3<double>> poses = poses_of(truth, random, 14, 1.0, 0.0);
  std::vector<Vec3<Scalar>> cast;
  for (const auto& n : poses) cast.push_back(n.cast<Scalar>());
  NormalisedModel<Scalar> got;
  ASSERT_EQ(closed_form<Scalar>({cast.data(), cast.size()}, Scalar(1), got), Status::kOk);
  InverseModel<double> canonical_truth{truth.K, truth.f0};
  ASSERT_EQ(canonicalise(canonical_truth, canonical_truth), Status::kOk);
  EXPECT_TRUE(is_canonical(InverseModel<Scalar>{got.K, got.f0}, Scalar(0)));
  EXPECT_LT((got.K.template cast<double>() - canonical_truth.K).cwiseAbs().maxCoeff(), tolerance);
  EXPECT_LT((got.f0.template cast<double>() - canonical_truth.f0).cwiseAbs().maxCoeff(), tolerance);
}

TEST(ClosedForm, RecoversANoiseFreeSensorInDouble) { expect_recovers_noise_free<double>(1e-12); }
TEST(ClosedForm, RecoversANoiseFreeSensorInFloat) { expect_recovers_noise_free<float>(2e-6); }

TEST(ClosedForm, FewerThanNineIndependentPosesAreNamed) {
  test::TestRandom random(3);
  const NormalisedModel<double> truth = random_model(random, 0.05);
  std::vector<Vec3<double>> poses = poses_of(truth, random, 8, 1.0, 0.0);
  NormalisedModel<double> out;
  EXPECT_EQ(closed_form<double>({poses.data(), poses.size()}, 1.0, out),
            Status::kTooFewIndependentPoses);
  // Twelve poses, but every one repeats one of eight: still eight independent rows.
  for (int j = 0; j < 4; ++j) poses.push_back(poses[static_cast<std::size_t>(j)]);
  EXPECT_EQ(closed_form<double>({poses.data(), poses.size()}, 1.0, out),
            Status::kTooFewIndependentPoses);
  // Twelve coplanar poses (z = 0): P33, P13, P23, q3 are not observed.
  std::vector<Vec3<double>> flat;
  for (int j = 0; j < 12; ++j) {
    const double a = 0.5 * j;
    flat.emplace_back(std::cos(a), std::sin(a), 0.0);
  }
  EXPECT_EQ(closed_form<double>({flat.data(), flat.size()}, 1.0, out),
            Status::kTooFewIndependentPoses);
  EXPECT_STREQ(to_string(Status::kTooFewIndependentPoses), "too_few_independent_poses");
}

TEST(ClosedForm, AFitThatIsNoEllipsoidIsNamed) {
  // Poses on the hyperboloid x^2 + y^2 - z^2 = 1: the least-squares P is diag(1, 1, -1).
  std::vector<Vec3<double>> poses;
  for (int j = 0; j < 14; ++j) {
    const double a = 0.7 * j;
    const double z = -1.0 + 0.15 * j;
    const double r = std::sqrt(1.0 + z * z);
    poses.emplace_back(r * std::cos(a), r * std::sin(a), z);
  }
  NormalisedModel<double> out;
  EXPECT_EQ(closed_form<double>({poses.data(), poses.size()}, 1.0, out),
            Status::kPNotPositiveDefinite);
  EXPECT_STREQ(to_string(Status::kPNotPositiveDefinite), "p_not_positive_definite");
}

TEST(ClosedForm, ScaleIsPositiveWheneverPIsPositiveDefinite) {
  // s = 1 + q^T P^-1 q >= 1 for positive-definite P: kScaleNotPositive guards rounding only,
  // and a positive-definite P with any q always gives a model.
  test::TestRandom random(5);
  for (int trial = 0; trial < 100; ++trial) {
    AlgebraicVector<double> x;
    x << 1 + std::abs(random.normal(0.1)), random.normal(0.05), random.normal(0.05),
        1 + std::abs(random.normal(0.1)), random.normal(0.05), 1 + std::abs(random.normal(0.1)),
        random.normal(3.0), random.normal(3.0), random.normal(3.0);
    NormalisedModel<double> out;
    EXPECT_EQ(calibration_from_algebraic(x, 1.0, out), Status::kOk);
  }
  AlgebraicVector<double> nan = AlgebraicVector<double>::Constant(NAN);
  NormalisedModel<double> out;
  EXPECT_EQ(calibration_from_algebraic(nan, 1.0, out), Status::kNonFiniteInput);
  EXPECT_STREQ(to_string(Status::kScaleNotPositive), "s_not_positive");
}

// ---- the trap: K = 0, |f0| = g is an exact zero of eq. (7) ----------------------------------

using Trap = test::Table2Fixture;

TEST_F(Trap, IsAnExactZeroOfTheCost) {
  NormalisedModel<double> trap;
  trap.K.setZero();
  trap.f0 = Vec3<double>(0.6, 0.0, 0.8) * problem_.gravity();
  EXPECT_EQ(problem_.cost(trap), 0.0);
}

TEST_F(Trap, NoSearchBoxContainsIt) {
  for (const Parameterization p : {Parameterization::kGaugeFixed9, Parameterization::kFull12}) {
    double lower[kMaxDimension];
    double upper[kMaxDimension];
    problem_.search_box(p, lower, upper);
    NormalisedModel<double> lo = unpack(p, lower);
    NormalisedModel<double> hi = unpack(p, upper);
    for (int i = 0; i < 3; ++i) EXPECT_GT(lo.K(i, i), 0.5);  // K = 0 is outside every box
    const Vec3<double> corner = lo.f0.cwiseAbs().cwiseMax(hi.f0.cwiseAbs());
    EXPECT_LT(corner.norm(), problem_.gravity());
    EXPECT_LE(corner.norm(), problem_.bias_norm_bound() * (1 + 1e-15));
  }
  // A data sheet whose bias box would reach |f0| = g is refused.
  NominalSensor<double> wide = sim::table2_nominal();
  wide.bias_bound = 1.0 / std::sqrt(3.0);
  CalibrationProblem<double> refused;
  EXPECT_EQ(refused.set(test::span_of(counts_), wide), Status::kInvalidArgument);
}

TEST_F(Trap, ASwarmSeededAtItStartsInsideTheBox) {
  NormalisedModel<double> trap;
  trap.K.setZero();
  trap.f0 = Vec3<double>(0.0, 0.0, 1.0);
  double seed[kMaxDimension];
  pack(Parameterization::kGaugeFixed9, trap, seed);
  struct Cost final : Objective<double> {
    const CalibrationProblem<double>* problem = nullptr;
    int dimension() const override { return 9; }
    double evaluate(const double* x) const override {
      return problem->cost(Parameterization::kGaugeFixed9, x);
    }
  } cost;
  cost.problem = &problem_;
  double lower[kMaxDimension];
  double upper[kMaxDimension];
  problem_.search_box(Parameterization::kGaugeFixed9, lower, upper);
  SwarmOptimizer<double, 9, 4> swarm;
  ASSERT_EQ(swarm.start(cost, lower, upper, SwarmConfig<double>{}, 1, seed), Status::kOk);
  swarm.step();
  EXPECT_GT(swarm.best_cost(), 0.0);  // the seed was clamped into the box, away from the zero
  for (int d = 0; d < 9; ++d) {
    EXPECT_GE(swarm.best_position()[d], lower[d]);
    EXPECT_LE(swarm.best_position()[d], upper[d]);
  }
}

TEST_F(Trap, NoCalibratorPathEndsThere) {
  test::TestRandom random(17);
  for (int trial = 0; trial < 20; ++trial) {
    auto noisy = counts_;
    for (auto& pose : noisy) {
      for (int a = 0; a < 3; ++a) pose(a) += random.normal(1e-3 * 5.6e5);  // 1 mg: rough data
    }
    CalibrationProblem<double> problem;
    ASSERT_EQ(problem.set(test::span_of(noisy), sim::table2_nominal()), Status::kOk);
    for (const Search search : {Search::kClosedForm, Search::kSwarm}) {
      CalibratorConfig<double> config;
      config.search = search;
      Calibrator<double> calibrator;
      ASSERT_EQ(calibrator.start(problem, config, static_cast<std::uint32_t>(trial)), Status::kOk);
      calibrator.run();
      ASSERT_EQ(calibrator.phase(), CalibrationPhase::kDone);
      const NormalisedModel<double>& m = calibrator.result().normalised;
      EXPECT_GT(m.K.diagonal().minCoeff(), 0.5);
      EXPECT_LE(m.f0.norm(), problem.bias_norm_bound());
    }
  }
}

// ---- the certificate ------------------------------------------------------------------------

struct Fitted {
  std::vector<Vec3<double>> poses;
  AlgebraicFit<double> fit;
  AlgebraicVector<double> x;
};

Fitted fit_of(std::vector<Vec3<double>> poses) {
  Fitted f;
  f.poses = std::move(poses);
  f.fit.reset();
  for (const auto& n : f.poses) f.fit.add(n);
  EXPECT_EQ(f.fit.solve(f.x), Status::kOk);
  return f;
}

TEST(Certificate, NoSampledCalibrationWithinTheBiasBoundBeatsTheLowerBound) {
  test::TestRandom random(23);
  const double f_max = 0.1 * std::sqrt(3.0);
  for (int problem = 0; problem < 10; ++problem) {
    const NormalisedModel<double> truth = random_model(random, 0.03);
    Fitted f = fit_of(poses_of(truth, random, 12, 1.0, 1e-3));
    Certificate<double> c;
    ASSERT_EQ(
        certify<double>({f.poses.data(), f.poses.size()}, 1.0, f_max, f.fit, f.x, truth, 1.0, c),
        Status::kOk);
    for (int trial = 0; trial < 300; ++trial) {
      NormalisedModel<double> m = random_model(random, 0.05);
      if (m.f0.norm() > f_max) m.f0 *= f_max / m.f0.norm();
      EXPECT_GE(direct_cost(f.poses, m, 1.0), c.lower_bound);
    }
  }
}

TEST(Certificate, TheDefaultPipelineCertifiesAndAManyStartSearchFindsNothingLower) {
  // A sample of what psocal-sim montecarlo checks on 10,000 sensors: certified results, and
  // 40 polishes from random starts in the box never below them.
  test::TestRandom random(29);
  int certified = 0;
  for (int trial = 0; trial < 8; ++trial) {
    auto counts = test::table2_counts<double>();
    for (auto& pose : counts) {
      for (int a = 0; a < 3; ++a) pose(a) += random.normal(1e-4 * 5.6e5);
    }
    CalibrationProblem<double> problem;
    ASSERT_EQ(problem.set(test::span_of(counts), sim::table2_nominal()), Status::kOk);
    Calibrator<double> calibrator;
    ASSERT_EQ(calibrator.start(problem, CalibratorConfig<double>{}, 1), Status::kOk);
    ASSERT_EQ(calibrator.run(), Status::kOk);
    const CalibrationResult<double>& result = calibrator.result();
    EXPECT_LE(result.certificate.lower_bound, result.cost);
    EXPECT_GE(result.certificate.relative_gap, 0.0);
    if (!result.certificate.certified) continue;
    ++certified;
    EXPECT_LE(result.certificate.region_sigma, 1.0);
    double lower[kMaxDimension];
    double upper[kMaxDimension];
    problem.search_box(Parameterization::kGaugeFixed9, lower, upper);
    for (int start = 0; start < 40; ++start) {
      double theta[kMaxDimension];
      for (int d = 0; d < 9; ++d) {
        theta[d] = lower[d] + (upper[d] - lower[d]) * (0.5 + 0.5 * std::erf(random.normal(1.0)));
      }
      LevenbergMarquardt<double> polish;
      PolishConfig<double> config;
      config.max_iterations = 200;
      ASSERT_EQ(polish.start(problem, Parameterization::kGaugeFixed9, theta, config), Status::kOk);
      polish.run();
      EXPECT_GE(polish.cost(), result.cost * (1 - 1e-9)) << trial << " " << start;
    }
  }
  EXPECT_GE(certified, 7);
}

}  // namespace
}  // namespace psocal

namespace psocal {
namespace {

TEST(RobustFit, NamesOneCorruptedPoseAndKeepsCleanDataWhole) {
  auto counts = test::table2_counts<double>();
  const NominalSensor<double> nominal = sim::table2_nominal();
  for (const std::size_t bad : {std::size_t{3}, std::size_t{8}}) {
    auto corrupted = counts;
    // A 10 mg norm error: the pose's specific force scaled by 1.01 (Da stays).
    const ForwardModel<double> truth = sim::table2_truth();
    corrupted[bad] = truth.Ka * (1.01 * truth.Ka.inverse() * (counts[bad] - truth.Da)) + truth.Da;
    CalibrationProblem<double> problem;
    ASSERT_EQ(problem.set(test::span_of(corrupted), nominal), Status::kOk);
    CalibratorConfig<double> config;
    config.robust = true;
    Calibrator<double> calibrator;
    ASSERT_EQ(calibrator.start(problem, config, 3), Status::kOk);
    ASSERT_EQ(calibrator.run(), Status::kOk);
    EXPECT_TRUE(calibrator.result().robust);
    EXPECT_EQ(calibrator.result().rejected_poses, 1u << bad);
    EXPECT_EQ(calibrator.fitted_problem().pose_count(), 11u);
    // Pose 8 has a twin (9: the two 45-degree poses of one plane), pose 3 none.
    EXPECT_EQ(calibrator.result().ambiguous_poses, bad == 8 ? (1u << 8) | (1u << 9) : 0u);
    EXPECT_EQ(calibrator.result().ambiguous(), bad == 8);
  }
  CalibrationProblem<double> clean;
  ASSERT_EQ(clean.set(test::span_of(counts), nominal), Status::kOk);
  CalibratorConfig<double> config;
  config.robust = true;
  Calibrator<double> calibrator;
  ASSERT_EQ(calibrator.start(clean, config, 3), Status::kOk);
  ASSERT_EQ(calibrator.run(), Status::kOk);
  EXPECT_EQ(calibrator.result().rejected_poses, 0u);
  EXPECT_EQ(calibrator.result().ambiguous_poses, 0u);
  EXPECT_TRUE(calibrator.result().certificate.certified);
}

}  // namespace
}  // namespace psocal
