// Pose residuals, their analytic derivatives, the eq. (7) cost and the normalisation.
#include "psocal/residuals.hpp"
#include "psocal/calibration_problem.hpp"
#include "psocal/gauge.hpp"
#include "table2_fixture.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <array>
#include <vector>

namespace psocal {
namespace {

using test::TestRandom;

constexpr Parameterization kLayouts[] = {Parameterization::kFull12, Parameterization::kGaugeFixed9};
constexpr ResidualKind kKinds[] = {ResidualKind::kModulusSquared, ResidualKind::kNorm};

// The residuals written out here, independent of residuals.hpp.
double reference_residual(ResidualKind kind, const Eigen::Matrix3d& K, const Eigen::Vector3d& f0,
                          const Eigen::Vector3d& n, double g) {
  const Eigen::Vector3d f = K * n - f0;
  return kind == ResidualKind::kModulusSquared ? g * g - f.dot(f) : g - std::sqrt(f.dot(f));
}

// theta of each layout written out here, independent of pack/unpack.
void reference_model(Parameterization p, const double* theta, Eigen::Matrix3d& K,
                     Eigen::Vector3d& f0) {
  if (p == Parameterization::kFull12) {
    K << theta[0], theta[1], theta[2], theta[3], theta[4], theta[5], theta[6], theta[7], theta[8];
    f0 << theta[9], theta[10], theta[11];
  } else {
    K << theta[0], theta[1], theta[2], 0, theta[3], theta[4], 0, 0, theta[5];
    f0 << theta[6], theta[7], theta[8];
  }
}

std::array<double, kMaxDimension> random_theta(TestRandom& random, Parameterization p) {
  std::array<double, kMaxDimension> theta{};
  Eigen::Matrix3d K = random.well_conditioned(1.0, 0.1);
  if (p == Parameterization::kGaugeFixed9) K.triangularView<Eigen::StrictlyLower>().setZero();
  const Eigen::Vector3d f0 = random.vector(-0.1, 0.1);
  if (p == Parameterization::kFull12) {
    for (int i = 0; i < 9; ++i) theta[static_cast<std::size_t>(i)] = K(i / 3, i % 3);
    for (int i = 0; i < 3; ++i) theta[static_cast<std::size_t>(9 + i)] = f0(i);
  } else {
    const double upper[6] = {K(0, 0), K(0, 1), K(0, 2), K(1, 1), K(1, 2), K(2, 2)};
    for (std::size_t i = 0; i < 6; ++i) theta[i] = upper[i];
    for (int i = 0; i < 3; ++i) theta[static_cast<std::size_t>(6 + i)] = f0(i);
  }
  return theta;
}

TEST(Residuals, PackAndUnpackFollowTheDocumentedLayouts) {
  TestRandom random(20);
  for (const Parameterization p : kLayouts) {
    const auto theta = random_theta(random, p);
    Eigen::Matrix3d K;
    Eigen::Vector3d f0;
    reference_model(p, theta.data(), K, f0);
    const NormalisedModel<double> m = unpack(p, theta.data());
    EXPECT_EQ(m.K, K);
    EXPECT_EQ(m.f0, f0);
    std::array<double, kMaxDimension> repacked{};
    pack(p, m, repacked.data());
    for (int k = 0; k < dimension(p); ++k) {
      EXPECT_EQ(repacked[static_cast<std::size_t>(k)], theta[static_cast<std::size_t>(k)]);
    }
  }
  EXPECT_EQ(dimension(Parameterization::kFull12), 12);
  EXPECT_EQ(dimension(Parameterization::kGaugeFixed9), 9);
}

TEST(Residuals, AnalyticRowsMatchCentralDifferences) {
  TestRandom random(21);
  const double g = 0.98;
  const double h = 1e-6;
  for (const Parameterization p : kLayouts) {
    for (const ResidualKind kind : kKinds) {
      for (int trial = 0; trial < 50; ++trial) {
        const auto theta = random_theta(random, p);
        const Eigen::Vector3d n = random.unit_vector() * random.uniform(0.8, 1.2);
        Eigen::Matrix3d K;
        Eigen::Vector3d f0;
        reference_model(p, theta.data(), K, f0);

        double row[kMaxDimension] = {};
        const double r = residual_row(kind, p, unpack(p, theta.data()), n, g, row);
        EXPECT_NEAR(r, reference_residual(kind, K, f0, n, g), 1e-15);
        EXPECT_NEAR(residual(kind, unpack(p, theta.data()), n, g), r, 1e-15);

        for (int k = 0; k < dimension(p); ++k) {
          auto plus = theta;
          auto minus = theta;
          plus[static_cast<std::size_t>(k)] += h;
          minus[static_cast<std::size_t>(k)] -= h;
          Eigen::Matrix3d Kp, Km;
          Eigen::Vector3d fp, fm;
          reference_model(p, plus.data(), Kp, fp);
          reference_model(p, minus.data(), Km, fm);
          const double numeric =
              (reference_residual(kind, Kp, fp, n, g) - reference_residual(kind, Km, fm, n, g)) /
              (2 * h);
          EXPECT_NEAR(row[k], numeric, 1e-8)
              << "layout " << dimension(p) << " kind " << static_cast<int>(kind) << " k " << k;
        }
      }
    }
  }
}

TEST(Residuals, NormRowAtZeroForceIsZero) {
  // f = K n - f0 = 0: the norm has no derivative there; the contract is a zero row.
  NormalisedModel<double> m;
  m.f0 = Eigen::Vector3d(0.5, 0, 0);
  double row[kMaxDimension];
  for (double& x : row) x = 123.0;
  const double r = residual_row(ResidualKind::kNorm, Parameterization::kFull12, m,
                                Eigen::Vector3d(0.5, 0, 0), 1.0, row);
  EXPECT_DOUBLE_EQ(r, 1.0);
  for (int k = 0; k < 12; ++k) EXPECT_EQ(row[k], 0.0) << k;
}

using ProblemFixture = test::Table2Fixture;

TEST_F(ProblemFixture, CostIsTheSumOfSquaredModulusResiduals) {
  TestRandom random(22);
  const auto theta = random_theta(random, Parameterization::kFull12);
  Eigen::Matrix3d K;
  Eigen::Vector3d f0;
  reference_model(Parameterization::kFull12, theta.data(), K, f0);
  double expected = 0;
  for (const auto& N : counts_) {
    const Eigen::Vector3d n = N / 5.6e5;  // the Table 2 nominal: scale 5.6e5, zero_g 0
    const double e = reference_residual(ResidualKind::kModulusSquared, K, f0, n, 1.0);
    expected += e * e;
  }
  EXPECT_NEAR(problem_.cost(Parameterization::kFull12, theta.data()), expected, 1e-12 * expected);
}

TEST_F(ProblemFixture, GradientMatchesCentralDifferencesOfTheCost) {
  TestRandom random(23);
  const double h = 1e-6;
  for (const Parameterization p : kLayouts) {
    for (int trial = 0; trial < 20; ++trial) {
      const auto theta = random_theta(random, p);
      double gradient[kMaxDimension] = {};
      const double cost = problem_.cost_gradient(p, theta.data(), gradient);
      EXPECT_NEAR(cost, problem_.cost(p, theta.data()), 1e-14 * (1 + cost));
      double largest = 0;
      for (int k = 0; k < dimension(p); ++k) largest = std::max(largest, std::abs(gradient[k]));
      for (int k = 0; k < dimension(p); ++k) {
        auto plus = theta;
        auto minus = theta;
        plus[static_cast<std::size_t>(k)] += h;
        minus[static_cast<std::size_t>(k)] -= h;
        const double numeric =
            (problem_.cost(p, plus.data()) - problem_.cost(p, minus.data())) / (2 * h);
        EXPECT_NEAR(gradient[k], numeric, 1e-7 * (1 + largest))
            << "layout " << dimension(p) << " k " << k;
      }
    }
  }
}

TEST_F(ProblemFixture, CostAtTheTruthVanishesOnNoiselessPoses) {
  InverseModel<double> truth;
  ASSERT_EQ(to_inverse(sim::table2_truth(), truth), Status::kOk);
  const NormalisedModel<double> normalised = problem_.to_normalised(truth);
  EXPECT_LT(problem_.cost(normalised), 1e-26);
  // In either layout, and after canonicalising (the gauge does not change the cost).
  InverseModel<double> canonical;
  ASSERT_EQ(canonicalise(truth, canonical), Status::kOk);
  const NormalisedModel<double> canonical_normalised = problem_.to_normalised(canonical);
  double theta9[9];
  pack(Parameterization::kGaugeFixed9, canonical_normalised, theta9);
  EXPECT_LT(problem_.cost(Parameterization::kGaugeFixed9, theta9), 1e-26);
  double theta12[12];
  pack(Parameterization::kFull12, normalised, theta12);
  double gradient[12];
  EXPECT_LT(problem_.cost_gradient(Parameterization::kFull12, theta12, gradient), 1e-26);
  for (double gk : gradient) EXPECT_LT(std::abs(gk), 1e-12);
  // And away from the truth it does not.
  theta9[0] *= 1.001;
  EXPECT_GT(problem_.cost(Parameterization::kGaugeFixed9, theta9), 1e-7);
}

TEST(Normalisation, NormalisedModelGivesTheSameForceAsThePhysicalOne) {
  // A data sheet with a nonzero zero-g offset exercises every term of the normalisation.
  NominalSensor<double> nominal;
  nominal.scale << 1000.0, 2000.0, 500.0;
  nominal.zero_g << 30.0, -40.0, 10.0;
  TestRandom random(24);
  std::vector<Vec3<double>> counts;
  for (int j = 0; j < 12; ++j) {
    counts.push_back(nominal.zero_g + nominal.scale.cwiseProduct(random.unit_vector()));
  }
  CalibrationProblem<double> problem;
  ASSERT_EQ(problem.set({counts.data(), counts.size()}, nominal), Status::kOk);
  ASSERT_EQ(problem.pose_count(), counts.size());

  InverseModel<double> physical;
  physical.K = random.well_conditioned(1.0, 0.05) * nominal.scale.cwiseInverse().asDiagonal();
  physical.f0 = random.vector(-0.05, 0.05);
  const NormalisedModel<double> normalised = problem.to_normalised(physical);
  for (std::size_t j = 0; j < counts.size(); ++j) {
    const Eigen::Vector3d n = (counts[j] - nominal.zero_g).cwiseQuotient(nominal.scale);
    EXPECT_LT((problem.normalised_pose(j) - n).norm(), 1e-15);
    const Eigen::Vector3d f_physical = physical.K * counts[j] - physical.f0;
    const Eigen::Vector3d f_normalised = normalised.K * n - normalised.f0;
    EXPECT_LT((f_physical - f_normalised).norm(), 1e-14);
  }
  const InverseModel<double> back = problem.to_physical(normalised);
  EXPECT_LT((back.K - physical.K).cwiseAbs().maxCoeff(), 1e-18);
  EXPECT_LT((back.f0 - physical.f0).cwiseAbs().maxCoeff(), 1e-15);
}

}  // namespace
}  // namespace psocal
