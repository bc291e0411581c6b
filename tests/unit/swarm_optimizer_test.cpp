// The particle swarm optimiser on textbook functions with known optima, its stability check,
// its stop rules and its bookkeeping.
#include "psocal/swarm_optimizer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace psocal {
namespace {

// Counts its evaluations, so tests can see work done (or not done) behind the optimiser's back.
class CountingObjective : public Objective<double> {
 public:
  explicit CountingObjective(int dim) : dim_(dim) {}
  int dimension() const override { return dim_; }
  double evaluate(const double* x) const override {
    ++calls;
    return value(x);
  }
  mutable long calls = 0;

 protected:
  virtual double value(const double* x) const = 0;
  int dim_;
};

// Minimum 0 at (1, 2, 3, ...): an offset keeps the optimum off the box centre.
class Sphere final : public CountingObjective {
 public:
  using CountingObjective::CountingObjective;
  double value(const double* x) const override {
    double sum = 0;
    for (int d = 0; d < dim_; ++d) sum += (x[d] - (d + 1)) * (x[d] - (d + 1));
    return sum;
  }
};

// Minimum 0 at (1, ..., 1).
class Rosenbrock final : public CountingObjective {
 public:
  using CountingObjective::CountingObjective;
  double value(const double* x) const override {
    double sum = 0;
    for (int d = 0; d + 1 < dim_; ++d) {
      const double a = x[d + 1] - x[d] * x[d];
      const double b = 1 - x[d];
      sum += 100 * a * a + b * b;
    }
    return sum;
  }
};

// Minimum 0 at the origin, surrounded by a lattice of local minima.
class Rastrigin final : public CountingObjective {
 public:
  using CountingObjective::CountingObjective;
  double value(const double* x) const override {
    double sum = 10.0 * dim_;
    for (int d = 0; d < dim_; ++d) sum += x[d] * x[d] - 10 * std::cos(2 * M_PI * x[d]);
    return sum;
  }
};

class Flat final : public CountingObjective {
 public:
  using CountingObjective::CountingObjective;
  double value(const double*) const override { return 1.0; }
};

// NaN in half of the box: must never be kept as a best.
class HalfUndefined final : public CountingObjective {
 public:
  using CountingObjective::CountingObjective;
  double value(const double* x) const override {
    return x[0] < 0 ? std::numeric_limits<double>::quiet_NaN() : (x[0] - 1) * (x[0] - 1);
  }
};

template <int N>
struct Box {
  double lower[N];
  double upper[N];
  Box(double lo, double hi) {
    for (int d = 0; d < N; ++d) {
      lower[d] = lo;
      upper[d] = hi;
    }
  }
};

SwarmConfig<double> long_run(std::uint32_t iterations) {
  SwarmConfig<double> config;
  config.max_iterations = iterations;
  config.schedule_iterations = iterations / 2;
  config.stagnation_iterations = 1000000;
  return config;
}

TEST(SwarmOptimizer, FindsTheSphereMinimum) {
  Sphere sphere(5);
  Box<5> box(-10, 10);
  SwarmOptimizer<double, 5, 20> swarm;
  ASSERT_EQ(swarm.start(sphere, box.lower, box.upper, long_run(600), 7), Status::kOk);
  // With cost_tolerance 0 the run may also end by hitting the minimum exactly.
  const SwarmStop reason = swarm.run();
  EXPECT_TRUE(reason == SwarmStop::kIterationLimit || reason == SwarmStop::kCostTolerance);
  EXPECT_LT(swarm.best_cost(), 1e-12);
  for (int d = 0; d < 5; ++d) EXPECT_NEAR(swarm.best_position()[d], d + 1, 1e-6);
}

TEST(SwarmOptimizer, FindsTheRosenbrockMinimumIn2D) {
  Rosenbrock rosenbrock(2);
  Box<2> box(-2, 2);
  SwarmOptimizer<double, 2, 20> swarm;
  ASSERT_EQ(swarm.start(rosenbrock, box.lower, box.upper, long_run(1500), 11), Status::kOk);
  swarm.run();
  EXPECT_LT(swarm.best_cost(), 1e-10);
  EXPECT_NEAR(swarm.best_position()[0], 1.0, 1e-4);
  EXPECT_NEAR(swarm.best_position()[1], 1.0, 1e-4);
}

TEST(SwarmOptimizer, FindsTheRosenbrockValleyIn4D) {
  // In 4-D the Rosenbrock function also has a local minimum near (-0.78, 0.61, 0.38, 0.15)
  // at cost ~3.7. The swarm must end in the global valley; it creeps along that valley
  // slowly with the default coefficients, so the stated tolerance is loose (cost 5e-3, every
  // coordinate within 0.1 of 1), and it must hold for every seed tried.
  Rosenbrock rosenbrock(4);
  Box<4> box(-2, 2);
  for (std::uint32_t seed = 0; seed < 5; ++seed) {
    SwarmOptimizer<double, 4, 40> swarm;
    ASSERT_EQ(swarm.start(rosenbrock, box.lower, box.upper, long_run(4000), seed), Status::kOk);
    swarm.run();
    EXPECT_LT(swarm.best_cost(), 5e-3) << "seed " << seed;
    for (int d = 0; d < 4; ++d) {
      EXPECT_NEAR(swarm.best_position()[d], 1.0, 0.1) << "seed " << seed << " coordinate " << d;
    }
  }
}

TEST(SwarmOptimizer, FindsTheRastriginGlobalMinimumIn2D) {
  Rastrigin rastrigin(2);
  Box<2> box(-5.12, 5.12);
  SwarmOptimizer<double, 2, 30> swarm;
  ASSERT_EQ(swarm.start(rastrigin, box.lower, box.upper, long_run(800), 3), Status::kOk);
  swarm.run();
  // The nearest local minima sit at cost ~1; below 1e-8 means the global one was found.
  EXPECT_LT(swarm.best_cost(), 1e-8);
  EXPECT_NEAR(swarm.best_position()[0], 0.0, 1e-5);
  EXPECT_NEAR(swarm.best_position()[1], 0.0, 1e-5);
}

TEST(SwarmOptimizer, NaNCostsAreNeverKeptAsBest) {
  HalfUndefined objective(1);
  Box<1> box(-3, 3);
  SwarmOptimizer<double, 1, 10> swarm;
  ASSERT_EQ(swarm.start(objective, box.lower, box.upper, long_run(200), 1), Status::kOk);
  swarm.run();
  EXPECT_TRUE(std::isfinite(swarm.best_cost()));
  EXPECT_GE(swarm.best_position()[0], 0.0);
  EXPECT_NEAR(swarm.best_position()[0], 1.0, 1e-4);
}

TEST(SwarmOptimizer, ParticlesStayInsideTheBox) {
  // The sphere's optimum (1, 2, 3) lies outside [-1, 0.5]^3: the best point must sit on the walls.
  Sphere sphere(3);
  Box<3> box(-1, 0.5);
  SwarmOptimizer<double, 3, 10> swarm;
  ASSERT_EQ(swarm.start(sphere, box.lower, box.upper, long_run(300), 2), Status::kOk);
  swarm.run();
  for (int d = 0; d < 3; ++d) {
    EXPECT_LE(swarm.best_position()[d], 0.5);
    EXPECT_GE(swarm.best_position()[d], -1.0);
    EXPECT_NEAR(swarm.best_position()[d], 0.5, 1e-9);
  }
}

TEST(SwarmOptimizer, IdenticalSeedsGiveBitIdenticalRuns) {
  Rastrigin rastrigin(3);
  Box<3> box(-5.12, 5.12);
  SwarmOptimizer<double, 3, 20> a;
  SwarmOptimizer<double, 3, 20> b;
  SwarmOptimizer<double, 3, 20> c;
  SwarmConfig<double> config = long_run(200);
  ASSERT_EQ(a.start(rastrigin, box.lower, box.upper, config, 42), Status::kOk);
  ASSERT_EQ(b.start(rastrigin, box.lower, box.upper, config, 42), Status::kOk);
  ASSERT_EQ(c.start(rastrigin, box.lower, box.upper, config, 43), Status::kOk);
  a.run();
  b.run();
  c.run();
  EXPECT_EQ(std::memcmp(a.best_position(), b.best_position(), 3 * sizeof(double)), 0);
  const double cost_a = a.best_cost();
  const double cost_b = b.best_cost();
  EXPECT_EQ(std::memcmp(&cost_a, &cost_b, sizeof(double)), 0) << cost_a << " vs " << cost_b;
  EXPECT_EQ(a.evaluations(), b.evaluations());
  EXPECT_EQ(a.iterations(), b.iterations());
  // Another seed takes another path: the best points differ in their last bits at least.
  EXPECT_NE(std::memcmp(a.best_position(), c.best_position(), 3 * sizeof(double)), 0);

  // Restarting an optimiser with the first seed reproduces the first run too.
  ASSERT_EQ(c.start(rastrigin, box.lower, box.upper, config, 42), Status::kOk);
  c.run();
  EXPECT_EQ(std::memcmp(a.best_position(), c.best_position(), 3 * sizeof(double)), 0);
}

TEST(SwarmOptimizer, AdvancingAFewParticlesAtATimeGivesTheSameRunBitForBit) {
  Rastrigin rastrigin(3);
  Box<3> box(-5.12, 5.12);
  const SwarmConfig<double> config = long_run(50);
  SwarmOptimizer<double, 3, 20> whole;
  ASSERT_EQ(whole.start(rastrigin, box.lower, box.upper, config, 42), Status::kOk);
  whole.run();
  for (const int particles : {1, 3, 7, 19}) {
    SwarmOptimizer<double, 3, 20> split;
    ASSERT_EQ(split.start(rastrigin, box.lower, box.upper, config, 42), Status::kOk);
    std::uint32_t calls = 0;
    while (split.advance(particles) == SwarmStop::kRunning) ++calls;
    EXPECT_EQ(std::memcmp(whole.best_position(), split.best_position(), 3 * sizeof(double)), 0)
        << particles;
    EXPECT_EQ(whole.evaluations(), split.evaluations());
    EXPECT_EQ(whole.iterations(), split.iterations());
    EXPECT_GE(calls, whole.evaluations() / static_cast<std::uint32_t>(particles) - 1) << particles;
  }
}

TEST(SwarmOptimizer, BookkeepingHoldsAtEveryStep) {
  Rastrigin rastrigin(3);
  Box<3> box(-5.12, 5.12);
  constexpr int kSize = 16;
  SwarmOptimizer<double, 3, kSize> swarm;
  ASSERT_EQ(swarm.start(rastrigin, box.lower, box.upper, long_run(300), 9), Status::kOk);
  EXPECT_EQ(swarm.evaluations(), 0u);  // initialisation happens in the first step
  EXPECT_EQ(swarm.best_cost(), std::numeric_limits<double>::infinity());
  EXPECT_EQ(swarm.dimension(), 3);
  double previous = std::numeric_limits<double>::infinity();
  int improvements = 0;
  for (int k = 0; k < 1000 && swarm.stop_reason() == SwarmStop::kRunning; ++k) {
    swarm.step();
    EXPECT_EQ(swarm.evaluations(), static_cast<std::uint32_t>(kSize) * (swarm.iterations() + 1));
    EXPECT_EQ(rastrigin.calls, static_cast<long>(swarm.evaluations()));
    EXPECT_LE(swarm.best_cost(), previous) << "iteration " << swarm.iterations();
    // The reported best cost is the cost at the reported best point.
    Rastrigin check(3);
    EXPECT_EQ(check.evaluate(swarm.best_position()), swarm.best_cost());
    if (swarm.best_cost() < previous) ++improvements;
    previous = swarm.best_cost();
  }
  // Rastrigin's minimum is exactly 0, which the swarm may hit (cost_tolerance 0) before the
  // iteration budget is spent.
  if (swarm.stop_reason() == SwarmStop::kCostTolerance) {
    EXPECT_EQ(swarm.best_cost(), 0.0);
    EXPECT_LE(swarm.iterations(), 300u);
  } else {
    EXPECT_EQ(swarm.stop_reason(), SwarmStop::kIterationLimit);
    EXPECT_EQ(swarm.iterations(), 300u);
  }
  EXPECT_GT(improvements, 5);
}

TEST(SwarmOptimizer, InertiaFallsLinearlyThenHolds) {
  Sphere sphere(1);
  Box<1> box(-1, 1);
  SwarmOptimizer<double, 1, 4> swarm;
  SwarmConfig<double> config;
  config.inertia_start = 0.9;
  config.inertia_end = 0.4;
  config.schedule_iterations = 10;
  ASSERT_EQ(swarm.start(sphere, box.lower, box.upper, config, 0), Status::kOk);
  EXPECT_DOUBLE_EQ(swarm.inertia(0), 0.9);
  EXPECT_NEAR(swarm.inertia(5), 0.65, 1e-15);
  EXPECT_DOUBLE_EQ(swarm.inertia(10), 0.4);
  EXPECT_DOUBLE_EQ(swarm.inertia(1000), 0.4);
}

// ---- stop rules -----------------------------------------------------------------------------

TEST(SwarmStopRules, CostToleranceStopsEarly) {
  Sphere sphere(3);
  Box<3> box(-10, 10);
  SwarmOptimizer<double, 3, 20> swarm;
  SwarmConfig<double> config = long_run(5000);
  config.cost_tolerance = 1e-6;
  ASSERT_EQ(swarm.start(sphere, box.lower, box.upper, config, 4), Status::kOk);
  EXPECT_EQ(swarm.run(), SwarmStop::kCostTolerance);
  EXPECT_LE(swarm.best_cost(), 1e-6);
  EXPECT_LT(swarm.iterations(), 5000u);
  EXPECT_GT(swarm.iterations(), 0u);
}

TEST(SwarmStopRules, CostToleranceCanFireAtInitialisation) {
  Sphere sphere(2);
  Box<2> box(-1, 1);
  SwarmOptimizer<double, 2, 8> swarm;
  SwarmConfig<double> config;
  config.cost_tolerance = 100.0;  // every point of the box is below this
  ASSERT_EQ(swarm.start(sphere, box.lower, box.upper, config, 4), Status::kOk);
  EXPECT_EQ(swarm.step(), SwarmStop::kCostTolerance);
  EXPECT_EQ(swarm.iterations(), 0u);
  EXPECT_EQ(swarm.evaluations(), 8u);
}

TEST(SwarmStopRules, StagnationStopsAFlatSearch) {
  Flat flat(2);
  Box<2> box(-1, 1);
  SwarmOptimizer<double, 2, 10> swarm;
  SwarmConfig<double> config;
  config.max_iterations = 1000;
  config.stagnation_iterations = 25;
  ASSERT_EQ(swarm.start(flat, box.lower, box.upper, config, 4), Status::kOk);
  EXPECT_EQ(swarm.run(), SwarmStop::kStagnation);
  EXPECT_EQ(swarm.iterations(), 25u);
  EXPECT_EQ(swarm.evaluations(), 10u * 26u);
}

TEST(SwarmStopRules, StagnationWaitsWhileTheCostKeepsFalling) {
  Sphere sphere(3);
  Box<3> box(-10, 10);
  SwarmOptimizer<double, 3, 20> swarm;
  SwarmConfig<double> config;
  config.max_iterations = 100;
  config.stagnation_iterations = 30;
  config.stagnation_improvement = 1e-3;
  ASSERT_EQ(swarm.start(sphere, box.lower, box.upper, config, 8), Status::kOk);
  // A convex bowl improves steadily for far more than 30 iterations at this budget.
  EXPECT_EQ(swarm.run(), SwarmStop::kIterationLimit);
  EXPECT_EQ(swarm.iterations(), 100u);
}

TEST(SwarmStopRules, IterationLimit) {
  Sphere sphere(4);
  Box<4> box(-10, 10);
  SwarmOptimizer<double, 4, 12> swarm;
  SwarmConfig<double> config = long_run(7);
  config.schedule_iterations = 7;
  ASSERT_EQ(swarm.start(sphere, box.lower, box.upper, config, 4), Status::kOk);
  EXPECT_EQ(swarm.run(), SwarmStop::kIterationLimit);
  EXPECT_EQ(swarm.iterations(), 7u);
  EXPECT_EQ(swarm.evaluations(), 12u * 8u);
  EXPECT_EQ(sphere.calls, 12 * 8);
}

TEST(SwarmStopRules, StepAfterTheEndDoesNothing) {
  Sphere sphere(2);
  Box<2> box(-10, 10);
  SwarmOptimizer<double, 2, 10> swarm;
  ASSERT_EQ(swarm.start(sphere, box.lower, box.upper, long_run(20), 4), Status::kOk);
  const SwarmStop reason = swarm.run();
  ASSERT_NE(reason, SwarmStop::kRunning);
  const double best_cost = swarm.best_cost();
  const double best[2] = {swarm.best_position()[0], swarm.best_position()[1]};
  const std::uint32_t evaluations = swarm.evaluations();
  const std::uint32_t iterations = swarm.iterations();
  const long calls = sphere.calls;
  for (int k = 0; k < 5; ++k) EXPECT_EQ(swarm.step(), reason);
  EXPECT_EQ(swarm.run(), reason);
  EXPECT_EQ(swarm.stop_reason(), reason);
  EXPECT_EQ(swarm.best_cost(), best_cost);
  EXPECT_EQ(swarm.best_position()[0], best[0]);
  EXPECT_EQ(swarm.best_position()[1], best[1]);
  EXPECT_EQ(swarm.evaluations(), evaluations);
  EXPECT_EQ(swarm.iterations(), iterations);
  EXPECT_EQ(sphere.calls, calls);
}

TEST(SwarmStopRules, RefusedStartLeavesNothingToStep) {
  Sphere sphere(2);
  Box<2> box(-10, 10);
  SwarmOptimizer<double, 2, 10> swarm;
  SwarmConfig<double> config;
  config.inertia_start = 1.5;
  ASSERT_EQ(swarm.start(sphere, box.lower, box.upper, config, 4), Status::kUnstableCoefficients);
  EXPECT_NE(swarm.step(), SwarmStop::kRunning);
  EXPECT_EQ(sphere.calls, 0);
  EXPECT_EQ(swarm.evaluations(), 0u);
}

TEST(SwarmStopRules, StepBeforeAnyStartDoesNothing) {
  // There is no objective yet: step() must not try to initialise a swarm.
  SwarmOptimizer<double, 2, 10> swarm;
  EXPECT_NE(swarm.step(), SwarmStop::kRunning);
  EXPECT_EQ(swarm.evaluations(), 0u);
}

// ---- coefficient checks ---------------------------------------------------------------------

SwarmConfig<double> coefficients(double w_start, double w_end, double c1, double c2) {
  SwarmConfig<double> config;
  config.inertia_start = w_start;
  config.inertia_end = w_end;
  config.c1 = c1;
  config.c2 = c2;
  return config;
}

TEST(SwarmValidate, DefaultsAreStable) {
  EXPECT_EQ(validate(SwarmConfig<double>{}), Status::kOk);
  EXPECT_EQ(validate(SwarmConfig<float>{}), Status::kOk);
}

TEST(SwarmValidate, InertiaMustLieStrictlyBetweenZeroAndOne) {
  EXPECT_EQ(validate(coefficients(1.0, 0.4, 1.0, 1.0)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(0.9, 1.0, 1.0, 1.0)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(1.2, 0.4, 1.0, 1.0)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(0.9, 0.0, 1.0, 1.0)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(0.0, 0.4, 1.0, 1.0)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(0.9, -0.1, 1.0, 1.0)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(0.999, 0.001, 1.0, 1.0)), Status::kOk);
  EXPECT_EQ(validate(coefficients(0.001, 0.999, 1.0, 1.0)), Status::kOk);
}

TEST(SwarmValidate, AccelerationBoundUsesTheSmallestInertiaAtEitherEnd) {
  // w_min = 0.5: the bound is c1 + c2 < 3, tested at and just below it, with the smallest
  // inertia at the end and at the start of the schedule (the other end would allow up to 3.5).
  EXPECT_EQ(validate(coefficients(0.75, 0.5, 1.5, 1.5)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(0.5, 0.75, 1.5, 1.5)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(0.75, 0.5, 1.5, 1.4999)), Status::kOk);
  EXPECT_EQ(validate(coefficients(0.5, 0.75, 1.4999, 1.5)), Status::kOk);
  EXPECT_EQ(validate(coefficients(0.75, 0.5, 3.0, 0.0)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(0.75, 0.5, 0.0, 3.0)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(0.75, 0.5, 2.0, 1.25)), Status::kUnstableCoefficients);
  // The defaults (w 0.9 -> 0.4, c 1.3 + 1.3 = 2.6 < 2.8).
  EXPECT_EQ(validate(coefficients(0.9, 0.4, 1.3, 1.3)), Status::kOk);
  EXPECT_EQ(validate(coefficients(0.9, 0.4, 1.4, 1.4)), Status::kUnstableCoefficients);
  // Constant inertia (both ends equal).
  EXPECT_EQ(validate(coefficients(0.25, 0.25, 1.25, 1.25)), Status::kUnstableCoefficients);
  EXPECT_EQ(validate(coefficients(0.25, 0.25, 1.25, 1.2)), Status::kOk);
}

TEST(SwarmValidate, NaNAndInfinityAreNonFinite) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  SwarmConfig<double> config;
  config.inertia_start = nan;
  EXPECT_EQ(validate(config), Status::kNonFiniteInput);
  config = SwarmConfig<double>{};
  config.inertia_end = nan;
  EXPECT_EQ(validate(config), Status::kNonFiniteInput);
  config = SwarmConfig<double>{};
  config.c1 = nan;
  EXPECT_EQ(validate(config), Status::kNonFiniteInput);
  config = SwarmConfig<double>{};
  config.c2 = inf;
  EXPECT_EQ(validate(config), Status::kNonFiniteInput);
  config = SwarmConfig<double>{};
  config.velocity_clamp = nan;
  EXPECT_EQ(validate(config), Status::kNonFiniteInput);
  config = SwarmConfig<double>{};
  config.cost_tolerance = nan;
  EXPECT_EQ(validate(config), Status::kNonFiniteInput);
  config = SwarmConfig<double>{};
  config.stagnation_improvement = nan;
  EXPECT_EQ(validate(config), Status::kNonFiniteInput);
}

