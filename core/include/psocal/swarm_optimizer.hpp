// Particle swarm optimiser of the seed's section 2, eq. (8), heap-free and incremental.
//
// The logic lives in SwarmOptimizerBase, which is not templated on capacity; SwarmOptimizer<
// Scalar, MaxDim, Size> owns the storage (ETL style). step() performs one swarm iteration
// (Size cost evaluations), so a poll loop can serve its bus between iterations.
#pragma once

#include "psocal/random.hpp"
#include "psocal/status.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace psocal {

/// A function to minimise over a box. Implementations must be pure (same x, same value).
template <typename Scalar>
class Objective {
 public:
  Objective() = default;
  Objective(const Objective&) = delete;
  Objective& operator=(const Objective&) = delete;
  /// Number of coordinates x has.
  virtual int dimension() const = 0;
  /// Value at x[0 .. dimension()); may be +inf or NaN where undefined (treated as worst).
  virtual Scalar evaluate(const Scalar* x) const = 0;

 protected:
  ~Objective() = default;
};

/// Swarm coefficients and stop rules. Defaults satisfy the stability condition with margin.
template <typename Scalar>
struct SwarmConfig {
  Scalar inertia_start = Scalar(0.9);  ///< w at the first iteration (global search), in (0, 1).
  Scalar inertia_end = Scalar(0.4);    ///< w from schedule_iterations on (local search), (0, 1).
  std::uint32_t schedule_iterations = 60;  ///< Iterations over which w falls linearly; >= 1.
  Scalar c1 = Scalar(1.3);                 ///< Eq. (8) weight of the pull to the global best, >= 0.
  Scalar c2 = Scalar(1.3);  ///< Eq. (8) weight of the pull to the particle's own best, >= 0.
  Scalar velocity_clamp = Scalar(0.25);      ///< vmax as a fraction of each box side, in (0, 1].
  std::uint32_t max_iterations = 60;         ///< Iteration budget, >= 1.
  Scalar cost_tolerance = Scalar(0);         ///< Stop once the best cost is at or below this.
  std::uint32_t stagnation_iterations = 20;  ///< Stop after this many iterations without ...
  Scalar stagnation_improvement = Scalar(1e-3);  ///< ... a relative best-cost drop above this.
};

/// Why a run is over (or that it is not).
enum class SwarmStop : std::uint8_t {
  kRunning,         ///< step() has more to do.
  kCostTolerance,   ///< Best cost reached cost_tolerance.
  kStagnation,      ///< No progress over stagnation_iterations.
  kIterationLimit,  ///< max_iterations spent.
  kNotStarted,      ///< No successful start(): step() has nothing to do.
};

/// The stability condition of the seed's section 2.2 for every w the schedule takes:
/// 0 < w < 1 and c1 + c2 < 2 w + 2 (the worst case r1 = r2 = 1). kUnstableCoefficients
/// otherwise; kInvalidArgument for other out-of-range fields; kNonFiniteInput for NaN.
template <typename Scalar>
Status validate(const SwarmConfig<Scalar>& config);

template <typename Scalar>
class SwarmOptimizerBase {
 public:
  SwarmOptimizerBase(const SwarmOptimizerBase&) = delete;
  SwarmOptimizerBase& operator=(const SwarmOptimizerBase&) = delete;

  /// Starts a run over the box [lower, upper] (objective.dimension() entries each) with the
  /// PRNG seeded by `seed`. Errors: validate(config); kInvalidArgument when the dimension
  /// exceeds the capacity or a box side is not positive; kNonFiniteInput for NaN bounds.
  /// The swarm is initialised (Size evaluations) by the first step(), not here. With `initial`
  /// (dimension() coordinates, clamped to the box) particle 0 starts there instead of at its
  /// random draw; the PRNG stream is the same either way, so every other particle is too.
  Status start(const Objective<Scalar>& objective, const Scalar* lower, const Scalar* upper,
               const SwarmConfig<Scalar>& config, std::uint32_t seed,
               const Scalar* initial = nullptr);

  /// One iteration (Size evaluations). Returns kRunning until a stop rule fires.
  SwarmStop step();
  /// Part of an iteration: the next `particles` (>= 1) particles of the initialisation or
  /// iteration under way, and its end once its last particle moved. Any split gives the
  /// result of step(), bit for bit: the global best moves only at an iteration's end.
  SwarmStop advance(int particles);
  /// Steps until a stop rule fires.
  SwarmStop run();

