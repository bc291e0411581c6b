// Proof that the core never touches the heap.
//
// This executable replaces every global allocation function with a counting wrapper around
// glibc's own allocator, and builds the core sources into itself with EIGEN_RUNTIME_NO_MALLOC,
// so that both the counter and Eigen's own check watch each call. A canary test shows the
// counter does see allocations.
#include "heap_watch.hpp"
#include "psocal/calibrator.hpp"
#include "psocal/fisher.hpp"
#include "psocal/levenberg_marquardt.hpp"
#include "psocal/newton.hpp"
#include "psocal/thermal_model.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <vector>

#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "this test must be built with EIGEN_RUNTIME_NO_MALLOC"
#endif

// glibc's allocator under its internal names, so the wrappers need no dlsym bootstrap.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* pointer);
}

namespace {
std::atomic<long> g_allocations{0};
std::atomic<long> g_frees{0};

void* counted(void* pointer) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return pointer;
}

void* checked_new(std::size_t size) {
  void* pointer = __libc_malloc(size == 0 ? 1 : size);
  if (pointer == nullptr) throw std::bad_alloc();
  return counted(pointer);
}

void* checked_aligned_new(std::size_t size, std::align_val_t alignment) {
  void* pointer = __libc_memalign(static_cast<std::size_t>(alignment), size == 0 ? 1 : size);
  if (pointer == nullptr) throw std::bad_alloc();
  return counted(pointer);
}

void release(void* pointer) {
  if (pointer == nullptr) return;
  g_frees.fetch_add(1, std::memory_order_relaxed);
  __libc_free(pointer);
}
}  // namespace

long psocal::test::heap_allocations() { return g_allocations.load(); }

// ---- C allocation ---------------------------------------------------------------------------
extern "C" {
void* malloc(std::size_t size) noexcept { return counted(__libc_malloc(size)); }
void* calloc(std::size_t count, std::size_t size) noexcept {
  return counted(__libc_calloc(count, size));
}
void* realloc(void* pointer, std::size_t size) noexcept {
  return counted(__libc_realloc(pointer, size));
}
void free(void* pointer) noexcept { release(pointer); }
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  return counted(__libc_memalign(alignment, size));
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  return counted(__libc_memalign(alignment, size));
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  void* pointer = __libc_memalign(alignment, size);
  if (pointer == nullptr) return ENOMEM;
  *out = counted(pointer);
  return 0;
}
}

// ---- C++ allocation, every replaceable form ---------------------------------------------------
void* operator new(std::size_t size) { return checked_new(size); }
void* operator new[](std::size_t size) { return checked_new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return counted(__libc_malloc(size == 0 ? 1 : size));
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return counted(__libc_malloc(size == 0 ? 1 : size));
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  return checked_aligned_new(size, alignment);
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  return checked_aligned_new(size, alignment);
}
void* operator new(std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  return counted(__libc_memalign(static_cast<std::size_t>(alignment), size == 0 ? 1 : size));
}
void* operator new[](std::size_t size, std::align_val_t alignment, const std::nothrow_t&) noexcept {
  return counted(__libc_memalign(static_cast<std::size_t>(alignment), size == 0 ? 1 : size));
}
void operator delete(void* pointer) noexcept { release(pointer); }
void operator delete[](void* pointer) noexcept { release(pointer); }
void operator delete(void* pointer, std::size_t) noexcept { release(pointer); }
void operator delete[](void* pointer, std::size_t) noexcept { release(pointer); }
void operator delete(void* pointer, const std::nothrow_t&) noexcept { release(pointer); }
void operator delete[](void* pointer, const std::nothrow_t&) noexcept { release(pointer); }
void operator delete(void* pointer, std::align_val_t) noexcept { release(pointer); }
void operator delete[](void* pointer, std::align_val_t) noexcept { release(pointer); }
void operator delete(void* pointer, std::size_t, std::align_val_t) noexcept { release(pointer); }
void operator delete[](void* pointer, std::size_t, std::align_val_t) noexcept { release(pointer); }
void operator delete(void* pointer, std::align_val_t, const std::nothrow_t&) noexcept {
  release(pointer);
}
void operator delete[](void* pointer, std::align_val_t, const std::nothrow_t&) noexcept {
  release(pointer);
}

