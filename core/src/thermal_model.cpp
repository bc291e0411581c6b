#include "psocal/thermal_model.hpp"

#include "psocal/small_linalg.hpp"

#include <cmath>
#include <limits>

namespace psocal {
namespace {

constexpr int kTerms = kMaxThermalOrder + 1;

/// 1, x, x^2, x^3.
template <typename Scalar>
Vec<Scalar, kTerms> powers(Scalar x) {
  Vec<Scalar, kTerms> p;
  p(0) = Scalar(1);
  for (int k = 1; k < kTerms; ++k) p(k) = p(k - 1) * x;
  return p;
}

/// One parameter's weighted least-squares fit of `order` in the scaled variable x.
template <typename Scalar>
struct OrderFit {
  bool ok = false;
  Vec<Scalar, kTerms> a = Vec<Scalar, kTerms>::Zero();  ///< Coefficients of x^k.
  Scalar score = std::numeric_limits<Scalar>::infinity();  ///< PRESS or BIC; lower is better.
};

template <typename Scalar>
OrderFit<Scalar> fit_order(const Scalar* x, const Scalar* y, const Scalar* w, std::size_t n,
                           int order, OrderCriterion criterion) {
  OrderFit<Scalar> fit;
  // Normal equations; the unused higher terms get an identity block, so they solve to 0.
  Mat<Scalar, kTerms, kTerms> normal = Mat<Scalar, kTerms, kTerms>::Zero();
  Vec<Scalar, kTerms> rhs = Vec<Scalar, kTerms>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    Vec<Scalar, kTerms> phi = powers(x[i]);
    for (int k = order + 1; k < kTerms; ++k) phi(k) = Scalar(0);
    normal += w[i] * phi * phi.transpose();
    rhs += w[i] * y[i] * phi;
  }
  for (int k = order + 1; k < kTerms; ++k) normal(k, k) = Scalar(1);
  Mat<Scalar, kTerms, kTerms> factor = normal;
  if (!cholesky(factor)) return fit;
  // Relative conditioning: a pivot far below the largest means the temperatures do not
  // separate this order's terms.
  Scalar smallest = std::abs(factor(0, 0)), largest = smallest;
  for (int k = 1; k <= order; ++k) {
    smallest = std::min(smallest, std::abs(factor(k, k)));
    largest = std::max(largest, std::abs(factor(k, k)));
  }
  if (!(smallest > largest * Scalar(1e-6))) return fit;
  fit.a = cholesky_solve(factor, rhs);
  Scalar chi2 = 0, press = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Vec<Scalar, kTerms> phi = powers(x[i]);
    for (int k = order + 1; k < kTerms; ++k) phi(k) = Scalar(0);
    const Scalar r = y[i] - phi.dot(fit.a);
    chi2 += w[i] * r * r;
    const Scalar leverage = w[i] * phi.dot(cholesky_solve(factor, phi));
    const Scalar left_out = r / (Scalar(1) - leverage);  // the residual with i left out
    press += Scalar(1) - leverage > Scalar(1e-6) ? w[i] * left_out * left_out
                                                 : std::numeric_limits<Scalar>::infinity();
  }
  const Scalar terms = static_cast<Scalar>(order + 1);
  fit.score = criterion == OrderCriterion::kHeldOut
                  ? press
                  : chi2 + terms * std::log(static_cast<Scalar>(n));
  fit.ok = std::isfinite(fit.a.sum());
  return fit;
}

}  // namespace

