#include "psocal/swarm_optimizer.hpp"

#include <cmath>
#include <limits>

namespace psocal {

template <typename Scalar>
Status validate(const SwarmConfig<Scalar>& c) {
  if (!std::isfinite(c.inertia_start) || !std::isfinite(c.inertia_end) || !std::isfinite(c.c1) ||
      !std::isfinite(c.c2) || !std::isfinite(c.velocity_clamp) || std::isnan(c.cost_tolerance) ||
      !std::isfinite(c.stagnation_improvement)) {
    return Status::kNonFiniteInput;
  }
  // w moves linearly between its ends, so checking both ends checks every iteration.
  const Scalar w_min = c.inertia_start < c.inertia_end ? c.inertia_start : c.inertia_end;
  const Scalar w_max = c.inertia_start < c.inertia_end ? c.inertia_end : c.inertia_start;
  if (c.c1 < Scalar(0) || c.c2 < Scalar(0)) return Status::kInvalidArgument;
  if (!(w_min > Scalar(0)) || !(w_max < Scalar(1)) ||
      !(c.c1 + c.c2 < Scalar(2) * w_min + Scalar(2))) {
    return Status::kUnstableCoefficients;
  }
  if (!(c.velocity_clamp > Scalar(0) && c.velocity_clamp <= Scalar(1)) || c.max_iterations == 0 ||
      c.schedule_iterations == 0 || c.stagnation_iterations == 0 ||
      c.stagnation_improvement < Scalar(0)) {
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

template <typename Scalar>
SwarmOptimizerBase<Scalar>::SwarmOptimizerBase(const Storage& storage, int capacity, int size)
    : s_(storage), best_(storage.best), capacity_(capacity), size_(size) {}

template <typename Scalar>
Status SwarmOptimizerBase<Scalar>::start(const Objective<Scalar>& objective, const Scalar* lower,
                                         const Scalar* upper, const SwarmConfig<Scalar>& config,
                                         std::uint32_t seed, const Scalar* initial) {
  stop_ = SwarmStop::kNotStarted;  // a refused start leaves nothing to step
  const Status status = validate(config);
  if (status != Status::kOk) return status;
  const int dim = objective.dimension();
  if (dim < 1 || dim > capacity_) return Status::kInvalidArgument;
  for (int d = 0; d < dim; ++d) {
    if (!std::isfinite(lower[d]) || !std::isfinite(upper[d])) return Status::kNonFiniteInput;
    if (!(upper[d] > lower[d])) return Status::kInvalidArgument;
  }
  for (int d = 0; d < dim; ++d) {
    s_.lower[d] = lower[d];
    s_.upper[d] = upper[d];
    s_.vmax[d] = config.velocity_clamp * (upper[d] - lower[d]);
  }
  seeded_ = initial != nullptr;
  if (seeded_) {
    for (int d = 0; d < dim; ++d) {
      const Scalar v = std::isfinite(initial[d]) ? initial[d] : (lower[d] + upper[d]) / Scalar(2);
      s_.personal[d] = v < lower[d] ? lower[d] : (v > upper[d] ? upper[d] : v);
    }
  }
  objective_ = &objective;
  config_ = config;
  dim_ = dim;
  random_.reseed(seed);
  best_cost_ = std::numeric_limits<Scalar>::infinity();
  iteration_ = 0;
  evaluations_ = 0;
  stagnation_since_ = 0;
  initialised_ = false;
  next_particle_ = 0;
  stop_ = SwarmStop::kRunning;
  return Status::kOk;
}

template <typename Scalar>
Scalar SwarmOptimizerBase<Scalar>::inertia(std::uint32_t k) const {
  if (k >= config_.schedule_iterations) return config_.inertia_end;
  const Scalar t = static_cast<Scalar>(k) / static_cast<Scalar>(config_.schedule_iterations);
  return config_.inertia_start + t * (config_.inertia_end - config_.inertia_start);
}

template <typename Scalar>
Scalar SwarmOptimizerBase<Scalar>::evaluate(const Scalar* x) {
  ++evaluations_;
  const Scalar value = objective_->evaluate(x);
  // NaN compares false with everything; make it the worst value so it is never kept as a best.
  return std::isnan(value) ? std::numeric_limits<Scalar>::infinity() : value;
}

template <typename Scalar>
void SwarmOptimizerBase<Scalar>::initialise_particle(int i) {
  Scalar* x = s_.position + i * capacity_;
  Scalar* v = s_.velocity + i * capacity_;
  Scalar* p = s_.personal + i * capacity_;
  for (int d = 0; d < dim_; ++d) {
    const Scalar side = s_.upper[d] - s_.lower[d];
    const Scalar drawn = s_.lower[d] + random_.template uniform<Scalar>() * side;
    x[d] = i == 0 && seeded_ ? p[d] : drawn;  // a seed waits in particle 0's personal best
    v[d] = (Scalar(2) * random_.template uniform<Scalar>() - Scalar(1)) * s_.vmax[d];
    p[d] = x[d];
  }
  const Scalar cost = evaluate(x);
  s_.personal_cost[i] = cost;
  if (i == 0 || cost < best_cost_) {
    best_cost_ = cost;
    for (int d = 0; d < dim_; ++d) best_[d] = x[d];
  }
}

template <typename Scalar>
void SwarmOptimizerBase<Scalar>::move_particle(int i) {
  // Locals: the particle arrays are written through Scalar pointers, which could alias the
  // configuration as far as the compiler knows; copies keep the inner loop in registers.
  const Scalar w = inertia(iteration_);
  const Scalar c1 = config_.c1;
  const Scalar c2 = config_.c2;
  const Scalar* const lower = s_.lower;
  const Scalar* const upper = s_.upper;
  const Scalar* const vmax = s_.vmax;
  const Scalar* const best = best_;
  const int dim = dim_;
  Scalar* x = s_.position + i * capacity_;
  Scalar* v = s_.velocity + i * capacity_;
  const Scalar* p = s_.personal + i * capacity_;
  for (int d = 0; d < dim; ++d) {
    const Scalar r1 = random_.template uniform<Scalar>();
    const Scalar r2 = random_.template uniform<Scalar>();
    // Eq. (8): c1 pulls to the global best, c2 to the particle's own best.
    Scalar vd = w * v[d] + c1 * r1 * (best[d] - x[d]) + c2 * r2 * (p[d] - x[d]);
    if (vd > vmax[d]) vd = vmax[d];
    if (vd < -vmax[d]) vd = -vmax[d];
    Scalar xd = x[d] + vd;
    // A particle leaving the box stops at its wall and bounces back with a random part of
    // its speed. Merely stopping it there (zero velocity) lets the swarm collapse onto a
    // wall once its bests sit there: no pull and no inertia would carry it back inside.
    if (xd < lower[d]) {
      xd = lower[d];
      vd = -vd * random_.template uniform<Scalar>();
    } else if (xd > upper[d]) {
      xd = upper[d];
      vd = -vd * random_.template uniform<Scalar>();
    }
    x[d] = xd;
    v[d] = vd;
  }
  const Scalar cost = evaluate(x);
  if (cost < s_.personal_cost[i]) {
    s_.personal_cost[i] = cost;
    Scalar* personal = s_.personal + i * capacity_;
    for (int d = 0; d < dim; ++d) personal[d] = x[d];
  }
}

template <typename Scalar>
void SwarmOptimizerBase<Scalar>::finish_iteration() {
  // Synchronous update: the global best moves once per iteration, after every particle moved.
  for (int i = 0; i < size_; ++i) {
    if (s_.personal_cost[i] < best_cost_) {
      best_cost_ = s_.personal_cost[i];
      const Scalar* p = s_.personal + i * capacity_;
      for (int d = 0; d < dim_; ++d) best_[d] = p[d];
    }
  }
  ++iteration_;
}

template <typename Scalar>
void SwarmOptimizerBase<Scalar>::check_stop() {
  if (best_cost_ <= config_.cost_tolerance) {
    stop_ = SwarmStop::kCostTolerance;
  } else if (iteration_ >= config_.max_iterations) {
    stop_ = SwarmStop::kIterationLimit;
  } else {
    // Stagnation: the best cost has not fallen by the required fraction for too long.
    if (best_cost_ < stagnation_reference_ * (Scalar(1) - config_.stagnation_improvement)) {
      stagnation_reference_ = best_cost_;
      stagnation_since_ = iteration_;
    } else if (iteration_ - stagnation_since_ >= config_.stagnation_iterations) {
      stop_ = SwarmStop::kStagnation;
    }
  }
}

template <typename Scalar>
SwarmStop SwarmOptimizerBase<Scalar>::advance(int particles) {
  if (stop_ != SwarmStop::kRunning) return stop_;
  if (particles < 1) particles = 1;
  for (int k = 0; k < particles && next_particle_ < size_; ++k, ++next_particle_) {
    if (initialised_) {
      move_particle(next_particle_);
    } else {
      initialise_particle(next_particle_);
    }
  }
  if (next_particle_ < size_) return stop_;
  next_particle_ = 0;
  if (initialised_) {
    finish_iteration();
  } else {
    stagnation_reference_ = best_cost_;
    initialised_ = true;
  }
  check_stop();
  return stop_;
}

template <typename Scalar>
SwarmStop SwarmOptimizerBase<Scalar>::step() {
  return advance(size_);
}

template <typename Scalar>
SwarmStop SwarmOptimizerBase<Scalar>::run() {
  while (step() == SwarmStop::kRunning) {
  }
  return stop_;
}

template Status validate(const SwarmConfig<float>&);
template Status validate(const SwarmConfig<double>&);
template class SwarmOptimizerBase<float>;
template class SwarmOptimizerBase<double>;

}  // namespace psocal