  /// The reason the run ended, or kRunning.
  SwarmStop stop_reason() const { return stop_; }
  /// Best point found, dimension() coordinates (valid after the first step()).
  const Scalar* best_position() const { return best_; }
  /// Cost at best_position(); +inf before the first step().
  Scalar best_cost() const { return best_cost_; }
  /// Completed iterations (initialisation not counted).
  std::uint32_t iterations() const { return iteration_; }
  /// Objective evaluations so far.
  std::uint32_t evaluations() const { return evaluations_; }
  /// Coordinates of the running problem.
  int dimension() const { return dim_; }
  /// Inertia used by iteration k of the schedule.
  Scalar inertia(std::uint32_t k) const;

 protected:
  struct Storage {
    Scalar* position;       // size x capacity
    Scalar* velocity;       // size x capacity
    Scalar* personal;       // size x capacity: each particle's best
    Scalar* personal_cost;  // size
    Scalar* best;           // capacity
    Scalar* lower;          // capacity
    Scalar* upper;          // capacity
    Scalar* vmax;           // capacity
  };
  SwarmOptimizerBase(const Storage& storage, int capacity, int size);
  ~SwarmOptimizerBase() = default;

 private:
  Scalar evaluate(const Scalar* x);
  void initialise_particle(int i);
  void move_particle(int i);
  void finish_iteration();
  void check_stop();

  Storage s_;
  Scalar* best_;
  int capacity_;
  int size_;
  int dim_ = 0;
  const Objective<Scalar>* objective_ = nullptr;
  SwarmConfig<Scalar> config_{};
  Random random_{};
  Scalar best_cost_ = Scalar(0);
  Scalar stagnation_reference_ = Scalar(0);
  std::uint32_t stagnation_since_ = 0;
  std::uint32_t iteration_ = 0;
  std::uint32_t evaluations_ = 0;
  int next_particle_ = 0;  // first particle the current initialisation or iteration has not moved
  bool initialised_ = false;
  bool seeded_ = false;  // particle 0 starts at the seed held in its personal best
  SwarmStop stop_ = SwarmStop::kNotStarted;
};

namespace detail {

/// The arrays of a SwarmOptimizer. A base class listed before SwarmOptimizerBase, so that they
/// are constructed before that base is handed their addresses.
template <typename Scalar, int MaxDim, int Size>
struct SwarmArrays {
  static constexpr std::size_t kCells =
      static_cast<std::size_t>(MaxDim) * static_cast<std::size_t>(Size);
  std::array<Scalar, kCells> position{};
  std::array<Scalar, kCells> velocity{};
  std::array<Scalar, kCells> personal{};
  std::array<Scalar, static_cast<std::size_t>(Size)> personal_cost{};
  std::array<Scalar, static_cast<std::size_t>(MaxDim)> best{};
  std::array<Scalar, static_cast<std::size_t>(MaxDim)> lower{};
  std::array<Scalar, static_cast<std::size_t>(MaxDim)> upper{};
  std::array<Scalar, static_cast<std::size_t>(MaxDim)> vmax{};
};

}  // namespace detail

/// A swarm of `Size` particles for problems of up to `MaxDim` coordinates, storage inside.
template <typename Scalar, int MaxDim, int Size>
class SwarmOptimizer : private detail::SwarmArrays<Scalar, MaxDim, Size>,
                       public SwarmOptimizerBase<Scalar> {
  static_assert(MaxDim >= 1, "a problem has at least one coordinate");
  static_assert(Size >= 2, "a swarm needs at least two particles");
  using Arrays = detail::SwarmArrays<Scalar, MaxDim, Size>;

 public:
  SwarmOptimizer()
      : Arrays(),
        SwarmOptimizerBase<Scalar>(
            {Arrays::position.data(), Arrays::velocity.data(), Arrays::personal.data(),
             Arrays::personal_cost.data(), Arrays::best.data(), Arrays::lower.data(),
             Arrays::upper.data(), Arrays::vmax.data()},
            MaxDim, Size) {}
};

}  // namespace psocal
