// The thermal model: polynomial orders chosen by the data (held-out and BIC), coefficients
// recovered within their noise, the range, clipping and the refusals.
#include "psocal/thermal_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace psocal {
namespace {

// The truth: each parameter a polynomial in (T - 25); noise of sigma on every point.
struct Truth {
  double c[kThermalParameters][4];
  double sigma[kThermalParameters];
};

Truth drifting_sensor() {
  // Ka 11 12 13 22 23 33, Da x y z of a 5.6e5 counts/g sensor: scale diagonals drift
  // 30 ppm/K (16.8 counts/K), Ka22 also curves; cross terms stay; the biases drift 50 ug/K
  // (28 counts/K), Daz with a cubic term. Sigmas as a 12-pose calibration gives them.
  Truth t{};
  const double ka = 5.6e5;
  const double c[kThermalParameters][4] = {
      {ka, 16.8, 0, 0},           {-235.75, 0, 0, 0},     {-692.85, 0, 0, 0},
      {ka * 1.005, 16.8, 0.5, 0}, {-267.72, 0, 0, 0},     {ka * 1.007, -16.8, 0, 0},
      {-3083.2, 28.0, 0, 0},      {11723.0, -28.0, 0, 0}, {6015.5, 28.0, 0, 0.004}};
  const double sigma[kThermalParameters] = {2.0, 1.0, 1.0, 2.0, 1.0, 2.0, 3.0, 3.0, 3.0};
  for (int q = 0; q < kThermalParameters; ++q) {
    for (int k = 0; k < 4; ++k) t.c[q][k] = c[q][k];
    t.sigma[q] = sigma[q];
  }
  return t;
}

double truth_at(const Truth& t, int q, double temperature_c) {
  const double dt = temperature_c - 25.0;
  return t.c[q][0] + dt * (t.c[q][1] + dt * (t.c[q][2] + dt * t.c[q][3]));
}

std::vector<ThermalPoint<double>> observe(const Truth& t, const std::vector<double>& temps,
                                          std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  std::vector<ThermalPoint<double>> points;
  for (double temperature : temps) {
    ThermalPoint<double> p;
    p.temperature_c = temperature;
    for (int q = 0; q < kThermalParameters; ++q) {
      p.value[q] = truth_at(t, q, temperature) + t.sigma[q] * unit(rng);
      p.sigma[q] = t.sigma[q];
    }
    points.push_back(p);
  }
  return points;
}

const std::vector<double> kChamber = {-20, -10, 0, 10, 20, 25, 30, 40, 50, 60};

TEST(ThermalModel, EachCriterionChoosesTheOrdersTheDriftHasAndRecoversIt) {
  const Truth truth = drifting_sensor();
  const std::uint8_t expected[kThermalParameters] = {1, 0, 0, 2, 0, 1, 1, 1, 3};
  for (OrderCriterion criterion : {OrderCriterion::kHeldOut, OrderCriterion::kBic}) {
    int agreed = 0, runs = 0;
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      const std::vector<ThermalPoint<double>> points = observe(truth, kChamber, seed);
      ThermalFitConfig<double> config;
      config.criterion = criterion;
      ThermalModel<double> model;
      ASSERT_EQ(fit_thermal_model(points.data(), points.size(), config, model), Status::kOk);
      EXPECT_EQ(model.min_c, -20.0);
      EXPECT_EQ(model.max_c, 60.0);
      EXPECT_EQ(model.points, kChamber.size());
      for (int q = 0; q < kThermalParameters; ++q) {
        ++runs;
        if (model.order[q] == expected[q]) ++agreed;
        // Whatever order was chosen, the model stays within a few sigma of the truth.
        for (double temperature = -20; temperature <= 60; temperature += 5) {
          const ThermalEvaluation<double> e = evaluate(model, temperature);
          EXPECT_FALSE(e.outside);
          EXPECT_NEAR(e.value[q], truth_at(truth, q, temperature), 4.0 * truth.sigma[q])
              << "parameter " << q << " at " << temperature << " C, order " << int(model.order[q]);
        }
      }
    }
    // The truth's orders are what the data say most of the time (not always: noise): held-out
    // on 168 of the 180 here, BIC on 153.
    EXPECT_GE(agreed, runs * 8 / 10) << "criterion " << int(criterion);
  }
}

