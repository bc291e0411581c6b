// The seed's Table 2 scenario end to end: the calibrator (swarm + polish), the swarm alone, the
// paper's Newton baseline, and the calibrator in float.
#include "psocal/calibrator.hpp"
#include "psocal/gauge.hpp"
#include "psocal/newton.hpp"
#include "table2_fixture.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace psocal {
namespace {

using test::relative_error;

// The nine observable numbers of a canonical forward model: the upper triangle of Ka, then Da.
template <typename Scalar>
std::array<double, 9> canonical_nine(const ForwardModel<Scalar>& m) {
  return {static_cast<double>(m.Ka(0, 0)), static_cast<double>(m.Ka(0, 1)),
          static_cast<double>(m.Ka(0, 2)), static_cast<double>(m.Ka(1, 1)),
          static_cast<double>(m.Ka(1, 2)), static_cast<double>(m.Ka(2, 2)),
          static_cast<double>(m.Da(0)),    static_cast<double>(m.Da(1)),
          static_cast<double>(m.Da(2))};
}

constexpr const char* kNineNames[9] = {"Ka11", "Ka12", "Ka13", "Ka22", "Ka23",
                                       "Ka33", "Dax",  "Day",  "Daz"};

ForwardModel<double> canonical_truth() {
  ForwardModel<double> truth;
  EXPECT_EQ(canonicalise(sim::table2_truth(), truth), Status::kOk);
  return truth;
}

// Relative error of each canonical parameter, and the largest.
template <typename Scalar>
std::array<double, 9> relative_errors(const ForwardModel<Scalar>& estimate, double* largest) {
  const auto truth = canonical_nine(canonical_truth());
  const auto got = canonical_nine(estimate);
  std::array<double, 9> errors{};
  *largest = 0;
  for (std::size_t k = 0; k < 9; ++k) {
    errors[k] = relative_error(got[k], truth[k]);
    *largest = std::max(*largest, errors[k]);
  }
  return errors;
}

template <typename Scalar>
void print_errors(const char* label, const ForwardModel<Scalar>& estimate) {
  double largest = 0;
  const auto errors = relative_errors(estimate, &largest);
  std::printf("%s: largest relative error %.3g\n ", label, largest);
  for (std::size_t k = 0; k < 9; ++k) std::printf(" %s %.2g", kNineNames[k], errors[k]);
  std::printf("\n");
}

using Table2 = test::Table2Fixture;

void expect_recovers_table2(const CalibrationResult<double>& result, double tolerance) {
  const auto truth = canonical_nine(canonical_truth());
  const auto got = canonical_nine(result.forward);
  for (std::size_t k = 0; k < 9; ++k) {
    EXPECT_LT(relative_error(got[k], truth[k]), tolerance)
        << kNineNames[k] << ": " << got[k] << " vs " << truth[k];
  }
  // Independent of the canonical form: the gauge invariants against the raw truth.
  const ForwardModel<double> raw = sim::table2_truth();
  const Eigen::Matrix3d KaKaT = raw.Ka * raw.Ka.transpose();
  const Eigen::Matrix3d got_KaKaT = result.forward.Ka * result.forward.Ka.transpose();
  EXPECT_LT((got_KaKaT - KaKaT).cwiseAbs().maxCoeff(), 10 * tolerance * KaKaT.maxCoeff());
  EXPECT_LT((result.forward.Da - raw.Da).cwiseAbs().maxCoeff(), tolerance * raw.Da.norm());
  // Every reported model is canonical.
  EXPECT_EQ(result.forward.Ka(1, 0), 0.0);
  EXPECT_EQ(result.forward.Ka(2, 0), 0.0);
  EXPECT_EQ(result.forward.Ka(2, 1), 0.0);
  EXPECT_TRUE(is_canonical(result.inverse, 1e-12));
  EXPECT_TRUE(is_canonical(InverseModel<double>{result.normalised.K, result.normalised.f0}, 1e-12));
  // The three forms agree: forward undoes inverse, and normalised is inverse in nominal units.
  EXPECT_LT(
      (result.inverse.K * result.forward.Ka - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
      1e-12);
  for (const Eigen::Vector3d& u : twelve_position_schedule<double>()) {
    EXPECT_LT(std::abs(apply(result.inverse, predict(raw, u)).norm() - 1.0), 10 * tolerance);
  }
}

TEST_F(Table2, CalibratorRecoversTheNineParametersGaugeFixed) {
  Calibrator<double> calibrator;
  CalibratorConfig<double> config;  // the paper's method: swarm in the gauge-fixed nine, polish
  config.search = Search::kSwarm;
  ASSERT_EQ(config.space, Parameterization::kGaugeFixed9);
  ASSERT_TRUE(config.polish);
  ASSERT_EQ(calibrator.start(problem_, config, 1), Status::kOk);
  EXPECT_EQ(calibrator.run(), Status::kOk);
  const CalibrationResult<double>& result = calibrator.result();
  EXPECT_EQ(calibrator.phase(), CalibrationPhase::kDone);
  EXPECT_EQ(result.status, Status::kOk);
  print_errors("calibrator, gauge-fixed 9, double", result.forward);
  expect_recovers_table2(result, 1e-9);
  EXPECT_LT(result.cost, 1e-24);
  EXPECT_GT(result.polish_iterations, 0u);
  EXPECT_GT(result.swarm_iterations, 0u);
  EXPECT_GE(result.evaluations,
            static_cast<std::uint32_t>(kSwarmSize) * (result.swarm_iterations + 1));
}

TEST_F(Table2, CalibratorRecoversTheNineParametersFull12) {
  Calibrator<double> calibrator;
  CalibratorConfig<double> config;
  config.search = Search::kSwarm;
  config.space = Parameterization::kFull12;
  ASSERT_EQ(calibrator.start(problem_, config, 2), Status::kOk);
  EXPECT_EQ(calibrator.run(), Status::kOk);
  print_errors("calibrator, full 12, double", calibrator.result().forward);
  expect_recovers_table2(calibrator.result(), 1e-9);
}

TEST_F(Table2, CalibratorIsDeterministicPerSeed) {
  CalibratorConfig<double> config;
  config.search = Search::kSwarm;
  config.polish = false;
  Calibrator<double> a;
  Calibrator<double> b;
  ASSERT_EQ(a.start(problem_, config, 77), Status::kOk);
  ASSERT_EQ(b.start(problem_, config, 77), Status::kOk);
  a.run();
  b.run();
  EXPECT_EQ(a.result().forward.Ka, b.result().forward.Ka);
  EXPECT_EQ(a.result().forward.Da, b.result().forward.Da);
  EXPECT_EQ(a.result().evaluations, b.result().evaluations);
}

CalibratorConfig<double> swarm_only(Parameterization search) {
  CalibratorConfig<double> config;
  config.search = Search::kSwarm;
  config.space = search;
  config.polish = false;
  config.swarm.max_iterations = 1500;
  config.swarm.schedule_iterations = 1500;
  config.swarm.stagnation_iterations = 1000000;
  return config;
}

TEST_F(Table2, SwarmAloneReachesOnePartPerMillionGaugeFixed) {
  Calibrator<double> calibrator;
  ASSERT_EQ(calibrator.start(problem_, swarm_only(Parameterization::kGaugeFixed9), 3), Status::kOk);
  EXPECT_EQ(calibrator.run(), Status::kOk);
  const CalibrationResult<double>& result = calibrator.result();
  print_errors("swarm alone, gauge-fixed 9, double", result.forward);
  EXPECT_EQ(result.polish_iterations, 0u);
  EXPECT_EQ(result.swarm_stop, SwarmStop::kIterationLimit);
  EXPECT_EQ(result.swarm_iterations, 1500u);
  EXPECT_EQ(result.evaluations, static_cast<std::uint32_t>(kSwarmSize) * 1501u);
  expect_recovers_table2(result, 1e-6);
}

TEST_F(Table2, SwarmAloneReachesOnePartPerMillionFull12) {
  Calibrator<double> calibrator;
  ASSERT_EQ(calibrator.start(problem_, swarm_only(Parameterization::kFull12), 4), Status::kOk);
  EXPECT_EQ(calibrator.run(), Status::kOk);
  print_errors("swarm alone, full 12, double", calibrator.result().forward);
  expect_recovers_table2(calibrator.result(), 1e-6);
}

TEST_F(Table2, PhasesAndProgressAdvanceStepByStep) {
  Calibrator<double> calibrator;
  EXPECT_EQ(calibrator.phase(), CalibrationPhase::kIdle);
  EXPECT_EQ(calibrator.progress_percent(), 0u);
  EXPECT_EQ(calibrator.step(), CalibrationPhase::kIdle);  // nothing started: nothing to do
  CalibratorConfig<double> paper;
  paper.search = Search::kSwarm;
  ASSERT_EQ(calibrator.start(problem_, paper, 5), Status::kOk);
  EXPECT_EQ(calibrator.phase(), CalibrationPhase::kClosedForm);
  EXPECT_EQ(calibrator.result().status, Status::kBadState);  // no result yet
  unsigned previous = 0;
  bool saw_polish = false;
  int steps = 0;
  while (calibrator.running()) {
    const CalibrationPhase phase = calibrator.step();
    saw_polish = saw_polish || phase == CalibrationPhase::kPolish;
    EXPECT_GE(calibrator.progress_percent(), previous);
    EXPECT_LE(calibrator.progress_percent(), 100u);
    previous = calibrator.progress_percent();
    ASSERT_LT(++steps, 100000);
  }
  EXPECT_TRUE(saw_polish);
  EXPECT_EQ(calibrator.phase(), CalibrationPhase::kDone);
  EXPECT_EQ(calibrator.progress_percent(), 100u);
  // The swarm state is visible for traces.
  EXPECT_EQ(calibrator.swarm().dimension(), 9);
  EXPECT_EQ(calibrator.swarm().iterations(), calibrator.result().swarm_iterations);
  // step() after the end changes nothing.
  const Eigen::Matrix3d Ka = calibrator.result().forward.Ka;
  EXPECT_EQ(calibrator.step(), CalibrationPhase::kDone);
  EXPECT_EQ(calibrator.result().forward.Ka, Ka);
}

TEST_F(Table2, AbortDropsTheRun) {
  Calibrator<double> calibrator;
  ASSERT_EQ(calibrator.start(problem_, CalibratorConfig<double>{}, 6), Status::kOk);
  calibrator.step();
  calibrator.abort();
  EXPECT_EQ(calibrator.phase(), CalibrationPhase::kIdle);
  EXPECT_EQ(calibrator.result().status, Status::kBadState);
  EXPECT_EQ(calibrator.step(), CalibrationPhase::kIdle);
  EXPECT_EQ(calibrator.run(), Status::kBadState);
  // A fresh start after an abort works.
  ASSERT_EQ(calibrator.start(problem_, CalibratorConfig<double>{}, 6), Status::kOk);
  EXPECT_EQ(calibrator.run(), Status::kOk);
}

TEST(Calibrator, RefusesAnEmptyProblem) {
  CalibrationProblem<double> empty;
  Calibrator<double> calibrator;
  EXPECT_EQ(calibrator.start(empty, CalibratorConfig<double>{}, 0), Status::kBadState);
  EXPECT_EQ(calibrator.phase(), CalibrationPhase::kIdle);
  EXPECT_EQ(calibrator.run(), Status::kBadState);
  // A problem emptied by a refused set() is just as empty.
  const auto counts = test::table2_counts<double>();
  CalibrationProblem<double> refused;
  ASSERT_EQ(refused.set(test::span_of(counts), sim::table2_nominal()), Status::kOk);
  ASSERT_EQ(refused.set({counts.data(), 3}, sim::table2_nominal()), Status::kTooFewPoses);
  EXPECT_EQ(calibrator.start(refused, CalibratorConfig<double>{}, 0), Status::kBadState);
}

// Found by the calibrator fuzz target: with the polish off, one pose of enormous (finite)
// counts made the cost overflow, and the result was still ok.
TEST(Calibrator, NeverOkWithANonFiniteCost) {
  auto counts = test::table2_counts<double>();
  counts[3] = Vec3<double>(1e200, 0, 0);
  CalibrationProblem<double> problem;
  ASSERT_EQ(problem.set(test::span_of(counts), sim::table2_nominal()), Status::kOk);
  CalibratorConfig<double> config;
  config.polish = false;
  Calibrator<double> calibrator;
  ASSERT_EQ(calibrator.start(problem, config, 1), Status::kOk);
  EXPECT_EQ(calibrator.run(), Status::kDiverged);
  EXPECT_EQ(calibrator.phase(), CalibrationPhase::kFailed);
}

TEST_F(Table2, RefusesBadConfigurations) {
  Calibrator<double> calibrator;
  CalibratorConfig<double> config;
  config.swarm.c1 = 2.0;
  config.swarm.c2 = 2.0;
  EXPECT_EQ(calibrator.start(problem_, config, 0), Status::kUnstableCoefficients);
  EXPECT_EQ(calibrator.phase(), CalibrationPhase::kIdle);
  config = CalibratorConfig<double>{};
  config.swarm.max_iterations = 0;
  EXPECT_EQ(calibrator.start(problem_, config, 0), Status::kInvalidArgument);
  // A zero polish budget is reported when the polish would start.
  config = CalibratorConfig<double>{};
  config.polish_config.max_iterations = 0;
  const Status started = calibrator.start(problem_, config, 0);
  if (started == Status::kOk) {
    EXPECT_EQ(calibrator.run(), Status::kInvalidArgument);
    EXPECT_EQ(calibrator.phase(), CalibrationPhase::kFailed);
  } else {
    EXPECT_EQ(started, Status::kInvalidArgument);
  }
}

TEST_F(Table2, CalibratorWithNoiseStaysWithinTheNoise) {
  // 1e-5 g of white noise on each count average: the estimate must land near the truth, far
  // inside the data-sheet tolerances, and its cost must be no worse than the truth's.
  test::TestRandom random(40);
  auto noisy = counts_;
  for (auto& pose : noisy) {
    for (int a = 0; a < 3; ++a) pose(a) += random.normal(1e-5 * 5.6e5);
  }
  CalibrationProblem<double> problem;
  ASSERT_EQ(problem.set(test::span_of(noisy), sim::table2_nominal()), Status::kOk);
  Calibrator<double> calibrator;
  ASSERT_EQ(calibrator.start(problem, CalibratorConfig<double>{}, 7), Status::kOk);
  EXPECT_EQ(calibrator.run(), Status::kOk);
  print_errors("calibrator with 1e-5 g noise, double", calibrator.result().forward);
  const auto truth = canonical_nine(canonical_truth());
  const auto got = canonical_nine(calibrator.result().forward);
  for (const std::size_t k : {0u, 3u, 5u}) EXPECT_LT(relative_error(got[k], truth[k]), 1e-4);
  for (const std::size_t k : {6u, 7u, 8u}) EXPECT_NEAR(got[k], truth[k], 1e-4 * 5.6e5);
  InverseModel<double> true_inverse;
  ASSERT_EQ(to_inverse(sim::table2_truth(), true_inverse), Status::kOk);
  EXPECT_LE(calibrator.result().cost, problem.cost(problem.to_normalised(true_inverse)));
}

// ---- the paper's Newton baseline ------------------------------------------------------------

TEST_F(Table2, NewtonBaselineSeesTheRankNineJacobian) {
  NewtonResult<double> result;
  const Status status = newton_solve(problem_, NewtonConfig<double>{}, result);
  EXPECT_EQ(status, result.status);
  std::printf("Newton, noiseless: status %s, iterations %u, rank %d, cost %.3g\n",
              to_string(status), result.iterations, result.jacobian_rank, result.cost);
  // The rotation gauge leaves three of the twelve directions unobserved.
  EXPECT_EQ(result.jacobian_rank, 9);
  EXPECT_GT(result.iterations, 0u);
  EXPECT_EQ(result.evaluations, result.iterations + 1);
  if (status == Status::kOk) {
    // Converged: its model must fit the poses; canonicalised it must be the truth.
    EXPECT_LT(result.cost, 1e-24);
    InverseModel<double> canonical;
    ASSERT_EQ(canonicalise(problem_.to_physical(result.model), canonical), Status::kOk);
    ForwardModel<double> forward;
    ASSERT_EQ(to_forward(canonical, forward), Status::kOk);
    print_errors("Newton, noiseless, canonicalised", forward);
    double largest = 0;
    relative_errors(forward, &largest);
    EXPECT_LT(largest, 1e-6);
  } else {
    EXPECT_TRUE(status == Status::kNotConverged || status == Status::kSingularJacobian ||
                status == Status::kDiverged)
        << to_string(status);
  }
}

TEST_F(Table2, NewtonBaselineWithNoiseIsHonest) {
  test::TestRandom random(41);
  auto noisy = counts_;
  for (auto& pose : noisy) {
    for (int a = 0; a < 3; ++a) pose(a) += random.normal(1e-5 * 5.6e5);
  }
  CalibrationProblem<double> problem;
  ASSERT_EQ(problem.set(test::span_of(noisy), sim::table2_nominal()), Status::kOk);
  NewtonResult<double> result;
  const Status status = newton_solve(problem, NewtonConfig<double>{}, result);
  std::printf("Newton, 1e-5 g noise: status %s, iterations %u, rank %d, cost %.3g\n",
              to_string(status), result.iterations, result.jacobian_rank, result.cost);
  EXPECT_EQ(result.jacobian_rank, 9);
  // Twelve noisy equations in nine observable unknowns cannot all hold to rounding, so the
  // baseline must not claim convergence; if it ever does, its fit must really be exact.
  if (status == Status::kOk) {
    EXPECT_LT(result.cost, 1e-24);
  } else {
    EXPECT_NE(status, Status::kOk);
    EXPECT_TRUE(std::isfinite(result.cost) || status == Status::kDiverged);
  }
  EXPECT_EQ(status, Status::kNotConverged) << to_string(status);
}

TEST_F(Table2, NewtonBaselineRefusesNonSquareSystems) {
  NewtonResult<double> result;
  const auto counts = test::table2_counts<double>();
  CalibrationProblem<double> nine;
  std::array<Vec3<double>, 9> subset = {counts[0], counts[1], counts[2], counts[3], counts[4],
                                        counts[5], counts[6], counts[8], counts[10]};
  ASSERT_EQ(nine.set(test::span_of(subset), sim::table2_nominal()), Status::kOk);
  EXPECT_EQ(newton_solve(nine, NewtonConfig<double>{}, result), Status::kTooFewPoses);
  std::array<Vec3<double>, 13> thirteen{};
  std::copy(counts.begin(), counts.end(), thirteen.begin());
  thirteen[12] = counts[6] * 1.01;
  CalibrationProblem<double> extra;
  ASSERT_EQ(extra.set(test::span_of(thirteen), sim::table2_nominal()), Status::kOk);
  EXPECT_EQ(newton_solve(extra, NewtonConfig<double>{}, result), Status::kInvalidArgument);
  NewtonConfig<double> no_budget;
  no_budget.max_iterations = 0;
  EXPECT_EQ(newton_solve(problem_, no_budget, result), Status::kInvalidArgument);
}

// ---- float ----------------------------------------------------------------------------------

TEST(Table2Float, CalibratorInFloatRecoversTheScalesAndBiases) {
  const auto counts = test::table2_counts<float>();
  CalibrationProblem<float> problem;
  ASSERT_EQ(problem.set(test::span_of(counts), test::table2_nominal_as<float>()), Status::kOk);
  Calibrator<float> calibrator;
  ASSERT_EQ(calibrator.start(problem, CalibratorConfig<float>{}, 1), Status::kOk);
  const Status status = calibrator.run();
  EXPECT_TRUE(status == Status::kOk || status == Status::kNotConverged) << to_string(status);
  EXPECT_EQ(calibrator.phase(), CalibrationPhase::kDone);
  const CalibrationResult<float>& result = calibrator.result();
  std::printf("float calibrator: status %s, swarm %u + polish %u iterations, cost %.3g\n",
              to_string(status), result.swarm_iterations, result.polish_iterations,
              static_cast<double>(result.cost));
  print_errors("calibrator, gauge-fixed 9, float", result.forward);
  const auto truth = canonical_nine(canonical_truth());
  const auto got = canonical_nine(result.forward);
  for (const std::size_t k : {0u, 3u, 5u, 6u, 7u, 8u}) {
    EXPECT_LT(relative_error(got[k], truth[k]), 1e-4) << kNineNames[k];
  }
  // The cross terms are ~1e-3 of the scale: judge them against the scale they perturb.
  for (const std::size_t k : {1u, 2u, 4u}) {
    EXPECT_NEAR(got[k], truth[k], 1e-5 * truth[0]) << kNineNames[k];
  }
}

}  // namespace
}  // namespace psocal
