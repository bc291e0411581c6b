// The sensor model (forward and inverse forms) and the canonical gauge.
#include "psocal/gauge.hpp"
#include "psocal/model.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace psocal {
namespace {

using test::TestRandom;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

ForwardModel<double> random_forward(TestRandom& random) {
  ForwardModel<double> m;
  m.Ka = random.well_conditioned(random.uniform(1e2, 1e6), 0.2);
  m.Da = random.vector(-1e4, 1e4);
  return m;
}

InverseModel<double> random_inverse(TestRandom& random) {
  InverseModel<double> m;
  m.K = random.well_conditioned(random.uniform(0.5, 2.0), 0.25);
  m.f0 = random.vector(-0.2, 0.2);
  return m;
}

TEST(Model, InverseOfForwardIsTheMatrixInverseAndTheScaledBias) {
  TestRandom random(1);
  for (int trial = 0; trial < 200; ++trial) {
    const ForwardModel<double> forward = random_forward(random);
    InverseModel<double> inverse;
    ASSERT_EQ(to_inverse(forward, inverse), Status::kOk);
    // K Ka = I and f0 = K Da, the definitions of the seed's eq. (2).
    EXPECT_LT((inverse.K * forward.Ka - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((forward.Ka * inverse.f0 - forward.Da).norm(), 1e-9 * forward.Da.norm());
  }
}

TEST(Model, ForwardInverseRoundTripRestoresTheModel) {
  TestRandom random(2);
  for (int trial = 0; trial < 200; ++trial) {
    const ForwardModel<double> forward = random_forward(random);
    InverseModel<double> inverse;
    ForwardModel<double> back;
    ASSERT_EQ(to_inverse(forward, inverse), Status::kOk);
    ASSERT_EQ(to_forward(inverse, back), Status::kOk);
    EXPECT_LT((back.Ka - forward.Ka).cwiseAbs().maxCoeff(),
              1e-12 * forward.Ka.cwiseAbs().maxCoeff());
    EXPECT_LT((back.Da - forward.Da).cwiseAbs().maxCoeff(), 1e-11 * forward.Da.norm());

    const InverseModel<double> start = random_inverse(random);
    ForwardModel<double> middle;
    InverseModel<double> end;
    ASSERT_EQ(to_forward(start, middle), Status::kOk);
    ASSERT_EQ(to_inverse(middle, end), Status::kOk);
    EXPECT_LT((end.K - start.K).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((end.f0 - start.f0).cwiseAbs().maxCoeff(), 1e-13);
  }
}

TEST(Model, ApplyingTheCalibrationUndoesTheSensor) {
  TestRandom random(3);
  for (int trial = 0; trial < 200; ++trial) {
    const ForwardModel<double> sensor = random_forward(random);
    InverseModel<double> calibration;
    ASSERT_EQ(to_inverse(sensor, calibration), Status::kOk);
    const Eigen::Vector3d f = random.vector(-2.0, 2.0);
    EXPECT_LT((apply(calibration, predict(sensor, f)) - f).norm(), 1e-10);
  }
}

TEST(Model, PredictIsTheForwardEquation) {
  ForwardModel<double> m;
  m.Ka << 2, 0, 0, 0, 3, 0, 1, 0, 4;
  m.Da << 10, 20, 30;
  const Eigen::Vector3d counts = predict(m, Eigen::Vector3d(1, -1, 0.5));
  EXPECT_DOUBLE_EQ(counts(0), 12.0);
  EXPECT_DOUBLE_EQ(counts(1), 17.0);
  EXPECT_DOUBLE_EQ(counts(2), 33.0);
}

TEST(Model, SingularMatricesAreRefused) {
  ForwardModel<double> forward;
  InverseModel<double> inverse;
  // Rank 2: the third row is the sum of the first two.
  forward.Ka << 1, 2, 3, 4, 5, 6, 5, 7, 9;
  EXPECT_EQ(to_inverse(forward, inverse), Status::kSingularModel);
  forward.Ka.setZero();
  EXPECT_EQ(to_inverse(forward, inverse), Status::kSingularModel);
  // Invertible on paper but beyond what double resolves.
  forward.Ka = Eigen::Vector3d(1.0, 1.0, 1e-17).asDiagonal();
  EXPECT_EQ(to_inverse(forward, inverse), Status::kSingularModel);

  InverseModel<double> calibration;
  ForwardModel<double> out;
  calibration.K << 1, 0, 0, 0, 1, 0, 2, 0, 0;  // rank 2
  EXPECT_EQ(to_forward(calibration, out), Status::kSingularModel);
  calibration.K.setZero();
  EXPECT_EQ(to_forward(calibration, out), Status::kSingularModel);
}

TEST(Model, NonFiniteInputIsRefused) {
  InverseModel<double> inverse;
  ForwardModel<double> forward;
  ForwardModel<double> bad;
  bad.Ka(1, 2) = kNaN;
  EXPECT_EQ(to_inverse(bad, inverse), Status::kNonFiniteInput);
  bad = ForwardModel<double>{};
  bad.Da(0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(to_inverse(bad, inverse), Status::kNonFiniteInput);

  InverseModel<double> bad_inverse;
  bad_inverse.K(0, 0) = kNaN;
  EXPECT_EQ(to_forward(bad_inverse, forward), Status::kNonFiniteInput);
  bad_inverse = InverseModel<double>{};
  bad_inverse.f0(2) = kNaN;
  EXPECT_EQ(to_forward(bad_inverse, forward), Status::kNonFiniteInput);
}

TEST(Model, FloatRoundTrip) {
  ForwardModel<float> forward;
  forward.Ka << 5.6e5f, -2.4e2f, -6.9e2f, -2.9e2f, 5.7e5f, -2.7e2f, 4.2e2f, -4.5e2f, 5.7e5f;
  forward.Da << -3.1e3f, 1.2e4f, 6.0e3f;
  InverseModel<float> inverse;
  ForwardModel<float> back;
  ASSERT_EQ(to_inverse(forward, inverse), Status::kOk);
  ASSERT_EQ(to_forward(inverse, back), Status::kOk);
  EXPECT_LT((back.Ka - forward.Ka).cwiseAbs().maxCoeff(), 1e-5f * 5.7e5f);
  EXPECT_LT((back.Da - forward.Da).cwiseAbs().maxCoeff(), 1e-5f * 1.2e4f);
}

// ---- gauge ----------------------------------------------------------------------------------

bool strictly_lower_is_zero(const Eigen::Matrix3d& m, double tolerance) {
  return std::abs(m(1, 0)) <= tolerance && std::abs(m(2, 0)) <= tolerance &&
         std::abs(m(2, 1)) <= tolerance;
}

TEST(Gauge, CanonicalFormIsUpperTriangularWithPositiveDiagonal) {
  TestRandom random(10);
  for (int trial = 0; trial < 200; ++trial) {
    InverseModel<double> in = random_inverse(random);
    in.K = random.rotation() * in.K;  // far from triangular
    InverseModel<double> out;
    ASSERT_EQ(canonicalise(in, out), Status::kOk);
    EXPECT_TRUE(is_canonical(out, 1e-12));
    EXPECT_TRUE(strictly_lower_is_zero(out.K, 1e-14));
    EXPECT_GT(out.K.diagonal().minCoeff(), 0.0);
  }
}

TEST(Gauge, CanonicalFormPreservesEveryModulus) {
  // The canonical model must fit every pose exactly as the original: |K n - f0| unchanged.
  TestRandom random(11);
  for (int trial = 0; trial < 100; ++trial) {
    const InverseModel<double> in = random_inverse(random);
    InverseModel<double> out;
    ASSERT_EQ(canonicalise(in, out), Status::kOk);
    // K^T K and K^T f0 are what |K n - f0|^2 = n^T K^T K n - 2 n^T K^T f0 + |f0|^2 sees.
    EXPECT_LT((out.K.transpose() * out.K - in.K.transpose() * in.K).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((out.K.transpose() * out.f0 - in.K.transpose() * in.f0).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_NEAR(out.f0.norm(), in.f0.norm(), 1e-15);
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d n = random.vector(-2.0, 2.0);
      EXPECT_NEAR(apply(out, n).norm(), apply(in, n).norm(), 1e-13);
    }
  }
}

TEST(Gauge, EveryOrthogonalImageHasTheSameCanonicalForm) {
  TestRandom random(12);
  for (int trial = 0; trial < 100; ++trial) {
    const InverseModel<double> in = random_inverse(random);
    InverseModel<double> reference;
    ASSERT_EQ(canonicalise(in, reference), Status::kOk);
    for (int k = 0; k < 10; ++k) {
      const bool mirror = (k % 2) == 1;
      const Eigen::Matrix3d R = mirror ? random.reflection() : random.rotation();
      ASSERT_NEAR(R.determinant(), mirror ? -1.0 : 1.0, 1e-12);
      const InverseModel<double> image{R * in.K, R * in.f0};
      InverseModel<double> out;
      ASSERT_EQ(canonicalise(image, out), Status::kOk);
      EXPECT_LT((out.K - reference.K).cwiseAbs().maxCoeff(), 1e-13) << "mirror " << mirror;
      EXPECT_LT((out.f0 - reference.f0).cwiseAbs().maxCoeff(), 1e-14) << "mirror " << mirror;
    }
  }
}

TEST(Gauge, CanonicalOfAnUpperTriangularModelIsItself) {
  InverseModel<double> in;
  in.K << 1.1, 0.02, -0.03, 0, 0.9, 0.01, 0, 0, 1.05;
  in.f0 << 0.01, -0.02, 0.03;
  InverseModel<double> out;
  ASSERT_EQ(canonicalise(in, out), Status::kOk);
  EXPECT_LT((out.K - in.K).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((out.f0 - in.f0).cwiseAbs().maxCoeff(), 1e-16);
  // Negating a row of K and the same entry of f0 is a reflection: the canonical form undoes it.
  InverseModel<double> flipped = in;
  flipped.K.row(1) *= -1.0;
  flipped.f0(1) *= -1.0;
  ASSERT_EQ(canonicalise(flipped, out), Status::kOk);
  EXPECT_LT((out.K - in.K).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((out.f0 - in.f0).cwiseAbs().maxCoeff(), 1e-16);
}

TEST(Gauge, ForwardCanonicalKeepsInvariantsAndIsUpperTriangular) {
  TestRandom random(13);
  for (int trial = 0; trial < 100; ++trial) {
    ForwardModel<double> in;
    in.Ka = random.rotation() * random.well_conditioned(5.6e5, 0.05);
    in.Da = random.vector(-1e4, 1e4);
    ForwardModel<double> out;
    ASSERT_EQ(canonicalise(in, out), Status::kOk);
    const double scale = in.Ka.cwiseAbs().maxCoeff();
    EXPECT_TRUE(strictly_lower_is_zero(out.Ka, 0.0));
    EXPECT_GT(out.Ka.diagonal().minCoeff(), 0.0);
    const GaugeInvariants<double> before = invariants(in);
    const GaugeInvariants<double> after = invariants(out);
    EXPECT_LT((after.KaKaT - before.KaKaT).cwiseAbs().maxCoeff(), 1e-12 * scale * scale);
    EXPECT_LT((after.Da - before.Da).cwiseAbs().maxCoeff(), 1e-9);
    // Ka Ka^T computed by hand, independent of invariants().
    EXPECT_LT((out.Ka * out.Ka.transpose() - in.Ka * in.Ka.transpose()).cwiseAbs().maxCoeff(),
              1e-12 * scale * scale);
    // The canonical forward and inverse forms describe the same canonical sensor.
    InverseModel<double> inverse;
    ASSERT_EQ(to_inverse(in, inverse), Status::kOk);
    InverseModel<double> canonical_inverse;
    ASSERT_EQ(canonicalise(inverse, canonical_inverse), Status::kOk);
    EXPECT_LT((canonical_inverse.K * out.Ka - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
              1e-12);
  }
}

TEST(Gauge, IsCanonicalRejectsLowerEntriesAndNonPositiveDiagonal) {
  InverseModel<double> m;
  m.K << 1, 0.1, 0.1, 0, 1, 0.1, 0, 0, 1;
  EXPECT_TRUE(is_canonical(m, 1e-12));
  m.K(2, 1) = 1e-3;
  EXPECT_FALSE(is_canonical(m, 1e-6));
  EXPECT_TRUE(is_canonical(m, 1e-2));  // within tolerance relative to the largest entry
  m.K(2, 1) = 0;
  m.K(1, 1) = -1;
  EXPECT_FALSE(is_canonical(m, 1e-12));
  m.K(1, 1) = 0;
  EXPECT_FALSE(is_canonical(m, 1e-12));
}

TEST(Gauge, RefusesNonFiniteAndSingularModels) {
  InverseModel<double> out;
  InverseModel<double> nan_model;
  nan_model.f0(1) = kNaN;
  EXPECT_EQ(canonicalise(nan_model, out), Status::kNonFiniteInput);
  nan_model = InverseModel<double>{};
  nan_model.K(2, 0) = kNaN;
  EXPECT_EQ(canonicalise(nan_model, out), Status::kNonFiniteInput);

  InverseModel<double> singular;
  singular.K = Eigen::Vector3d(1.0, 1.0, 0.0).asDiagonal();
  EXPECT_EQ(canonicalise(singular, out), Status::kSingularModel);

  ForwardModel<double> forward_out;
  ForwardModel<double> singular_forward;
  singular_forward.Ka.setZero();
  EXPECT_EQ(canonicalise(singular_forward, forward_out), Status::kSingularModel);
}

TEST(Gauge, RefusesNumericallySingularModels) {
  // Rank 2 (row 3 = row 1 + row 2), but the QR's last pivot comes out as rounding noise, not an
  // exact zero. The contract says kSingularModel when K is singular.
  InverseModel<double> singular;
  singular.K << 1, 2, 3, 4, 5, 6, 5, 7, 9;
  InverseModel<double> out;
  EXPECT_EQ(canonicalise(singular, out), Status::kSingularModel);
}

TEST(Gauge, FloatCanonicalFormIsRotationInvariant) {
  TestRandom random(14);
  for (int trial = 0; trial < 50; ++trial) {
    const InverseModel<double> in = random_inverse(random);
    const Eigen::Matrix3d R = random.rotation();
    InverseModel<float> a{in.K.cast<float>(), in.f0.cast<float>()};
    InverseModel<float> b{(R * in.K).cast<float>(), (R * in.f0).cast<float>()};
    InverseModel<float> ca;
    InverseModel<float> cb;
    ASSERT_EQ(canonicalise(a, ca), Status::kOk);
    ASSERT_EQ(canonicalise(b, cb), Status::kOk);
    EXPECT_TRUE(is_canonical(ca, 1e-6f));
    EXPECT_LT((ca.K - cb.K).cwiseAbs().maxCoeff(), 1e-5f);
    EXPECT_LT((ca.f0 - cb.f0).cwiseAbs().maxCoeff(), 1e-5f);
  }
}

}  // namespace
}  // namespace psocal