// Five calibrations (-20, 0, 25, 50, 60 C) of a linear drift, each reporting sigmas estimated
// from its own residual with 3 degrees of freedom (sigma * sqrt(chi^2_3 / 3): several times too
// small now and then). Weighed by those sigmas, held-out reads their luck as structure;
// pooled, it finds the line far more often, and never a cubic through five points.
TEST(ThermalModel, FivePointsWithEstimatedSigmasGiveTheTrueOrder) {
  const std::vector<double> temps = {-20, 0, 25, 50, 60};
  const double sigma = 2.0, slope = 16.8;
  int true_order[2] = {0, 0}, cubic[2] = {0, 0};
  const int draws = 200;
  for (int weighting = 0; weighting < 2; ++weighting) {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> unit(0.0, 1.0);
    std::chi_squared_distribution<double> chi2(3.0);
    for (int d = 0; d < draws; ++d) {
      std::vector<ThermalPoint<double>> points;
      for (double t : temps) {
        ThermalPoint<double> p;
        p.temperature_c = t;
        const double reported = sigma * std::sqrt(chi2(rng) / 3.0);
        for (int q = 0; q < kThermalParameters; ++q) {
          p.value[q] = 5.6e5 + slope * (t - 25.0) + sigma * unit(rng);
          p.sigma[q] = reported;
        }
        points.push_back(p);
      }
      ThermalFitConfig<double> config;
      config.weighting = weighting == 0 ? ThermalWeighting::kPooled : ThermalWeighting::kPerPoint;
      ThermalModel<double> model;
      ASSERT_EQ(fit_thermal_model(points.data(), points.size(), config, model), Status::kOk);
      for (int q = 0; q < kThermalParameters; ++q) {
        if (model.order[q] == 1) ++true_order[weighting];
        if (model.order[q] == 3) ++cubic[weighting];
      }
    }
  }
  const int fits = draws * kThermalParameters;
  EXPECT_EQ(cubic[0], 0) << "held-out needs order + 3 points";
  EXPECT_EQ(cubic[1], 0);
  EXPECT_GE(true_order[0], fits * 9 / 10) << true_order[0] << " of " << fits;
  EXPECT_GT(true_order[0], true_order[1]) << true_order[1] << " of " << fits << " per point";
}

TEST(ThermalModel, OutsideTheRangeItClipsAndSaysSo) {
  const Truth truth = drifting_sensor();
  const std::vector<ThermalPoint<double>> points = observe(truth, {0, 10, 20, 30, 40}, 3);
  ThermalModel<double> model;
  ASSERT_EQ(fit_thermal_model(points.data(), points.size(), ThermalFitConfig<double>{}, model),
            Status::kOk);
  const ThermalEvaluation<double> cold = evaluate(model, -15.0);
  const ThermalEvaluation<double> at_min = evaluate(model, 0.0);
  EXPECT_TRUE(cold.outside);
  EXPECT_FALSE(at_min.outside);
  EXPECT_EQ(cold.applied_c, 0.0);
  for (int q = 0; q < kThermalParameters; ++q) EXPECT_EQ(cold.value[q], at_min.value[q]);
  const ThermalEvaluation<double> hot = evaluate(model, 85.0);
  EXPECT_TRUE(hot.outside);
  EXPECT_EQ(hot.applied_c, 40.0);
  const ThermalEvaluation<double> unknown = evaluate(model, std::nan(""));
  EXPECT_TRUE(unknown.outside);
  EXPECT_EQ(unknown.applied_c, 25.0) << "the reference, which lies inside the range";
}

