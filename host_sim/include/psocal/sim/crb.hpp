// The Cramer-Rao bound of the nine canonical normalised parameters, per parameter, and
// estimation errors measured against it.
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/sim/metrics.hpp"

#include <array>

namespace psocal::sim {

using CanonicalArray = std::array<double, kCanonicalParameters>;

/// sqrt(CRB_ii) of (Kn11 Kn12 Kn13 Kn22 Kn23 Kn33, f0n) for norm-residual noise `sigma_g`,
/// CRB = sigma^2 I^-1 at the canonical truth (as success_criterion uses it).
CanonicalArray crb_sigmas(const CalibrationProblem<double>& problem,
                          const ForwardModel<double>& truth, double sigma_g);

/// (estimate_i - truth_i) / crb_sigma_i, with truth as SuccessCriterion::truth.
CanonicalArray standardised_errors(const NormalisedModel<double>& estimate,
                                   const CanonicalArray& truth, const CanonicalArray& crb_sigma);

}  // namespace psocal::sim
