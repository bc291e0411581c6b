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
  Vec<Scalar, kTerms> a = Vec<Scalar, kTerms>::Zero();     ///< Coefficients of x^k.
  Scalar score = std::numeric_limits<Scalar>::infinity();  ///< PRESS or BIC; lower is better.
};

// The pieces of one order's fit, shared by the one-shot fit and ThermalFit's steps so that
// both run the same arithmetic in the same order (their results are bit-identical).

/// 1, x, .. x^order, zeros above.
template <typename Scalar>
Vec<Scalar, kTerms> basis(Scalar x, int order) {
  Vec<Scalar, kTerms> phi = powers(x);
  for (int k = order + 1; k < kTerms; ++k) phi(k) = Scalar(0);
  return phi;
}

/// Adds one point to the normal equations.
template <typename Scalar>
void accumulate(Mat<Scalar, kTerms, kTerms>& normal, Vec<Scalar, kTerms>& rhs, Scalar x, Scalar y,
                Scalar w, int order) {
  const Vec<Scalar, kTerms> phi = basis(x, order);
  normal += w * phi * phi.transpose();
  rhs += w * y * phi;
}

/// Factors the normal equations in place and solves them into `a`. False when they are
/// singular or the temperatures do not separate this order's terms (`a` untouched).
template <typename Scalar>
bool solve(Mat<Scalar, kTerms, kTerms>& factor, const Vec<Scalar, kTerms>& rhs, int order,
           Vec<Scalar, kTerms>& a) {
  // The unused higher terms get an identity block, so they solve to 0.
  for (int k = order + 1; k < kTerms; ++k) factor(k, k) = Scalar(1);
  if (!cholesky(factor)) return false;
  // Relative conditioning: a pivot far below the largest means the temperatures do not
  // separate this order's terms.
  Scalar smallest = std::abs(factor(0, 0)), largest = smallest;
  for (int k = 1; k <= order; ++k) {
    smallest = std::min(smallest, std::abs(factor(k, k)));
    largest = std::max(largest, std::abs(factor(k, k)));
  }
  if (!(smallest > largest * Scalar(1e-6))) return false;
  a = cholesky_solve(factor, rhs);
  return true;
}

/// One point's share of chi^2 and of the weighted PRESS (its residual with it left out).
template <typename Scalar>
void left_out(const Mat<Scalar, kTerms, kTerms>& factor, const Vec<Scalar, kTerms>& a, Scalar x,
              Scalar y, Scalar w, int order, Scalar& chi2, Scalar& press) {
  const Vec<Scalar, kTerms> phi = basis(x, order);
  const Scalar r = y - phi.dot(a);
  chi2 += w * r * r;
  const Scalar leverage = w * phi.dot(cholesky_solve(factor, phi));
  const Scalar residual = r / (Scalar(1) - leverage);
  press += Scalar(1) - leverage > Scalar(1e-6) ? w * residual * residual
                                               : std::numeric_limits<Scalar>::infinity();
}

/// The order's score once every point is in chi^2 and PRESS.
template <typename Scalar>
void score(OrderFit<Scalar>& fit, Scalar chi2, Scalar press, std::size_t n, int order,
           OrderCriterion criterion) {
  const Scalar terms = static_cast<Scalar>(order + 1);
  fit.score = criterion == OrderCriterion::kHeldOut
                  ? press
                  : chi2 + terms * std::log(static_cast<Scalar>(n));
  fit.ok = std::isfinite(fit.a.sum());
}

template <typename Scalar>
OrderFit<Scalar> fit_order(const Scalar* x, const Scalar* y, const Scalar* w, std::size_t n,
                           int order, OrderCriterion criterion) {
  OrderFit<Scalar> fit;
  Mat<Scalar, kTerms, kTerms> normal = Mat<Scalar, kTerms, kTerms>::Zero();
  Vec<Scalar, kTerms> rhs = Vec<Scalar, kTerms>::Zero();
  for (std::size_t i = 0; i < n; ++i) accumulate(normal, rhs, x[i], y[i], w[i], order);
  if (!solve(normal, rhs, order, fit.a)) return fit;
  Scalar chi2 = 0, press = 0;
  for (std::size_t i = 0; i < n; ++i) left_out(normal, fit.a, x[i], y[i], w[i], order, chi2, press);
  score(fit, chi2, press, n, order, criterion);
  return fit;
}