TEST(ThermalModel, OneTemperatureGivesOrderZeroWhateverTheCriterionAllows) {
  const Truth truth = drifting_sensor();
  std::vector<ThermalPoint<double>> points = observe(truth, {22, 22, 22.004}, 5);
  for (OrderCriterion criterion : {OrderCriterion::kHeldOut, OrderCriterion::kBic}) {
    ThermalFitConfig<double> config;
    config.criterion = criterion;
    ThermalModel<double> model;
    ASSERT_EQ(fit_thermal_model(points.data(), 1, config, model), Status::kOk);
    for (int q = 0; q < kThermalParameters; ++q) {
      EXPECT_EQ(model.order[q], 0);
      EXPECT_NEAR(evaluate(model, 22.0).value[q], points[0].value[q],
                  1e-12 * std::abs(points[0].value[q]));
    }
    ASSERT_EQ(fit_thermal_model(points.data(), 3, config, model), Status::kOk);
    for (int q = 0; q < kThermalParameters; ++q) EXPECT_EQ(model.order[q], 0);
    EXPECT_TRUE(evaluate(model, 25.0).outside);
  }
}

TEST(ThermalModel, MaxOrderCapsTheChoice) {
  const std::vector<ThermalPoint<double>> points = observe(drifting_sensor(), kChamber, 9);
  ThermalFitConfig<double> config;
  config.max_order = 1;
  ThermalModel<double> model;
  ASSERT_EQ(fit_thermal_model(points.data(), points.size(), config, model), Status::kOk);
  for (int q = 0; q < kThermalParameters; ++q) {
    EXPECT_LE(model.order[q], 1);
    EXPECT_EQ(model.coefficient[q][2], 0.0);
    EXPECT_EQ(model.coefficient[q][3], 0.0);
  }
}

TEST(ThermalModel, BadInputIsRefusedByNameAndTheModelUntouched) {
  std::vector<ThermalPoint<double>> points = observe(drifting_sensor(), kChamber, 11);
  ThermalModel<double> model;
  model.points = 77;
  const ThermalFitConfig<double> config;
  EXPECT_EQ(fit_thermal_model(points.data(), 0, config, model), Status::kTooFewPoses);
  EXPECT_EQ(fit_thermal_model<double>(nullptr, 3, config, model), Status::kTooFewPoses);
  std::vector<ThermalPoint<double>> many(kMaxThermalPoints + 1, points[0]);
  EXPECT_EQ(fit_thermal_model(many.data(), many.size(), config, model), Status::kCapacityExceeded);
  ThermalFitConfig<double> bad_order;
  bad_order.max_order = 4;
  EXPECT_EQ(fit_thermal_model(points.data(), points.size(), bad_order, model),
            Status::kInvalidArgument);
  std::vector<ThermalPoint<double>> broken = points;
  broken[3].temperature_c = std::nan("");
  EXPECT_EQ(fit_thermal_model(broken.data(), broken.size(), config, model),
            Status::kNonFiniteInput);
  broken = points;
  broken[4].value[6] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(fit_thermal_model(broken.data(), broken.size(), config, model),
            Status::kNonFiniteInput);
  broken = points;
  broken[5].sigma[2] = 0.0;
  EXPECT_EQ(fit_thermal_model(broken.data(), broken.size(), config, model),
            Status::kInvalidArgument);
  EXPECT_EQ(model.points, 77);
}

TEST(ThermalModel, SinglePrecisionFitsTheSameOrdersOnTheChamberRun) {
  const Truth truth = drifting_sensor();
  const std::vector<ThermalPoint<double>> points = observe(truth, kChamber, 2);
  std::vector<ThermalPoint<float>> single(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    single[i].temperature_c = static_cast<float>(points[i].temperature_c);
    for (int q = 0; q < kThermalParameters; ++q) {
      // Offsets removed as a unit does for float: the parameters relative to the first.
      single[i].value[q] = static_cast<float>(points[i].value[q] - points[0].value[q]);
      single[i].sigma[q] = static_cast<float>(points[i].sigma[q]);
    }
  }
  ThermalModel<double> md;
  ThermalModel<float> mf;
  ASSERT_EQ(fit_thermal_model(points.data(), points.size(), ThermalFitConfig<double>{}, md),
            Status::kOk);
  ASSERT_EQ(fit_thermal_model(single.data(), single.size(), ThermalFitConfig<float>{}, mf),
            Status::kOk);
  for (int q = 0; q < kThermalParameters; ++q) EXPECT_EQ(mf.order[q], md.order[q]) << q;
}

