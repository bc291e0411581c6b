// The three ways psocal-sim solves a calibration problem, timed and reported in canonical form.
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/calibrator.hpp"

#include <cstdint>

namespace psocal::sim {

enum class Method : std::uint8_t {
  kNewton,      ///< The paper's baseline: Newton iteration on the twelve pose equations.
  kPso,         ///< The particle swarm alone, with a generous budget.
  kPsoLm,       ///< The swarm followed by the Levenberg-Marquardt polish (search = kSwarm).
  kClosedForm,  ///< The closed form alone (no polish, no swarm).
  kGuided,      ///< The default pipeline: closed form, polish, certificate, swarm if uncertified.
};

constexpr Method kAllMethods[] = {Method::kNewton, Method::kPso, Method::kPsoLm,
                                  Method::kClosedForm, Method::kGuided};

/// "newton", "pso", "pso_lm", "closed_form" or "cf_lm".
constexpr const char* method_name(Method method) {
  switch (method) {
    case Method::kNewton: return "newton";
    case Method::kPso: return "pso";
    case Method::kPsoLm: return "pso_lm";
    case Method::kClosedForm: return "closed_form";
    case Method::kGuided: return "cf_lm";
  }
  return "unknown";
}

/// The seed paper's method as the calibrator runs it: search = kSwarm, then the polish.
CalibratorConfig<double> paper_config();

/// The swarm-only configuration: no polish, a budget large enough that the swarm stops by
/// stagnation rather than by the iteration limit on the Table 2 problem.
CalibratorConfig<double> swarm_only_config();

struct MethodOutcome {
  Method method = Method::kNewton;
  Status status = Status::kBadState;  ///< The method's own verdict.
  bool has_estimate = false;  ///< A finite, canonicalisable estimate exists (even if status != ok).
  InverseModel<double> inverse{};        ///< Canonical K (g per count), f0 (g).
  ForwardModel<double> forward{};        ///< Canonical Ka, Da (Ka's lower triangle exactly zero).
  NormalisedModel<double> normalised{};  ///< Canonical estimate in normalised coordinates.
  double cost = 0.0;                     ///< Eq. (7) at the estimate, g^4.
  std::uint32_t evaluations = 0;         ///< Cost (Newton: system) evaluations.
  double solve_us = 0.0;                 ///< Best wall time over the repetitions, microseconds.
  int jacobian_rank = -1;                ///< Newton only: smallest rank of the 12x12 Jacobian met.
  Certificate<double> certificate{};     ///< Of the estimate (every method but Newton).
  bool used_swarm = false;               ///< The calibrator ran its swarm.
};

struct SolveSettings {
  CalibratorConfig<double> swarm_only = swarm_only_config();  ///< Configuration of kPso.
  int repetitions = 1;  ///< Timing: solve this many times (>= 1), keep the shortest.
};

/// The lowest eq. (7) cost that `starts` Levenberg-Marquardt polishes (200 iterations each) from
/// uniform random points of the gauge-fixed search box reach: the many-start search a
/// certificate is checked against.
double many_start_minimum(const CalibrationProblem<double>& problem, int starts,
                          std::uint64_t seed);

/// Solves `problem` by `method`, settings.repetitions times, keeping the shortest time; every
/// repetition computes the same result (the swarm is seeded by `seed`).
MethodOutcome solve(Method method, const CalibrationProblem<double>& problem, std::uint32_t seed,
                    const SolveSettings& settings);

}  // namespace psocal::sim
