#include "psocal/static_detector.hpp"

#include "synthetic_stream.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace psocal {
namespace {

using testing::StreamWriter;

constexpr double kScale = 4000.0;  // counts per g, like a 16-bit MEMS output

StreamWriter adc_writer(double noise_counts) {
  StreamWriter w;
  w.sensor.Ka = Eigen::Matrix3d::Identity() * kScale;
  w.sensor.Da = Eigen::Vector3d::Constant(32768.0);
  w.noise_counts = noise_counts;
  return w;
}

DetectorConfig<double> adc_config() {
  DetectorConfig<double> c;
  c.kind = SampleKind::kLevel;
  c.scale = Vec3<double>::Constant(kScale);
  c.window = 25;
  c.enter_ug = 3000;
  c.exit_ug = 6000;
  c.min_dwell_s = 1.0;
  return c;
}

std::vector<PoseObservation<double>> run(StaticDetector<double>& d,
                                         const std::vector<CountSample>& samples) {
  std::vector<PoseObservation<double>> poses;
  for (const CountSample& s : samples) {
    if (d.push(s) == DetectorEvent::kPose) poses.push_back(d.pose());
  }
  if (d.flush() == DetectorEvent::kPose) poses.push_back(d.pose());
  return poses;
}

TEST(StaticDetector, FindsExactlyTheDwellsBetweenRotations) {
  StreamWriter w = adc_writer(3.0);
  const Eigen::Vector3d ups[] = {{0, 0, 1}, {1, 0, 0}, {0, -1, 0}, {-1, 1, 0}};
  w.dwell(ups[0], 5.0);
  w.rotate(ups[0], ups[1], 1.5);
  w.dwell(ups[1], 4.0);
  w.rotate(ups[1], ups[2], 1.5);
  w.dwell(ups[2], 3.0);
  w.rotate(ups[2], ups[3], 1.0);
  w.dwell(ups[3], 6.0);
  StaticDetector<double> d;
  ASSERT_EQ(d.configure(adc_config()), Status::kOk);
  const auto poses = run(d, w.samples);
  ASSERT_EQ(poses.size(), 4u);
  const double dwell[] = {5.0, 4.0, 3.0, 6.0};
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector3d expected = w.sensor.Ka * ups[i].normalized() + w.sensor.Da;
    for (int a = 0; a < 3; ++a) {
      // Rounding to integer counts adds at most half a count of bias per axis.
      EXPECT_NEAR(poses[i].mean(a), expected(a), 5 * poses[i].standard_error(a) + 0.5)
          << "pose " << i << " axis " << a;
      EXPECT_NEAR(poses[i].standard_error(a), 3.0 / std::sqrt(poses[i].samples), 0.5);
    }
    // The window trailing each dwell is dropped; the rest of the dwell is kept (plus the
    // rotation's last sample, which is already at rest in the new pose).
    EXPECT_LE(poses[i].duration_s, dwell[i] + w.dt + 1e-9);
    EXPECT_GE(poses[i].duration_s, dwell[i] - 0.5);
  }
}

TEST(StaticDetector, ASequenceGapEndsTheInterval) {
  StreamWriter w = adc_writer(2.0);
  w.dwell({0, 0, 1}, 3.0);
  w.gap(5);
  w.dwell({0, 0, 1}, 3.0);
  StaticDetector<double> d;
  ASSERT_EQ(d.configure(adc_config()), Status::kOk);
  const auto poses = run(d, w.samples);
  EXPECT_EQ(d.gaps(), 1u);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_LT(poses[0].duration_s, 3.0 - 0.2);  // the window before the gap is discarded
}

TEST(StaticDetector, DwellsShorterThanTheMinimumAreCountedNotReported) {
  StreamWriter w = adc_writer(2.0);
  w.dwell({0, 0, 1}, 0.8);
  w.rotate({0, 0, 1}, {1, 0, 0}, 1.0);
  w.dwell({1, 0, 0}, 3.0);
  StaticDetector<double> d;
  ASSERT_EQ(d.configure(adc_config()), Status::kOk);
  const auto poses = run(d, w.samples);
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_GT(poses[0].mean(0), 32768.0 + 0.9 * kScale);
  EXPECT_EQ(d.short_intervals(), 1u);
}