// ThermalFit's data: the points in a vector, what it puts into a model, and the reads of the
// step that runs (to bound one step's work).
class VectorData final : public ThermalFitData<double> {
 public:
  explicit VectorData(const std::vector<ThermalPoint<double>>& points) : points_(points) {}
  ThermalPoint<double> point(std::size_t i) const override {
    ++reads;
    return points_.at(i);
  }
  double temperature(std::size_t i) const override { return points_.at(i).temperature_c; }
  void put(int parameter, int order, const double (&coefficient)[kMaxThermalOrder + 1]) override {
    ++puts;
    model.order[parameter] = static_cast<std::uint8_t>(order);
    for (int k = 0; k <= kMaxThermalOrder; ++k) model.coefficient[parameter][k] = coefficient[k];
  }
  ThermalModel<double> model{};
  mutable std::size_t reads = 0;
  int puts = 0;

 private:
  const std::vector<ThermalPoint<double>>& points_;
};

struct SteppedFit {
  Status status = Status::kOk;
  ThermalModel<double> model{};
  std::size_t steps = 0;
  std::size_t most_reads = 0;  ///< point() calls of the heaviest step.
};

SteppedFit fit_stepped(const std::vector<ThermalPoint<double>>& points,
                       const ThermalFitConfig<double>& config) {
  SteppedFit out;
  VectorData data(points);
  ThermalFit<double> fit;
  out.status = fit.begin(points.size(), config);
  if (out.status != Status::kOk) return out;
  do {
    data.reads = 0;
    out.status = fit.step(data);
    ++out.steps;
    out.most_reads = std::max(out.most_reads, data.reads);
  } while (out.status == Status::kBusy);
  EXPECT_FALSE(fit.running());
  if (out.status == Status::kOk) {
    EXPECT_EQ(data.puts, kThermalParameters);
    out.model = data.model;
    out.model.reference_c = fit.reference_c();
    out.model.min_c = fit.min_c();
    out.model.max_c = fit.max_c();
    out.model.points = static_cast<std::uint8_t>(fit.count());
  }
  return out;
}

// Bit for bit: the same doubles, compared by their bits (NaN-safe, -0 told from +0).
void expect_identical(const ThermalModel<double>& a, const ThermalModel<double>& b) {
  const auto bits = [](double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, sizeof u);
    return u;
  };
  EXPECT_EQ(bits(a.reference_c), bits(b.reference_c));
  EXPECT_EQ(bits(a.min_c), bits(b.min_c));
  EXPECT_EQ(bits(a.max_c), bits(b.max_c));
  EXPECT_EQ(a.points, b.points);
  for (int q = 0; q < kThermalParameters; ++q) {
    EXPECT_EQ(a.order[q], b.order[q]) << q;
    for (int k = 0; k <= kMaxThermalOrder; ++k) {
      EXPECT_EQ(bits(a.coefficient[q][k]), bits(b.coefficient[q][k])) << q << " " << k;
    }
  }
}