namespace psocal {
namespace {

using test::allocations_during;

TEST(HeapCanary, CounterSeesNew) {
  const long before = g_allocations.load();
  int* volatile value = new int(7);
  EXPECT_EQ(g_allocations.load() - before, 1);
  delete value;
}

TEST(HeapCanary, CounterSeesVectorGrowthAndMalloc) {
  const long count = [] {
    const long before = g_allocations.load();
    std::vector<double> values;
    values.push_back(1.0);
    void* volatile block = std::malloc(64);
    std::free(block);
    return g_allocations.load() - before;
  }();
  EXPECT_GE(count, 2);
}

TEST(HeapCanary, WatchSeesAnAllocationInsideIt) {
  // Eigen is left out of this one: with its check armed a dynamic matrix would abort.
  std::size_t size = 0;
  const long count = allocations_during([&size] {
    const std::vector<int> values(100, 1);
    size = values.size();
  });
  EXPECT_EQ(size, 100u);
  EXPECT_EQ(count, 1);
}

TEST(HeapCanaryDeathTest, EigenCheckIsArmed) {
  // A dynamic-size Eigen matrix needs the heap: with the check armed it must stop the program.
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::MatrixXd dynamic(8, 8);
        dynamic.setOnes();
        std::printf("%g\n", dynamic.sum());
      },
      "heap allocation is forbidden");
}

template <typename Scalar>
struct Table2Problem {
  std::array<Vec3<Scalar>, kSchedulePoses> counts = test::table2_counts<Scalar>();
  NominalSensor<Scalar> nominal = test::table2_nominal_as<Scalar>();
  CalibrationProblem<Scalar> problem;
};

TEST(HeapFree, ProblemSet) {
  Table2Problem<double> d;
  Table2Problem<float> f;
  Status status_d = Status::kBadState;
  Status status_f = Status::kBadState;
  Status refused = Status::kOk;
  const long count = allocations_during([&] {
    status_d = d.problem.set(test::span_of(d.counts), d.nominal);
    status_f = f.problem.set(test::span_of(f.counts), f.nominal);
    // A refusal path too (degenerate poses run the eigen-decomposition to its end).
    std::array<Vec3<double>, 12> same;
    same.fill(d.counts[0]);
    CalibrationProblem<double> other;
    refused = other.set(test::span_of(same), d.nominal);
  });
  EXPECT_EQ(status_d, Status::kOk);
  EXPECT_EQ(status_f, Status::kOk);
  EXPECT_EQ(refused, Status::kDegeneratePoses);
  EXPECT_EQ(count, 0);
}

template <typename Scalar>
void expect_heap_free_calibration(Parameterization search) {
  Table2Problem<Scalar> t;
  ASSERT_EQ(t.problem.set(test::span_of(t.counts), t.nominal), Status::kOk);
  // Static: the calibrator is meant to live in .bss on the target, not on a small stack.
  static Calibrator<Scalar> calibrator;
  CalibratorConfig<Scalar> config;
  config.search = Search::kSwarm;
  config.space = search;
  Status started = Status::kBadState;
  Status finished = Status::kBadState;
  const long count = allocations_during([&] {
    started = calibrator.start(t.problem, config, 11);
    finished = calibrator.run();
  });
  EXPECT_EQ(started, Status::kOk);
  EXPECT_TRUE(finished == Status::kOk || finished == Status::kNotConverged) << to_string(finished);
  EXPECT_EQ(calibrator.phase(), CalibrationPhase::kDone);
  EXPECT_GT(calibrator.result().polish_iterations, 0u);
  EXPECT_EQ(count, 0);
}

TEST(HeapFree, CalibratorDoubleGaugeFixed) {
  expect_heap_free_calibration<double>(Parameterization::kGaugeFixed9);
}
TEST(HeapFree, CalibratorDoubleFull12) {
  expect_heap_free_calibration<double>(Parameterization::kFull12);
}
TEST(HeapFree, CalibratorFloatGaugeFixed) {
  expect_heap_free_calibration<float>(Parameterization::kGaugeFixed9);
}
TEST(HeapFree, CalibratorFloatFull12) {
  expect_heap_free_calibration<float>(Parameterization::kFull12);
}

TEST(HeapFree, NewtonBaseline) {
  Table2Problem<double> d;
  ASSERT_EQ(d.problem.set(test::span_of(d.counts), d.nominal), Status::kOk);
  Table2Problem<float> f;
  ASSERT_EQ(f.problem.set(test::span_of(f.counts), f.nominal), Status::kOk);
  NewtonResult<double> result_d;
  NewtonResult<float> result_f;
  const long count = allocations_during([&] {
    newton_solve(d.problem, NewtonConfig<double>{}, result_d);
    newton_solve(f.problem, NewtonConfig<float>{}, result_f);
  });
  EXPECT_GT(result_d.iterations, 0u);
  EXPECT_GT(result_f.iterations, 0u);
  EXPECT_EQ(count, 0);
}

