#include "psocal/firmware/record_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace psocal::firmware {
namespace {

// A forward model with every upper-triangle entry distinct, so a swapped index shows.
ForwardModel<double> distinct_forward() {
  ForwardModel<double> f;
  f.Ka << 560000.0, 11.0, 12.0, 0.0, 561000.0, 13.0, 0.0, 0.0, 562000.0;
  f.Da << -3000.0, 11000.0, 6000.0;
  return f;
}

NominalSensor<double> nominal() {
  NominalSensor<double> n;
  n.scale = Vec3<double>(560000.0, 560000.0, 560000.0);
  n.zero_g = Vec3<double>(0.0, 10000.0, 5000.0);
  return n;  // tolerance 0.15, cross-axis 0.05, bias 0.1 g
}

TEST(RecordModel, KaIndexIsTheUpperTriangleRowByRow) {
  EXPECT_EQ(ka_index(0, 0), 0);
  EXPECT_EQ(ka_index(0, 1), 1);
  EXPECT_EQ(ka_index(0, 2), 2);
  EXPECT_EQ(ka_index(1, 1), 3);
  EXPECT_EQ(ka_index(1, 2), 4);
  EXPECT_EQ(ka_index(2, 2), 5);
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) EXPECT_EQ(ka_row(ka_index(i, j)), i) << i << j;
  }
}

TEST(RecordModel, RecordOfPacksTheModelSigmasQualityAndTemperatures) {
  CalibrationResult<double> result;
  result.forward = distinct_forward();
  QualityReport<double> quality;
  quality.sigma_forward.Ka << 1.0, 2.0, 3.0, 0.0, 4.0, 5.0, 0.0, 0.0, 6.0;
  quality.sigma_forward.Da << 7.0, 8.0, 9.0;
  quality.residual_rms_ug = 42.5;
  quality.condition = 25.0;
  quality.failures = 0x04;
  quality.poses = 14;
  TemperatureRange temperatures;
  temperatures.extend(21.5f);
  temperatures.extend(24.25f);

  const CalibrationRecord r = record_of(result, quality, temperatures);
  const double ka[6] = {560000.0, 11.0, 12.0, 561000.0, 13.0, 562000.0};
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(r.Ka[k], ka[k]) << k;
    EXPECT_EQ(r.sigma_Ka[k], static_cast<float>(k + 1)) << k;
  }
  EXPECT_EQ(r.Da[0], -3000.0);
  EXPECT_EQ(r.Da[1], 11000.0);
  EXPECT_EQ(r.Da[2], 6000.0);
  EXPECT_EQ(r.sigma_Da[2], 9.0f);
  EXPECT_EQ(r.residual_rms_ug, 42.5f);
  EXPECT_EQ(r.condition, 25.0f);
  EXPECT_EQ(r.verdict, 0x04);
  EXPECT_EQ(r.poses, 14);
  EXPECT_EQ(r.temperature_min_c, 21.5f);
  EXPECT_EQ(r.temperature_max_c, 24.25f);
  EXPECT_EQ(r.write_counter, 0u);  // the store sets it
  EXPECT_EQ(validate(r), Status::kOk);
}

TEST(RecordModel, RecordOfWithoutTemperaturesLeavesThemUnknown) {
  CalibrationResult<double> result;
  result.forward = distinct_forward();
  const CalibrationRecord r = record_of(result, QualityReport<double>{}, TemperatureRange{});
  EXPECT_FALSE(has_temperature(r));
}

TEST(RecordModel, ForwardOfARecordIsTheModelItWasMadeOf) {
  CalibrationResult<float> result;
  result.forward.Ka = distinct_forward().Ka.cast<float>();
  result.forward.Da = distinct_forward().Da.cast<float>();
  const ForwardModel<float> back =
      forward_of<float>(record_of(result, QualityReport<float>{}, TemperatureRange{}));
  EXPECT_EQ(back.Ka, result.forward.Ka);  // zero below the diagonal too
  EXPECT_EQ(back.Da, result.forward.Da);
}

TEST(RecordModel, ForwardOfValuesReadsKaThenDa) {
  const double values[kThermalParameters] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  const ForwardModel<double> f = forward_of<double>(values);
  Mat3<double> ka;
  ka << 1, 2, 3, 0, 4, 5, 0, 0, 6;
  EXPECT_EQ(f.Ka, ka);
  EXPECT_EQ(f.Da, Vec3<double>(7, 8, 9));
}

TEST(RecordModel, InverseOfIsTheInverseOfTheStoredForwardModel) {
  CalibrationResult<double> result;
  result.forward = distinct_forward();
  const CalibrationRecord r = record_of(result, QualityReport<double>{}, TemperatureRange{});
  InverseModel<double> expected;
  ASSERT_EQ(to_inverse(distinct_forward(), expected), Status::kOk);
  InverseModel<double> inverse;
  ASSERT_EQ(inverse_of(r, inverse), Status::kOk);
  EXPECT_EQ(inverse.K, expected.K);
  EXPECT_EQ(inverse.f0, expected.f0);
  // Counts of 1 g along x give back 1 g along x.
  const Vec3<double> counts = distinct_forward().Ka * Vec3<double>(1, 0, 0) + distinct_forward().Da;
  EXPECT_NEAR((apply(inverse, counts) - Vec3<double>(1, 0, 0)).norm(), 0.0, 1e-12);
}

TEST(RecordModel, InverseOfASingularRecordFailsAndLeavesTheOutputAlone) {
  CalibrationRecord r;  // Ka all zero
  InverseModel<double> inverse;
  inverse.f0 = Vec3<double>(1, 2, 3);
  EXPECT_EQ(inverse_of(r, inverse), Status::kSingularModel);
  EXPECT_EQ(inverse.f0, Vec3<double>(1, 2, 3));
}

TEST(RecordModel, WithinNominalAllowsTwiceTheSearchBoxAndNoMore) {
  CalibrationResult<double> result;
  result.forward = distinct_forward();
  result.forward.Da << 0.0, 10000.0, 5000.0;
  const CalibrationRecord good = record_of(result, QualityReport<double>{}, TemperatureRange{});
  EXPECT_TRUE(within_nominal(good, nominal()));

  CalibrationRecord scale = good;
  scale.Ka[ka_index(1, 1)] = 560000.0 * 1.29;  // within 2 x 0.15
  EXPECT_TRUE(within_nominal(scale, nominal()));
  scale.Ka[ka_index(1, 1)] = 560000.0 * 1.31;
  EXPECT_FALSE(within_nominal(scale, nominal()));

  CalibrationRecord cross = good;
  cross.Ka[ka_index(1, 2)] = 0.099 * 560000.0;  // within 2 x 0.05 of the scale
  EXPECT_TRUE(within_nominal(cross, nominal()));
  cross.Ka[ka_index(1, 2)] = -0.101 * 560000.0;
  EXPECT_FALSE(within_nominal(cross, nominal()));

  CalibrationRecord bias = good;
  bias.Da[2] = 5000.0 + 0.199 * 560000.0;  // within 2 x 0.1 g
  EXPECT_TRUE(within_nominal(bias, nominal()));
  bias.Da[2] = 5000.0 - 0.201 * 560000.0;
  EXPECT_FALSE(within_nominal(bias, nominal()));
}

}  // namespace
}  // namespace psocal::firmware