TEST(ThermalFit, SteppedFitIsBitIdenticalToTheOneShotFit) {
  const Truth truth = drifting_sensor();
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> temperature(-40.0, 85.0);
  int compared = 0;
  for (std::size_t n : {1u, 2u, 3u, 4u, 5u, 8u, 13u, 32u}) {
    for (int trial = 0; trial < 6; ++trial) {
      std::vector<double> temps(n);
      for (double& t : temps) t = temperature(rng);
      if (trial == 1 && n > 2) temps[1] = temps[0];  // a repeated temperature
      if (trial == 2) temps.assign(n, 30.0);         // one temperature only
      const std::vector<ThermalPoint<double>> points = observe(truth, temps, 100 + n * 7 + trial);
      for (OrderCriterion criterion : {OrderCriterion::kHeldOut, OrderCriterion::kBic}) {
        for (ThermalWeighting weighting :
             {ThermalWeighting::kPooled, ThermalWeighting::kPerPoint}) {
          for (int max_order = 0; max_order <= kMaxThermalOrder; ++max_order) {
            ThermalFitConfig<double> config;
            config.criterion = criterion;
            config.weighting = weighting;
            config.max_order = max_order;
            config.reference_c = trial == 3 ? 40.0 : 25.0;
            ThermalModel<double> one_shot;
            ASSERT_EQ(fit_thermal_model(points.data(), points.size(), config, one_shot),
                      Status::kOk);
            const SteppedFit stepped = fit_stepped(points, config);
            ASSERT_EQ(stepped.status, Status::kOk) << n << " " << trial;
            expect_identical(stepped.model, one_shot);
            // No step reads more than one pass over the points.
            EXPECT_LE(stepped.most_reads, n);
            ++compared;
          }
        }
      }
    }
  }
  EXPECT_EQ(compared, 8 * 6 * 2 * 2 * 4);
}

TEST(ThermalFit, EightPointsTakeManySmallSteps) {
  // The unit's refit: eight calibrations, held-out orders up to 3. Most steps read one point.
  const std::vector<ThermalPoint<double>> points =
      observe(drifting_sensor(), {-20, -5, 10, 25, 40, 55, 70, 85}, 3);
  const SteppedFit stepped = fit_stepped(points, ThermalFitConfig<double>{});
  ASSERT_EQ(stepped.status, Status::kOk);
  // Scan 8, then per parameter 1 + per order (8 + 1 + 8): 8 + 9 * (1 + 4 * 17).
  EXPECT_EQ(stepped.steps, 8u + 9u * (1u + 4u * 17u));
  EXPECT_EQ(stepped.most_reads, 8u);
}

TEST(ThermalFit, RefusesAsTheOneShotFitDoes) {
  const Truth truth = drifting_sensor();
  const std::vector<ThermalPoint<double>> points = observe(truth, kChamber, 4);
  const ThermalFitConfig<double> config;
  const auto same_status = [&](const std::vector<ThermalPoint<double>>& p,
                               const ThermalFitConfig<double>& c) {
    ThermalModel<double> model;
    const Status one_shot = fit_thermal_model(p.data(), p.size(), c, model);
    EXPECT_NE(one_shot, Status::kOk);
    EXPECT_EQ(fit_stepped(p, c).status, one_shot);
  };
  same_status({}, config);
  std::vector<ThermalPoint<double>> many(kMaxThermalPoints + 1, points[0]);
  same_status(many, config);
  ThermalFitConfig<double> bad_order;
  bad_order.max_order = 4;
  same_status(points, bad_order);
  ThermalFitConfig<double> bad_reference;
  bad_reference.reference_c = std::numeric_limits<double>::infinity();
  same_status(points, bad_reference);
  std::vector<ThermalPoint<double>> broken = points;
  broken[3].temperature_c = std::nan("");
  same_status(broken, config);
  broken = points;
  broken[4].value[6] = std::numeric_limits<double>::infinity();
  same_status(broken, config);
  broken = points;
  broken[5].sigma[2] = 0.0;
  broken[6].value[1] = std::nan("");  // the first refusal in point order is the one told
  same_status(broken, config);

  // Stepping an idle fit, and one aborted, does nothing.
  VectorData data(points);
  ThermalFit<double> fit;
  EXPECT_EQ(fit.step(data), Status::kBadState);
  ASSERT_EQ(fit.begin(points.size(), config), Status::kOk);
  EXPECT_EQ(fit.step(data), Status::kBusy);
  fit.abort();
  EXPECT_FALSE(fit.running());
  EXPECT_EQ(fit.step(data), Status::kBadState);
  EXPECT_EQ(data.puts, 0);
}

}  // namespace
}  // namespace psocal