TEST(StaticDetector, NoiseAboveTheThresholdIsNeverStatic) {
  StreamWriter w = adc_writer(0.01 * kScale);  // 10 mg per sample, above the 6 mg exit level
  w.dwell({0, 0, 1}, 5.0);
  StaticDetector<double> d;
  ASSERT_EQ(d.configure(adc_config()), Status::kOk);
  EXPECT_TRUE(run(d, w.samples).empty());
}

TEST(StaticDetector, PulseCountsBecomeRatesInCountsPerSecond) {
  StreamWriter w;
  w.kind = SampleKind::kAccumulated;
  w.sensor.Ka = Eigen::Matrix3d::Identity() * 5.6e5;
  w.sensor.Da = Eigen::Vector3d(-3083.2, 11723.0, 6015.5);
  w.dt = 0.01;
  w.dwell({0, 0, 1}, 4.0);
  DetectorConfig<double> c = adc_config();
  c.kind = SampleKind::kAccumulated;
  c.scale = Vec3<double>::Constant(5.6e5);
  c.enter_ug = 300;  // quantisation of a 10 ms gate is 100 counts/s, about 180 micro-g
  c.exit_ug = 600;
  StaticDetector<double> d;
  ASSERT_EQ(d.configure(c), Status::kOk);
  const auto poses = run(d, w.samples);
  ASSERT_EQ(poses.size(), 1u);
  const Eigen::Vector3d expected = w.sensor.Da + Eigen::Vector3d(0, 0, 5.6e5);
  // Carried fractions make the mean exact to one count over the whole interval.
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(poses[0].mean(a), expected(a), 1.0 / poses[0].duration_s + 1e-6);
  }
}

TEST(StaticDetector, InvalidSamplesAreRejectedWithoutEffect) {
  StaticDetector<double> d;
  ASSERT_EQ(d.configure(adc_config()), Status::kOk);
  CountSample zero_interval;
  zero_interval.interval_us = 0;
  EXPECT_EQ(d.push(zero_interval), DetectorEvent::kRejected);
  EXPECT_EQ(d.rejected(), 1u);
  EXPECT_FALSE(d.is_static());
}

TEST(StaticDetector, RefusesBadConfiguration) {
  StaticDetector<double> d;
  DetectorConfig<double> c = adc_config();
  c.window = 1;
  EXPECT_EQ(d.configure(c), Status::kInvalidArgument);
  c = adc_config();
  c.window = kMaxDetectorWindow + 1;
  EXPECT_EQ(d.configure(c), Status::kInvalidArgument);
  c = adc_config();
  c.exit_ug = c.enter_ug / 2;
  EXPECT_EQ(d.configure(c), Status::kInvalidArgument);
  c = adc_config();
  c.scale(1) = 0;
  EXPECT_EQ(d.configure(c), Status::kZeroNorm);
  c = adc_config();
  c.enter_ug = std::nan("");
  EXPECT_EQ(d.configure(c), Status::kNonFiniteInput);
}

}  // namespace
}  // namespace psocal

namespace psocal {
namespace {

TEST(StaticDetector, AMaximumDwellReportsPosesWithoutWaitingForMotion) {
  testing::StreamWriter w;
  w.sensor.Ka = Eigen::Matrix3d::Identity() * 4000.0;
  w.sensor.Da = Eigen::Vector3d::Constant(32768.0);
  w.noise_counts = 2.0;
  w.dwell({0, 0, 1}, 7.0);
  DetectorConfig<double> c;
  c.kind = SampleKind::kLevel;
  c.scale = Vec3<double>::Constant(4000.0);
  c.max_dwell_s = 3.0;
  StaticDetector<double> d;
  ASSERT_EQ(d.configure(c), Status::kOk);
  int poses = 0;
  for (const CountSample& s : w.samples) {
    if (d.push(s) == DetectorEvent::kPose) {
      ++poses;
      EXPECT_NEAR(d.pose().duration_s, 3.0, 0.011);
    }
  }
  EXPECT_EQ(poses, 2);  // 7 s less the window: two full 3 s intervals
  EXPECT_TRUE(d.is_static());
  c.max_dwell_s = 0.5;  // shorter than min_dwell_s
  EXPECT_EQ(d.configure(c), Status::kInvalidArgument);
}

}  // namespace
}  // namespace psocal