/// The point's scaled temperature x = (T - Tref) / half-width.
template <typename Scalar>
Scalar scaled(Scalar t_c, Scalar reference_c, Scalar half_width) {
  return (t_c - reference_c) / half_width;
}

/// The held-out criterion's penalty of `order` for n points (0 for BIC, which carries its own).
template <typename Scalar>
Scalar penalty(OrderCriterion criterion, Scalar n, int order) {
  if (criterion != OrderCriterion::kHeldOut) return Scalar(0);
  const Scalar p = static_cast<Scalar>(order + 1);
  if (!(n - p - Scalar(1) > Scalar(0))) return std::numeric_limits<Scalar>::infinity();
  return Scalar(2) * (p - Scalar(1)) + Scalar(2) * p * (p + Scalar(1)) / (n - p - Scalar(1));
}

/// The highest order the distinct temperatures support under `criterion`.
int top_order(int max_order, std::size_t distinct, OrderCriterion criterion) {
  // Held-out: the small-sample penalty needs n > order + 2 points.
  const int held_out_margin = criterion == OrderCriterion::kHeldOut ? 3 : 1;
  int top = max_order;
  while (top > 0 && static_cast<int>(distinct) < top + held_out_margin) --top;
  return top;
}

/// x = (T - Tref) / half-width keeps the normal equations well scaled.
template <typename Scalar>
Scalar half_width_of(Scalar min_c, Scalar max_c, Scalar reference_c) {
  return std::max(Scalar(1),
                  std::max(std::abs(max_c - reference_c), std::abs(min_c - reference_c)));
}