TEST(SwarmValidate, OtherRangesAreInvalidArguments) {
  SwarmConfig<double> config;
  config.c1 = -0.1;
  EXPECT_EQ(validate(config), Status::kInvalidArgument);
  config = SwarmConfig<double>{};
  config.velocity_clamp = 0.0;
  EXPECT_EQ(validate(config), Status::kInvalidArgument);
  config.velocity_clamp = 1.01;
  EXPECT_EQ(validate(config), Status::kInvalidArgument);
  config.velocity_clamp = 1.0;
  EXPECT_EQ(validate(config), Status::kOk);
  config = SwarmConfig<double>{};
  config.max_iterations = 0;
  EXPECT_EQ(validate(config), Status::kInvalidArgument);
  config = SwarmConfig<double>{};
  config.schedule_iterations = 0;
  EXPECT_EQ(validate(config), Status::kInvalidArgument);
  config = SwarmConfig<double>{};
  config.stagnation_iterations = 0;
  EXPECT_EQ(validate(config), Status::kInvalidArgument);
  config = SwarmConfig<double>{};
  config.stagnation_improvement = -1e-3;
  EXPECT_EQ(validate(config), Status::kInvalidArgument);
}

TEST(SwarmStart, RefusesBadProblemsAndConfigs) {
  Sphere too_wide(5);
  Sphere fits(4);
  Box<5> box(-1, 1);
  SwarmOptimizer<double, 4, 8> swarm;
  EXPECT_EQ(swarm.start(too_wide, box.lower, box.upper, SwarmConfig<double>{}, 0),
            Status::kInvalidArgument);
  EXPECT_EQ(swarm.start(fits, box.lower, box.upper, SwarmConfig<double>{}, 0), Status::kOk);

  Box<4> inverted(-1, 1);
  inverted.lower[2] = 2.0;  // lower above upper
  EXPECT_EQ(swarm.start(fits, inverted.lower, inverted.upper, SwarmConfig<double>{}, 0),
            Status::kInvalidArgument);
  Box<4> empty(-1, 1);
  empty.upper[0] = empty.lower[0];  // zero width
  EXPECT_EQ(swarm.start(fits, empty.lower, empty.upper, SwarmConfig<double>{}, 0),
            Status::kInvalidArgument);
  Box<4> nan_box(-1, 1);
  nan_box.upper[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(swarm.start(fits, nan_box.lower, nan_box.upper, SwarmConfig<double>{}, 0),
            Status::kNonFiniteInput);
  EXPECT_EQ(swarm.start(fits, box.lower, box.upper, coefficients(0.9, 0.4, 2.0, 2.0), 0),
            Status::kUnstableCoefficients);
  EXPECT_EQ(fits.calls, 0);
}

TEST(SwarmOptimizer, FloatFindsTheSphereMinimum) {
  class FloatSphere final : public Objective<float> {
   public:
    int dimension() const override { return 3; }
    float evaluate(const float* x) const override {
      return (x[0] - 1) * (x[0] - 1) + (x[1] + 2) * (x[1] + 2) + x[2] * x[2];
    }
  } sphere;
  const float lower[3] = {-5, -5, -5};
  const float upper[3] = {5, 5, 5};
  SwarmOptimizer<float, 3, 20> swarm;
  SwarmConfig<float> config;
  config.max_iterations = 400;
  config.schedule_iterations = 200;
  config.stagnation_iterations = 100000;
  ASSERT_EQ(swarm.start(sphere, lower, upper, config, 1), Status::kOk);
  swarm.run();
  EXPECT_LT(swarm.best_cost(), 1e-8f);
  EXPECT_NEAR(swarm.best_position()[0], 1.0f, 1e-3f);
  EXPECT_NEAR(swarm.best_position()[1], -2.0f, 1e-3f);
  EXPECT_NEAR(swarm.best_position()[2], 0.0f, 1e-3f);
}

}  // namespace
}  // namespace psocal
