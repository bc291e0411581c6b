// A thermal model: each canonical calibration parameter (Ka 11 12 13 22 23 33, Da x y z) as a
// polynomial in (T - Tref) of order 0..3, fitted to calibrations made at several
// temperatures, with the order of each parameter chosen by the data, and the range of
// temperatures it was fitted over. Applied at a temperature, it clips to that range and
// says when it did. Fixed size, no heap.
#pragma once

#include "psocal/status.hpp"
#include "psocal/types.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal {

constexpr int kThermalParameters = 9;  ///< Ka 11 12 13 22 23 33, Da x y z (record order).
constexpr int kMaxThermalOrder = 3;
constexpr std::size_t kMaxThermalPoints = 32;  ///< Calibrations one fit takes at most.

/// One calibration made at one temperature.
template <typename Scalar>
struct ThermalPoint {
  Scalar temperature_c = 0;               ///< Mid-point of the record's range.
  Scalar value[kThermalParameters] = {};  ///< The canonical parameters.
  Scalar sigma[kThermalParameters] = {};  ///< Their 1-sigma, > 0 (the weights: see
                                          ///< ThermalWeighting).
};

/// How each parameter's order is chosen.
enum class OrderCriterion : std::uint8_t {
  kHeldOut = 0,  ///< Leave-one-out: the order whose fits predict each left-out calibration best
                 ///< (weighted PRESS plus 2 per term beyond the first and AICc's small-sample
                 ///< term 2p(p+1)/(n-p-1) for p terms); needs order + 3 calibrations at
                 ///< distinct temperatures.
  kBic = 1,      ///< Bayesian information criterion: chi^2 + (order + 1) ln n.
};

/// How the points' sigmas weigh them.
enum class ThermalWeighting : std::uint8_t {
  /// Each parameter's points weighed alike, by the mean of their variances: a calibration's
  /// sigmas scale with its own residual, estimated from few degrees of freedom (12 poses, 9
  /// parameters: 3), so one calibration's sigma may be several times too small or too large.
  /// Their mean over the points estimates the scatter between calibrations far better than
  /// any one, and no calibration outweighs the others by the luck of its residual.
  kPooled = 0,
  kPerPoint = 1,  ///< Each point by its own 1/sigma^2 (sigmas known, not estimated).
};

template <typename Scalar>
struct ThermalFitConfig {
  Scalar reference_c = Scalar(25);   ///< Tref of the polynomials.
  int max_order = kMaxThermalOrder;  ///< 0..3.
  OrderCriterion criterion = OrderCriterion::kHeldOut;
  ThermalWeighting weighting = ThermalWeighting::kPooled;
};

template <typename Scalar>
struct ThermalModel {
  Scalar reference_c = Scalar(25);
  Scalar min_c = Scalar(0);  ///< Lowest calibration temperature fitted.
  Scalar max_c = Scalar(0);  ///< Highest.
  std::uint8_t order[kThermalParameters] = {};
  /// coefficient[p][k] multiplies (T - reference_c)^k; zero above order[p].
  Scalar coefficient[kThermalParameters][kMaxThermalOrder + 1] = {};
  std::uint8_t points = 0;  ///< Calibrations fitted.
};

/// The model applied at one temperature.
template <typename Scalar>
struct ThermalEvaluation {
  Scalar value[kThermalParameters] = {};
  Scalar applied_c = 0;  ///< The temperature used: `t_c` clipped to [min_c, max_c].
  bool outside = false;  ///< `t_c` lay outside the range (or was NaN: then applied at Tref
                         ///< clipped into the range).
};

/// Fits `model` to `count` points. kTooFewPoses for none; kCapacityExceeded above
/// kMaxThermalPoints; kNonFiniteInput for a NaN or infinite temperature, value or sigma;
/// kInvalidArgument for a sigma <= 0, a max_order outside 0..3 or a non-finite reference.
/// The order of each parameter is at most max_order and at most what the distinct
/// temperatures support (one calibration temperature: order 0). `model` is untouched on error.
template <typename Scalar>
Status fit_thermal_model(const ThermalPoint<Scalar>* points, std::size_t count,
                         const ThermalFitConfig<Scalar>& config, ThermalModel<Scalar>& model);