/// Validates the fit's arguments (the statuses fit_thermal_model documents).
template <typename Scalar>
Status check_config(std::size_t count, const ThermalFitConfig<Scalar>& config) {
  if (count == 0) return Status::kTooFewPoses;
  if (count > kMaxThermalPoints) return Status::kCapacityExceeded;
  if (config.max_order < 0 || config.max_order > kMaxThermalOrder ||
      !std::isfinite(config.reference_c)) {
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

/// One point's validation: kNonFiniteInput or kInvalidArgument as fit_thermal_model says.
template <typename Scalar>
Status check_point(const ThermalPoint<Scalar>& p) {
  if (!std::isfinite(p.temperature_c)) return Status::kNonFiniteInput;
  for (int q = 0; q < kThermalParameters; ++q) {
    if (!std::isfinite(p.value[q]) || !std::isfinite(p.sigma[q])) return Status::kNonFiniteInput;
    if (!(p.sigma[q] > 0)) return Status::kInvalidArgument;
  }
  return Status::kOk;
}

/// The model's coefficients of (T - Tref)^k from the fit's of x^k.
template <typename Scalar>
void unscale(const Vec<Scalar, kTerms>& a, int order, Scalar half_width,
             Scalar (&coefficient)[kTerms]) {
  Scalar scale = Scalar(1);
  for (int k = 0; k < kTerms; ++k) {
    coefficient[k] = k <= order ? a(k) / scale : Scalar(0);
    scale *= half_width;
  }
}

}  // namespace

template <typename Scalar>
Status fit_thermal_model(const ThermalPoint<Scalar>* points, std::size_t count,
                         const ThermalFitConfig<Scalar>& config, ThermalModel<Scalar>& model) {
  if (points == nullptr) return Status::kTooFewPoses;
  const Status valid = check_config(count, config);
  if (valid != Status::kOk) return valid;
  ThermalModel<Scalar> out;
  out.reference_c = config.reference_c;
  out.min_c = out.max_c = points[0].temperature_c;
  for (std::size_t i = 0; i < count; ++i) {
    const Status point = check_point(points[i]);
    if (point != Status::kOk) return point;
    out.min_c = std::min(out.min_c, points[i].temperature_c);
    out.max_c = std::max(out.max_c, points[i].temperature_c);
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
  const int top = top_order(config.max_order, distinct, config.criterion);

  const Scalar half_width = half_width_of(out.min_c, out.max_c, config.reference_c);
  Scalar x[kMaxThermalPoints], y[kMaxThermalPoints], w[kMaxThermalPoints];
  for (std::size_t i = 0; i < count; ++i) {
    x[i] = scaled(points[i].temperature_c, config.reference_c, half_width);
  }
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
    Scalar best_penalised = std::numeric_limits<Scalar>::infinity();
    for (int order = 0; order <= top; ++order) {
      const OrderFit<Scalar> fit = fit_order(x, y, w, count, order, config.criterion);
      const Scalar penalised = fit.score + penalty(config.criterion, n, order);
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
    unscale(best.a, best_order, half_width, out.coefficient[q]);
  }
  out.points = static_cast<std::uint8_t>(count);
  model = out;
  return Status::kOk;
}

template <typename Scalar>
Status ThermalFit<Scalar>::begin(std::size_t count, const ThermalFitConfig<Scalar>& config) {
  phase_ = Phase::kIdle;
  const Status valid = check_config(count, config);
  if (valid != Status::kOk) return valid;
  config_ = config;
  count_ = static_cast<std::uint8_t>(count);
  distinct_ = 0;
  point_ = 0;
  phase_ = Phase::kScan;
  return Status::kOk;
}

template <typename Scalar>
ThermalPoint<Scalar> ThermalFit<Scalar>::weighted(std::size_t i, Scalar& x, Scalar& y,
                                                  Scalar& w) const {
  // The one-shot fit's x[i], y[i] and w[i] for this parameter, by the same expressions.
  const ThermalPoint<Scalar> p = data_->point(i);
  const int q = parameter_;
  x = scaled(p.temperature_c, config_.reference_c, half_width_);
  y = p.value[q];
  w = Scalar(1) /
      (config_.weighting == ThermalWeighting::kPooled ? mean_variance_ : p.sigma[q] * p.sigma[q]);
  return p;
}

template <typename Scalar>
Status ThermalFit<Scalar>::scan() {
  const std::size_t i = point_;
  const ThermalPoint<Scalar> p = data_->point(i);
  const Status valid = check_point(p);
  if (valid != Status::kOk) return valid;
  if (i == 0) min_c_ = max_c_ = p.temperature_c;
  min_c_ = std::min(min_c_, p.temperature_c);
  max_c_ = std::max(max_c_, p.temperature_c);
  // Distinct temperatures (within 0.01 K) bound the order any criterion may pick.
  bool seen = false;
  for (std::size_t j = 0; j < i; ++j) {
    seen = seen || std::abs(p.temperature_c - data_->temperature(j)) < Scalar(0.01);
  }
  if (!seen) ++distinct_;
  if (++point_ < count_) return Status::kBusy;
  top_ = static_cast<std::uint8_t>(top_order(config_.max_order, distinct_, config_.criterion));
  half_width_ = half_width_of(min_c_, max_c_, config_.reference_c);
  parameter_ = 0;
  phase_ = Phase::kVariance;
  return Status::kBusy;
}

template <typename Scalar>
void ThermalFit<Scalar>::start_parameter() {
  mean_variance_ = 0;
  for (std::size_t i = 0; i < count_; ++i) {
    const ThermalPoint<Scalar> p = data_->point(i);
    mean_variance_ += p.sigma[parameter_] * p.sigma[parameter_] / static_cast<Scalar>(count_);
  }
  best_ok_ = false;
  best_order_ = 0;
  best_penalised_ = std::numeric_limits<Scalar>::infinity();
  fallback_ = false;
  order_ = 0;
  start_order();
}

template <typename Scalar>
void ThermalFit<Scalar>::start_order() {
  normal_ = Mat<Scalar, kTerms, kTerms>::Zero();
  rhs_ = Vec<Scalar, kTerms>::Zero();
  point_ = 0;
  phase_ = Phase::kAccumulate;
}

template <typename Scalar>
Status ThermalFit<Scalar>::finish_order(bool ok, Scalar score) {
  if (fallback_) {
    // Even order 0 failed its criterion (held-out with one point): the weighted mean.
    if (!ok) {
      phase_ = Phase::kIdle;
      return Status::kNonFiniteInput;
    }
    best_a_ = rhs_;
    best_order_ = 0;
    return put_parameter();
  }
  const Scalar penalised = score + penalty(config_.criterion, static_cast<Scalar>(count_), order_);
  // A higher order must do better, penalty included; ties keep the simpler model.
  if (ok && (!best_ok_ || penalised < best_penalised_)) {
    best_penalised_ = penalised;
    best_a_ = rhs_;
    best_order_ = order_;
    best_ok_ = true;
  }
  if (order_ < top_) {
    ++order_;
    start_order();
    return Status::kBusy;
  }
  if (!best_ok_) {
    fallback_ = true;
    order_ = 0;
    start_order();
    return Status::kBusy;
  }
  return put_parameter();
}

template <typename Scalar>
Status ThermalFit<Scalar>::put_parameter() {
  Scalar coefficient[kTerms];
  unscale(best_a_, best_order_, half_width_, coefficient);
  data_->put(parameter_, best_order_, coefficient);
  if (++parameter_ < kThermalParameters) {
    phase_ = Phase::kVariance;
    return Status::kBusy;
  }
  phase_ = Phase::kIdle;
  return Status::kOk;
}

template <typename Scalar>
Status ThermalFit<Scalar>::step(ThermalFitData<Scalar>& data) {
  data_ = &data;
  const Status status = run_step();
  data_ = nullptr;
  return status;
}

template <typename Scalar>
Status ThermalFit<Scalar>::run_step() {
  // The fallback's order-0 fit is judged by BIC, as the one-shot fit's.
  const OrderCriterion criterion = fallback_ ? OrderCriterion::kBic : config_.criterion;
  Scalar x = 0, y = 0, w = 0;
  switch (phase_) {
    case Phase::kIdle: return Status::kBadState;
    case Phase::kScan: {
      const Status status = scan();
      if (status != Status::kBusy) phase_ = Phase::kIdle;
      return status;
    }
    case Phase::kVariance: start_parameter(); return Status::kBusy;
    case Phase::kAccumulate:
      weighted(point_, x, y, w);
      accumulate(normal_, rhs_, x, y, w, order_);
      if (++point_ == count_) phase_ = Phase::kSolve;
      return Status::kBusy;
    case Phase::kSolve:
      // The solution replaces the right-hand side (cholesky_solve() returns a new vector).
      if (!solve(normal_, rhs_, order_, rhs_)) {
        return finish_order(false, std::numeric_limits<Scalar>::infinity());
      }
      chi2_ = 0;
      press_ = 0;
      point_ = 0;
      phase_ = Phase::kLeftOut;
      return Status::kBusy;
    case Phase::kLeftOut: {
      weighted(point_, x, y, w);
      left_out(normal_, rhs_, x, y, w, order_, chi2_, press_);
      if (++point_ < count_) return Status::kBusy;
      OrderFit<Scalar> fit;
      fit.a = rhs_;
      score(fit, chi2_, press_, count_, order_, criterion);
      return finish_order(fit.ok, fit.score);
    }
  }
  return Status::kBadState;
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
template class ThermalFit<float>;
template class ThermalFit<double>;
template ThermalEvaluation<float> evaluate(const ThermalModel<float>&, float);
template ThermalEvaluation<double> evaluate(const ThermalModel<double>&, double);

}  // namespace psocal
