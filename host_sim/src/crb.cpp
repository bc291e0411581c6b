#include "psocal/sim/crb.hpp"

#include "psocal/fisher.hpp"
#include "psocal/gauge.hpp"

#include <Eigen/LU>

#include <cmath>
#include <stdexcept>

namespace psocal::sim {

CanonicalArray crb_sigmas(const CalibrationProblem<double>& problem,
                          const ForwardModel<double>& truth, double sigma_g) {
  ForwardModel<double> canonical;
  InverseModel<double> inverse;
  if (canonicalise(truth, canonical) != Status::kOk ||
      to_inverse(canonical, inverse) != Status::kOk) {
    throw std::invalid_argument("true sensor is singular");
  }
  const FisherReport<double> fisher = fisher_information(
      problem.normalised_poses(), problem.to_normalised(inverse), problem.gravity());
  const Information<double> crb = sigma_g * sigma_g * fisher.information.inverse();
  CanonicalArray out{};
  for (std::size_t i = 0; i < kCanonicalParameters; ++i) {
    const Eigen::Index k = static_cast<Eigen::Index>(i);
    out[i] = std::sqrt(crb(k, k));
  }
  return out;
}

CanonicalArray standardised_errors(const NormalisedModel<double>& estimate,
                                   const CanonicalArray& truth, const CanonicalArray& crb_sigma) {
  CanonicalArray theta{};
  pack(Parameterization::kGaugeFixed9, estimate, theta.data());
  CanonicalArray out{};
  for (std::size_t i = 0; i < kCanonicalParameters; ++i) {
    out[i] = (theta[i] - truth[i]) / crb_sigma[i];
  }
  return out;
}

}  // namespace psocal::sim
