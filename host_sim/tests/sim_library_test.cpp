// The simulator's building blocks, and a check that the noise model the success criterion
// assumes is the one the simulator produces.
#include "psocal/calibrator.hpp"
#include "psocal/gauge.hpp"
#include "psocal/sim/accelerometer.hpp"
#include "psocal/sim/chamber.hpp"
#include "psocal/sim/metrics.hpp"
#include "psocal/sim/poses.hpp"
#include "psocal/sim/random_sensor.hpp"
#include "psocal/sim/seeding.hpp"
#include "psocal/sim/table2.hpp"
#include "psocal/sim/thermal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <memory>

namespace psocal::sim {
namespace {

AccelerometerConfig ideal_table2() {
  AccelerometerConfig config;
  config.truth = table2_truth();
  config.quantise = false;
  return config;
}

TEST(SimulatedAccelerometer, NoiseFreeIdealRatesFollowTheModel) {
  SimulatedAccelerometer sensor(ideal_table2(), 7);
  const Vec3<double> f(0.3, -0.5, 0.8);
  const std::optional<Vec3<double>> reading = sensor.read_gate(f);
  ASSERT_TRUE(reading.has_value());
  EXPECT_LT((*reading - predict(table2_truth(), f)).norm(), 1e-9);
}

TEST(SimulatedAccelerometer, CounterCarriesTheFractionalPulse) {
  AccelerometerConfig config = ideal_table2();
  config.quantise = true;
  config.gate_seconds = 0.01;
  SimulatedAccelerometer sensor(config, 3);
  const Vec3<double> f(0.0, 0.0, 1.0);
  const Vec3<double> rate = predict(config.truth, f);
  Vec3<double> pulses = Vec3<double>::Zero();
  constexpr int kGates = 100;
  for (int gate = 0; gate < kGates; ++gate) {
    const Vec3<double> reading = *sensor.read_gate(f);
    const Vec3<double> counted = reading * config.gate_seconds;
    EXPECT_LT((counted - counted.array().round().matrix()).norm(), 1e-6);  // whole pulses
    pulses += counted;
  }
  // Over many gates the total is short of the ideal by less than one pulse per axis.
  const Vec3<double> shortfall = rate * config.gate_seconds * kGates - pulses;
  EXPECT_GT(shortfall.minCoeff(), -1.0);
  EXPECT_LT(shortfall.maxCoeff(), 1.0);
}

TEST(SimulatedAccelerometer, FaultsStickScaleBiasAndDrop) {
  AccelerometerConfig config = ideal_table2();
  config.faults.scale = Vec3<double>(2.0, 1.0, 1.0);
  config.faults.bias = Vec3<double>(0.0, 10.0, 0.0);
  config.faults.stuck[2] = 42.0;
  SimulatedAccelerometer sensor(config, 1);
  const Vec3<double> f(1.0, 0.0, 0.0);
  const Vec3<double> ideal = predict(config.truth, f);
  const Vec3<double> reading = *sensor.read_gate(f);
  EXPECT_NEAR(reading(0), 2.0 * ideal(0), 1e-6);
  EXPECT_NEAR(reading(1), ideal(1) + 10.0, 1e-6);
  EXPECT_EQ(reading(2), 42.0);

  config.faults.drop_probability = 1.0;
  SimulatedAccelerometer dropping(config, 1);
  EXPECT_FALSE(dropping.read_gate(f).has_value());
  EXPECT_TRUE(std::isnan(dropping.observe_pose(f, 3)(0)));
}

TEST(SimulatedAccelerometer, RejectsBadConfiguration) {
  AccelerometerConfig config = ideal_table2();
  config.gate_seconds = 0.0;
  EXPECT_THROW(SimulatedAccelerometer(config, 1), std::invalid_argument);
  config = ideal_table2();
  config.noise = -1.0;
  EXPECT_THROW(SimulatedAccelerometer(config, 1), std::invalid_argument);
}

TEST(Poses, OrientationErrorStaysWithinItsBound) {
  Rng rng(5);
  const double bound = 10.0 * 3.14159265358979 / 180.0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3<double> up = Vec3<double>::UnitZ();
    const Vec3<double> moved = perturb_direction(up, bound, rng);
    EXPECT_NEAR(moved.norm(), 1.0, 1e-12);
    EXPECT_LE(std::acos(std::min(1.0, moved.dot(up))), bound + 1e-12);
  }
}

TEST(Poses, ScheduleObservationsAreReproducible) {
  AccelerometerConfig config = ideal_table2();
  config.noise = 50.0;
  config.quantise = true;
  const PoseOptions options{1.0, 0.1, 2};
  EXPECT_EQ(observe_schedule(config, options, 11), observe_schedule(config, options, 11));
  EXPECT_NE(observe_schedule(config, options, 11), observe_schedule(config, options, 12));
}

TEST(RandomSensor, StaysWithinItsBounds) {
  const NominalSensor<double> nominal = table2_nominal();
  const RandomSensorBounds bounds;
  Rng rng(9);
  for (int i = 0; i < 1000; ++i) {
    const RandomSensor s = random_sensor(nominal, bounds, rng);
    for (int axis = 0; axis < 3; ++axis) {
      const double scale = s.truth.Ka.row(axis).norm() / nominal.scale(axis);
      EXPECT_LE(std::abs(scale - 1.0), bounds.scale_error + 1e-12);
      // The sensing axis leans off its own frame axis by at most the two tilts combined.
      const double cosine = s.truth.Ka(axis, axis) / s.truth.Ka.row(axis).norm();
      EXPECT_LE(std::acos(cosine), std::sqrt(2.0) * bounds.misalignment + 1e-9);
      EXPECT_LE(std::abs(s.bias_g(axis)), bounds.bias);
    }
    EXPECT_LT((s.truth.Ka * s.bias_g - s.truth.Da).norm(), 1e-6);
    EXPECT_GE(s.noise_g, 0.0);
    EXPECT_LE(s.noise_g, bounds.noise_max);
  }
}

// The success criterion scales the Cramer-Rao bound by norm_residual_sigma(). If that sigma
// is right, the calibration errors divided by sqrt(CRB) have a root mean square near 1 (the
// estimator is close to efficient); a wrong quantisation variance (1/12 instead of 1/6) or a
// wrong noise unit would show as a ratio off by sqrt(2) or more.
double normalised_error_rms(double noise_counts, bool quantise) {
  AccelerometerConfig config;
  config.truth = table2_truth();
  config.noise = noise_counts;
  config.quantise = quantise;
  const NominalSensor<double> nominal = table2_nominal();
  const double sigma = norm_residual_sigma(config.truth, noise_counts, 1.0, 1, quantise);
  double sum = 0.0;
  int count = 0;
  for (std::uint64_t trial = 0; trial < 150; ++trial) {
    const auto counts = observe_schedule(config, PoseOptions{}, derive_seed(trial, 99));
    CalibrationProblem<double> problem;
    EXPECT_EQ(problem.set({counts.data(), counts.size()}, nominal), Status::kOk);
    const SuccessCriterion criterion = success_criterion(problem, config.truth, sigma);
    auto calibrator = std::make_unique<Calibrator<double>>();
    EXPECT_EQ(calibrator->start(problem, CalibratorConfig<double>{}, 1), Status::kOk);
    calibrator->run();
    std::array<double, kCanonicalParameters> theta{};
    pack(Parameterization::kGaugeFixed9, calibrator->result().normalised, theta.data());
    for (std::size_t i = 0; i < kCanonicalParameters; ++i) {
      // tolerance = 5 sqrt(CRB) + tiny terms, so this is the error in units of sqrt(CRB).
      const double z = 5.0 * (theta[i] - criterion.truth[i]) / criterion.tolerance[i];
      sum += z * z;
      ++count;
    }
  }
  return std::sqrt(sum / count);
}

TEST(SuccessCriterion, QuantisationVarianceMatchesTheCounter) {
  const double rms = normalised_error_rms(0.0, true);
  std::cout << "error / sqrt(CRB), root mean square: " << rms << "\n";
  EXPECT_GT(rms, 0.75);
  EXPECT_LT(rms, 1.25);
}

TEST(SuccessCriterion, WhiteNoiseVarianceMatchesTheSimulator) {
  const double rms = normalised_error_rms(100.0, false);
  std::cout << "error / sqrt(CRB), root mean square: " << rms << "\n";
  EXPECT_GT(rms, 0.75);
  EXPECT_LT(rms, 1.25);
}

// ---------------------------------------------------------------------------------------
// Temperature

TEST(Thermal, TheTruthDriftsByTheSensitivityAndNotAtTheReference) {
  const ForwardModel<double> truth = table2_truth();
  ThermalSensitivity s = linear_sensitivity(50.0, 30.0, 25.0);
  s.bias_ug[2] = Vec3<double>(0.01, 0, 0);  // a cubic term on x
  const ForwardModel<double> at_ref = truth_at(truth, s, 25.0);
  EXPECT_EQ(at_ref.Ka, truth.Ka);
  EXPECT_EQ(at_ref.Da, truth.Da);

  const ForwardModel<double> hot = truth_at(truth, s, 35.0);  // +10 K
  for (int i = 0; i < 3; ++i) {
    const double scale_ppm = (i == 2 ? -30.0 : 30.0) * 10.0;
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(hot.Ka(i, j), truth.Ka(i, j) * (1 + scale_ppm * 1e-6),
                  1e-12 * std::abs(truth.Ka(i, j)));
    }
  }
  // Bias: 500 ug on x (+10 ug from the cubic 0.01 * 1000), -500 on y, +500 on z, in counts
  // through each axis's own scale.
  EXPECT_NEAR(hot.Da(0) - truth.Da(0), truth.Ka(0, 0) * 510e-6, 1e-9 * truth.Ka(0, 0));
  EXPECT_NEAR(hot.Da(1) - truth.Da(1), -truth.Ka(1, 1) * 500e-6, 1e-9 * truth.Ka(1, 1));
  EXPECT_NEAR(hot.Da(2) - truth.Da(2), truth.Ka(2, 2) * 500e-6, 1e-9 * truth.Ka(2, 2));
  // What a calibrated reading of 1 g on z sees: 500 ug of bias and 300 ppm (300 ug) of scale.
  const Vec3<double> f(0, 0, 1);
  const Vec3<double> counts = predict(hot, f);
  const Vec3<double> reference_counts = predict(truth, f);
  EXPECT_NEAR((counts(2) - reference_counts(2)) / truth.Ka(2, 2), 500e-6 - 300e-6, 2e-6);
}

