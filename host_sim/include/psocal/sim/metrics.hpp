// How an estimate is scored against the truth: relative errors of the nine canonical
// parameters, errors of the gauge invariants, and the noise-derived success criterion.
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/model.hpp"

#include <array>

namespace psocal::sim {

/// The nine observable parameters of the canonical forward model, in this order.
constexpr std::size_t kCanonicalParameters = 9;
constexpr const char* kCanonicalNames[kCanonicalParameters] = {"K11", "K12", "K13", "K22", "K23",
                                                               "K33", "Dox", "Doy", "Doz"};

/// Ka's upper triangle (row-major) then Da, of a canonical forward model.
std::array<double, kCanonicalParameters> canonical_parameters(const ForwardModel<double>& m);

/// |estimate - truth| / |truth| per canonical parameter (inf where the truth is 0 and the
/// estimate is not).
std::array<double, kCanonicalParameters> relative_errors(const ForwardModel<double>& estimate,
                                                         const ForwardModel<double>& truth);

/// Largest entry of relative_errors().
double max_relative_error(const ForwardModel<double>& estimate, const ForwardModel<double>& truth);

/// Errors of the gauge invariants, each relative in the Frobenius / Euclidean norm.
struct InvariantErrors {
  double KaKaT = 0.0;  ///< |Ka Ka^T - truth| / |truth Ka Ka^T|.
  double Da = 0.0;     ///< |Da - truth Da| / |truth Da|.
};
InvariantErrors invariant_errors(const ForwardModel<double>& estimate,
                                 const ForwardModel<double>& truth);

/// The standard deviation, in g, of the norm residual r = g - |f| of one pose's mean reading.
/// Per gate an axis has variance noise^2 (counts per second)^2 plus the counter's quantisation,
/// 1 / (6 T^2) (the difference of two uniform sub-pulse phases); `gates` readings are averaged;
/// the counts-to-g factor is bounded by the largest singular value of K = Ka^-1.
double norm_residual_sigma(const ForwardModel<double>& truth, double noise_counts,
                           double gate_seconds, int gates, bool quantised);

/// Tolerances on the nine canonical normalised parameters (Kn upper triangle, f0n):
/// tolerance_i = 5 sqrt(CRB_ii) + 1e-9 |theta_i| + 1e-12, CRB = sigma^2 I^-1 with I the Fisher
/// information of the problem's poses at the canonical truth.
struct SuccessCriterion {
  std::array<double, kCanonicalParameters> truth{};      ///< Canonical normalised true values.
  std::array<double, kCanonicalParameters> tolerance{};  ///< Allowed absolute deviations.
};
SuccessCriterion success_criterion(const CalibrationProblem<double>& problem,
                                   const ForwardModel<double>& truth, double sigma_g);

/// True when every canonical normalised parameter of `estimate` is within tolerance.
bool meets(const SuccessCriterion& criterion, const NormalisedModel<double>& estimate);

}  // namespace psocal::sim