/// What a stepped fit (ThermalFit) reads and writes: its points, read again at every step
/// (they must not change while it runs), and each parameter's result as it is chosen.
template <typename Scalar>
class ThermalFitData {
 public:
  /// Point `i` (i < the count given to begin()).
  virtual ThermalPoint<Scalar> point(std::size_t i) const = 0;
  /// Point `i`'s temperature alone (what the scan for distinct temperatures reads).
  virtual Scalar temperature(std::size_t i) const = 0;
  /// Parameter `parameter`'s chosen order and its coefficients of (T - Tref)^k, zero above
  /// the order: ThermalModel::order and ::coefficient of the one-shot fit.
  virtual void put(int parameter, int order, const Scalar (&coefficient)[kMaxThermalOrder + 1]) = 0;

 protected:
  ~ThermalFitData() = default;
};

/// fit_thermal_model() in bounded steps, for a poll loop: each step() reads at most every
/// point once (most steps one point: one point's share of one order's normal equations or of
/// its leave-one-out score), so the work of one step does not grow with the orders tried or
/// the parameters fitted. Its results are bit-identical to fit_thermal_model()'s on the same
/// points: the two run the same arithmetic in the same order. It holds no point: each step
/// is given the data (the same points every time) and reads them again.
template <typename Scalar>
class ThermalFit {
 public:
  /// Starts fitting `count` points. The argument statuses of fit_thermal_model()
  /// (kTooFewPoses, kCapacityExceeded, kInvalidArgument), at once; the points' statuses come
  /// from step().
  Status begin(std::size_t count, const ThermalFitConfig<Scalar>& config);
  /// One slice of the fit of `data`'s points: kBusy while it runs; kOk when every parameter has
  /// been put() (the range and count then read from min_c(), max_c(), count());
  /// fit_thermal_model()'s status on a refused point or a failed fit (what was put() is then no
  /// model); kBadState when no fit runs.
  Status step(ThermalFitData<Scalar>& data);
  /// Stops the fit; nothing more is read or put.
  void abort() { phase_ = Phase::kIdle; }
  bool running() const { return phase_ != Phase::kIdle; }

  /// The model's fields besides the orders and coefficients, valid once step() gave kOk.
  Scalar reference_c() const { return config_.reference_c; }
  Scalar min_c() const { return min_c_; }
  Scalar max_c() const { return max_c_; }
  std::size_t count() const { return count_; }

 private:
  enum class Phase : std::uint8_t { kIdle, kScan, kVariance, kAccumulate, kSolve, kLeftOut };
  static constexpr int kTerms = kMaxThermalOrder + 1;

  Status run_step();
  Status scan();
  void start_parameter();
  void start_order();
  Status finish_order(bool ok, Scalar score);
  Status put_parameter();
  ThermalPoint<Scalar> weighted(std::size_t i, Scalar& x, Scalar& y, Scalar& w) const;

  ThermalFitData<Scalar>* data_ = nullptr;  ///< The data of the step that runs (else null).
  ThermalFitConfig<Scalar> config_{};
  Mat<Scalar, kTerms, kTerms> normal_ = Mat<Scalar, kTerms, kTerms>::Zero();  ///< Then its factor.
  /// The normal equations' right-hand side, then the order's solution (one vector: RAM).
  Vec<Scalar, kTerms> rhs_ = Vec<Scalar, kTerms>::Zero();
  Vec<Scalar, kTerms> best_a_ = Vec<Scalar, kTerms>::Zero();  ///< The parameter's best so far.
  Scalar min_c_ = 0;
  Scalar max_c_ = 0;
  Scalar half_width_ = 1;
  Scalar mean_variance_ = 0;
  Scalar chi2_ = 0;
  Scalar press_ = 0;
  Scalar best_penalised_ = 0;
  // Counts of points: at most kMaxThermalPoints.
  std::uint8_t count_ = 0;
  std::uint8_t distinct_ = 0;
  std::uint8_t point_ = 0;  ///< The point the phase reads next.
  Phase phase_ = Phase::kIdle;
  std::uint8_t parameter_ = 0;
  std::uint8_t order_ = 0;
  std::uint8_t top_ = 0;
  std::uint8_t best_order_ = 0;
  bool best_ok_ = false;
  bool fallback_ = false;  ///< Fitting the weighted mean after every order failed.
};

/// `model` at `t_c`, clipped to its range.
template <typename Scalar>
ThermalEvaluation<Scalar> evaluate(const ThermalModel<Scalar>& model, Scalar t_c);

}  // namespace psocal