TEST(Thermal, AChamberRunRampsAndSoaksAtEachSetpoint) {
  const TemperatureProfile p = chamber_profile({25, -20, 60}, 2.0, 600);
  // Soak 600 s at 25, ramp 45 K at 2 K/min (1350 s), soak, ramp 80 K (2400 s), soak.
  EXPECT_DOUBLE_EQ(p.duration_s(), 600 + 1350 + 600 + 2400 + 600);
  EXPECT_DOUBLE_EQ(p.ambient_c(0), 25);
  EXPECT_DOUBLE_EQ(p.ambient_c(599), 25);
  EXPECT_DOUBLE_EQ(p.ambient_c(600 + 675), 2.5);  // half-way down
  EXPECT_DOUBLE_EQ(p.ambient_c(600 + 1350 + 300), -20);
  EXPECT_DOUBLE_EQ(p.ambient_c(600 + 1350 + 600 + 1200), 20);
  EXPECT_DOUBLE_EQ(p.ambient_c(1e9), 60) << "the last setpoint holds after the run";
  EXPECT_THROW(chamber_profile({}, 2.0, 600), std::invalid_argument);
  EXPECT_THROW(chamber_profile({25}, 0.0, 600), std::invalid_argument);
  EXPECT_THROW(chamber_profile({25}, 1.0, -1), std::invalid_argument);
}