template <typename Scalar>
Status fit_thermal_model(const ThermalPoint<Scalar>* points, std::size_t count,
                         const ThermalFitConfig<Scalar>& config, ThermalModel<Scalar>& model) {
  if (count == 0 || points == nullptr) return Status::kTooFewPoses;
  if (count > kMaxThermalPoints) return Status::kCapacityExceeded;
  if (config.max_order < 0 || config.max_order > kMaxThermalOrder ||
      !std::isfinite(config.reference_c)) {
    return Status::kInvalidArgument;
  }
  ThermalModel<Scalar> out;
  out.reference_c = config.reference_c;
  out.min_c = out.max_c = points[0].temperature_c;
  for (std::size_t i = 0; i < count; ++i) {
    const ThermalPoint<Scalar>& p = points[i];
    if (!std::isfinite(p.temperature_c)) return Status::kNonFiniteInput;
    for (int q = 0; q < kThermalParameters; ++q) {
      if (!std::isfinite(p.value[q]) || !std::isfinite(p.sigma[q])) return Status::kNonFiniteInput;
      if (!(p.sigma[q] > 0)) return Status::kInvalidArgument;
    }
    out.min_c = std::min(out.min_c, p.temperature_c);
    out.max_c = std::max(out.max_c, p.temperature_c);
  }
  // Distinct temperatures (within 0.01 K) bound the order any criterion may pick.
  std::size_t distinct = 0;
  for (std::size_t i = 0; i < count; ++i) {
    bool seen = false;
    for (std::size_t j = 0; j < i; ++j) {
      seen = seen || std::abs(points[i].temperature_c - points[j].temperature_c) < Scalar(0.01);
    }
    if (!seen) ++distinct;
  }
  // Held-out: the small-sample penalty below needs n > order + 2 points.
  const int held_out_margin = config.criterion == OrderCriterion::kHeldOut ? 3 : 1;
  int top = config.max_order;
  while (top > 0 && static_cast<int>(distinct) < top + held_out_margin) --top;

  // x = (T - Tref) / half-width keeps the normal equations well scaled.
  const Scalar half_width = std::max(
      Scalar(1), std::max(std::abs(out.max_c - config.reference_c),
                          std::abs(out.min_c - config.reference_c)));
  Scalar x[kMaxThermalPoints], y[kMaxThermalPoints], w[kMaxThermalPoints];
  for (std::size_t i = 0; i < count; ++i) x[i] = (points[i].temperature_c - config.reference_c) / half_width;
  for (int q = 0; q < kThermalParameters; ++q) {
    Scalar mean_variance = 0;
    for (std::size_t i = 0; i < count; ++i) {
      mean_variance += points[i].sigma[q] * points[i].sigma[q] / static_cast<Scalar>(count);
    }
    for (std::size_t i = 0; i < count; ++i) {
      y[i] = points[i].value[q];
      w[i] = Scalar(1) / (config.weighting == ThermalWeighting::kPooled
                              ? mean_variance
                              : points[i].sigma[q] * points[i].sigma[q]);
    }
    OrderFit<Scalar> best;
    int best_order = 0;
    // Leave-one-out alone picks too high an order about a time in four (it is not
    // consistent), and far more often with few points, where one residual pattern decides:
    // each order pays, on top of its weighted PRESS, 2 per term beyond the first (as in AIC)
    // and AICc's small-sample term 2p(p+1)/(n-p-1) for its p terms, which grows without
    // bound as n comes down to p + 1. BIC carries its own penalty.
    const Scalar n = static_cast<Scalar>(count);
    const auto penalty = [&](int order) {
      if (config.criterion != OrderCriterion::kHeldOut) return Scalar(0);
      const Scalar p = static_cast<Scalar>(order + 1);
      if (!(n - p - Scalar(1) > Scalar(0))) return std::numeric_limits<Scalar>::infinity();
      return Scalar(2) * (p - Scalar(1)) + Scalar(2) * p * (p + Scalar(1)) / (n - p - Scalar(1));
    };
    Scalar best_penalised = std::numeric_limits<Scalar>::infinity();
    for (int order = 0; order <= top; ++order) {
      const OrderFit<Scalar> fit = fit_order(x, y, w, count, order, config.criterion);
      const Scalar penalised = fit.score + penalty(order);
      // A higher order must do better, penalty included; ties keep the simpler model.
      if (fit.ok && (!best.ok || penalised < best_penalised)) {
        best_penalised = penalised;
        best = fit;
        best_order = order;
      }
    }
    if (!best.ok) {
      // Even order 0 failed its criterion (held-out with one point): the weighted mean.
      best = fit_order(x, y, w, count, 0, OrderCriterion::kBic);
      best_order = 0;
      if (!best.ok) return Status::kNonFiniteInput;
    }
    out.order[q] = static_cast<std::uint8_t>(best_order);
    Scalar scale = Scalar(1);
    for (int k = 0; k < kTerms; ++k) {
      out.coefficient[q][k] = k <= best_order ? best.a(k) / scale : Scalar(0);
      scale *= half_width;
    }
  }
  out.points = static_cast<std::uint8_t>(count);
  model = out;
  return Status::kOk;
}

template <typename Scalar>
ThermalEvaluation<Scalar> evaluate(const ThermalModel<Scalar>& model, Scalar t_c) {
  ThermalEvaluation<Scalar> e;
  Scalar t = std::isnan(t_c) ? model.reference_c : t_c;
  e.outside = std::isnan(t_c) || t_c < model.min_c || t_c > model.max_c;
  t = std::min(std::max(t, model.min_c), model.max_c);
  e.applied_c = t;
  const Scalar dt = t - model.reference_c;
  for (int q = 0; q < kThermalParameters; ++q) {
    Scalar v = 0;
    for (int k = kMaxThermalOrder; k >= 0; --k) v = v * dt + model.coefficient[q][k];
    e.value[q] = v;
  }
  return e;
}

template Status fit_thermal_model(const ThermalPoint<float>*, std::size_t,
                                  const ThermalFitConfig<float>&, ThermalModel<float>&);
template Status fit_thermal_model(const ThermalPoint<double>*, std::size_t,
                                  const ThermalFitConfig<double>&, ThermalModel<double>&);
template ThermalEvaluation<float> evaluate(const ThermalModel<float>&, float);
template ThermalEvaluation<double> evaluate(const ThermalModel<double>&, double);

}  // namespace psocal