template <typename Scalar>
void expect_heap_free_polish(Parameterization p, ResidualKind kind) {
  Table2Problem<Scalar> t;
  ASSERT_EQ(t.problem.set(test::span_of(t.counts), t.nominal), Status::kOk);
  // Start from the nominal sensor, which is a few per cent off: the polish has work to do.
  Scalar theta[kMaxDimension];
  pack(p, NormalisedModel<Scalar>{}, theta);
  PolishConfig<Scalar> config;
  config.residual = kind;
  LevenbergMarquardt<Scalar> polish;
  Status started = Status::kBadState;
  Status finished = Status::kBadState;
  const long count = allocations_during([&] {
    started = polish.start(t.problem, p, theta, config);
    finished = polish.run();
  });
  EXPECT_EQ(started, Status::kOk);
  EXPECT_NE(finished, Status::kDiverged);
  EXPECT_GT(polish.iterations(), 0u);
  EXPECT_EQ(count, 0);
}

TEST(HeapFree, LevenbergMarquardt) {
  expect_heap_free_polish<double>(Parameterization::kGaugeFixed9, ResidualKind::kModulusSquared);
  expect_heap_free_polish<double>(Parameterization::kFull12, ResidualKind::kNorm);
  expect_heap_free_polish<float>(Parameterization::kGaugeFixed9, ResidualKind::kNorm);
  expect_heap_free_polish<float>(Parameterization::kFull12, ResidualKind::kModulusSquared);
}

TEST(HeapFree, FisherInformation) {
  Table2Problem<double> d;
  ASSERT_EQ(d.problem.set(test::span_of(d.counts), d.nominal), Status::kOk);
  const auto up = twelve_position_schedule<double>();
  const auto up_f = twelve_position_schedule<float>();
  FisherReport<double> from_poses;
  FisherReport<double> from_schedule;
  FisherReport<float> from_schedule_f;
  const long count = allocations_during([&] {
    from_poses = fisher_information(d.problem.normalised_poses(), NormalisedModel<double>{}, 1.0);
    from_schedule = score_schedule(test::span_of(up), 1.0);
    from_schedule_f = score_schedule(test::span_of(up_f), 1.0f);
  });
  EXPECT_GT(from_poses.determinant, 0.0);
  EXPECT_GT(from_schedule.determinant, 0.0);
  EXPECT_GT(from_schedule_f.determinant, 0.0f);
  EXPECT_EQ(count, 0);
}

TEST(HeapFree, ThermalModelFitAndEvaluate) {
  ThermalPoint<float> points[6];
  for (int i = 0; i < 6; ++i) {
    points[i].temperature_c = -20.0f + 16.0f * static_cast<float>(i);
    for (int q = 0; q < kThermalParameters; ++q) {
      points[i].value[q] = 100.0f * static_cast<float>(q) + 0.5f * points[i].temperature_c;
      points[i].sigma[q] = 1.0f;
    }
  }
  ThermalModel<float> model;
  Status status = Status::kBadState;
  float value = 0;
  const long count = allocations_during([&] {
    status = fit_thermal_model(points, 6, ThermalFitConfig<float>{}, model);
    value = evaluate(model, 12.0f).value[3];
  });
  EXPECT_EQ(status, Status::kOk);
  EXPECT_NEAR(value, 306.0f, 0.01f);
  EXPECT_EQ(count, 0);
}

// The stepped fit of a commit's refit, step by step, as a poll loop runs it.
TEST(HeapFree, ThermalFitSteps) {
  class Points final : public ThermalFitData<float> {
   public:
    ThermalPoint<float> point(std::size_t i) const override { return points[i]; }
    float temperature(std::size_t i) const override { return points[i].temperature_c; }
    void put(int parameter, int order, const float (&coefficient)[kMaxThermalOrder + 1]) override {
      model.order[parameter] = static_cast<std::uint8_t>(order);
      for (int k = 0; k <= kMaxThermalOrder; ++k) model.coefficient[parameter][k] = coefficient[k];
    }
    ThermalPoint<float> points[6];
    ThermalModel<float> model;
  } data;
  for (int i = 0; i < 6; ++i) {
    data.points[i].temperature_c = -20.0f + 16.0f * static_cast<float>(i);
    for (int q = 0; q < kThermalParameters; ++q) {
      data.points[i].value[q] =
          100.0f * static_cast<float>(q) + 0.5f * data.points[i].temperature_c;
      data.points[i].sigma[q] = 1.0f;
    }
  }
  ThermalFit<float> fit;
  Status status = Status::kBadState;
  int steps = 0;
  const long count = allocations_during([&] {
    status = fit.begin(6, ThermalFitConfig<float>{});
    while (status == Status::kOk || status == Status::kBusy) {
      status = fit.step(data);
      ++steps;
      if (status == Status::kOk) break;
    }
  });
  EXPECT_EQ(status, Status::kOk);
  EXPECT_GT(steps, 1);
  EXPECT_EQ(count, 0);
}

}  // namespace
}  // namespace psocal