TEST(Thermal, TheSensorWarmsUpAboveAmbientAfterPowerOn) {
  const TemperatureProfile p(20.0, {}, WarmUp{8.0, 300.0});
  EXPECT_DOUBLE_EQ(p.sensor_c(0), 20.0);
  EXPECT_NEAR(p.sensor_c(300), 20.0 + 8.0 * (1 - std::exp(-1.0)), 1e-12);
  EXPECT_NEAR(p.sensor_c(1e5), 28.0, 1e-9);
  EXPECT_DOUBLE_EQ(p.ambient_c(1e5), 20.0);
  EXPECT_THROW(TemperatureProfile(20.0, {}, WarmUp{8.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(TemperatureProfile(std::nan(""), {}), std::invalid_argument);
}

TEST(Thermal, AWarmUpFollowsItsPowerOnNotTheProfileStart) {
  // Powered on an hour into the profile: nothing before, the same curve shifted after.
  const TemperatureProfile p(-10.0, {}, WarmUp{6.0, 900.0, 3600.0});
  EXPECT_DOUBLE_EQ(p.sensor_c(0), -10.0);
  EXPECT_DOUBLE_EQ(p.sensor_c(3600), -10.0);
  EXPECT_NEAR(p.sensor_c(3600 + 900), -10.0 + 6.0 * (1 - std::exp(-1.0)), 1e-12);
  EXPECT_THROW(TemperatureProfile(20.0, {}, WarmUp{8.0, 300.0, std::nan("")}),
               std::invalid_argument);
}

TEST(Chamber, NormErrorIsZeroForTheTruthAndABiasOverRootThreeOnAverage) {
  const ForwardModel<double> truth = table2_truth();
  InverseModel<double> exact;
  ASSERT_EQ(to_inverse(truth, exact), Status::kOk);
  EXPECT_LT(norm_error_ug(truth, exact), 1e-3);
  // A 1 mg bias along x: |f| - 1 = -u_x 1e-3 to first order, and the mean of u_x^2 over the
  // 26 cube directions is 1/3, so the RMS is 1000 / sqrt(3) micro-g.
  ForwardModel<double> shifted = truth;
  shifted.Da += truth.Ka.col(0) * 1e-3;
  EXPECT_NEAR(norm_error_ug(shifted, exact), 1000.0 / std::sqrt(3.0), 1.0);
}

TEST(Chamber, TheEvaluatedModelIsTheCalibrationItsParametersDescribe) {
  ForwardModel<double> canonical;
  ASSERT_EQ(canonicalise(table2_truth(), canonical), Status::kOk);
  const auto p = canonical_parameters(canonical);
  ThermalEvaluation<double> e;
  for (int q = 0; q < kThermalParameters; ++q) e.value[q] = p[static_cast<std::size_t>(q)];
  InverseModel<double> inverse;
  ASSERT_EQ(to_inverse(e, inverse), Status::kOk);
  EXPECT_LT(norm_error_ug(table2_truth(), inverse), 1e-3);
  e.value[0] = 0.0;
  EXPECT_EQ(to_inverse(e, inverse), Status::kSingularModel);
}

TEST(Chamber, RefusesBadSettings) {
  ChamberSettings s;
  s.runs = 1;
  EXPECT_THROW(run_chamber(s), std::invalid_argument);
  s = ChamberSettings{};
  s.setpoints_c.clear();
  EXPECT_THROW(run_chamber(s), std::invalid_argument);
  s = ChamberSettings{};
  s.noise_ug = 0.0;
  EXPECT_THROW(run_chamber(s), std::invalid_argument);
}

}  // namespace
}  // namespace psocal::sim
