#include "psocal/sim/metrics.hpp"

#include "psocal/fisher.hpp"
#include "psocal/gauge.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace psocal::sim {

std::array<double, kCanonicalParameters> canonical_parameters(const ForwardModel<double>& m) {
  return {m.Ka(0, 0), m.Ka(0, 1), m.Ka(0, 2), m.Ka(1, 1), m.Ka(1, 2),
          m.Ka(2, 2), m.Da(0),    m.Da(1),    m.Da(2)};
}

std::array<double, kCanonicalParameters> relative_errors(const ForwardModel<double>& estimate,
                                                         const ForwardModel<double>& truth) {
  const std::array<double, kCanonicalParameters> e = canonical_parameters(estimate);
  const std::array<double, kCanonicalParameters> t = canonical_parameters(truth);
  std::array<double, kCanonicalParameters> out{};
  for (std::size_t i = 0; i < kCanonicalParameters; ++i) {
    const double deviation = std::abs(e[i] - t[i]);
    if (t[i] != 0.0) {
      out[i] = deviation / std::abs(t[i]);
    } else {
      out[i] = deviation == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
    }
    if (std::isnan(out[i])) out[i] = std::numeric_limits<double>::infinity();
  }
  return out;
}

double max_relative_error(const ForwardModel<double>& estimate, const ForwardModel<double>& truth) {
  double worst = 0.0;
  for (double e : relative_errors(estimate, truth)) worst = e > worst ? e : worst;
  return worst;
}

InvariantErrors invariant_errors(const ForwardModel<double>& estimate,
                                 const ForwardModel<double>& truth) {
  const GaugeInvariants<double> e = invariants(estimate);
  const GaugeInvariants<double> t = invariants(truth);
  return {(e.KaKaT - t.KaKaT).norm() / t.KaKaT.norm(), (e.Da - t.Da).norm() / t.Da.norm()};
}

double norm_residual_sigma(const ForwardModel<double>& truth, double noise_counts,
                           double gate_seconds, int gates, bool quantised) {
  const double T = gate_seconds;
  const double M = static_cast<double>(gates);
  // Averaging M gates: the white noise falls as 1/M in variance; the quantisation error of
  // the sum telescopes to (first phase - last phase) / (M T), so it falls as 1/M^2.
  double variance = noise_counts * noise_counts / M;
  if (quantised) variance += 1.0 / (6.0 * M * M * T * T);
  // r = g - |f|, delta r = -u^T K delta N with u = f / |f|: |K^T u| <= sigma_max(K).
  // sigma_max(K) = 1 / sigma_min(Ka) = 1 / sqrt(lambda_min(Ka Ka^T)).
  const Eigen::SelfAdjointEigenSolver<Mat3<double>> eigen(truth.Ka * truth.Ka.transpose(),
                                                          Eigen::EigenvaluesOnly);
  const double largest_gain = 1.0 / std::sqrt(eigen.eigenvalues()(0));
  return std::sqrt(variance) * largest_gain;
}

SuccessCriterion success_criterion(const CalibrationProblem<double>& problem,
                                   const ForwardModel<double>& truth, double sigma_g) {
  ForwardModel<double> canonical;
  InverseModel<double> inverse;
  if (canonicalise(truth, canonical) != Status::kOk ||
      to_inverse(canonical, inverse) != Status::kOk) {
    throw std::invalid_argument("true sensor is singular");
  }
  const NormalisedModel<double> model = problem.to_normalised(inverse);
  const FisherReport<double> fisher =
      fisher_information(problem.normalised_poses(), model, problem.gravity());
  const Information<double> crb = sigma_g * sigma_g * fisher.information.inverse();
  SuccessCriterion criterion;
  pack(Parameterization::kGaugeFixed9, model, criterion.truth.data());
  for (std::size_t i = 0; i < kCanonicalParameters; ++i) {
    const Eigen::Index k = static_cast<Eigen::Index>(i);
    criterion.tolerance[i] =
        5.0 * std::sqrt(crb(k, k)) + 1e-9 * std::abs(criterion.truth[i]) + 1e-12;
  }
  return criterion;
}

bool meets(const SuccessCriterion& criterion, const NormalisedModel<double>& estimate) {
  std::array<double, kCanonicalParameters> theta{};
  pack(Parameterization::kGaugeFixed9, estimate, theta.data());
  for (std::size_t i = 0; i < kCanonicalParameters; ++i) {
    // Written so that NaN fails.
    if (!(std::abs(theta[i] - criterion.truth[i]) <= criterion.tolerance[i])) return false;
  }
  return true;
}

}  // namespace psocal::sim
