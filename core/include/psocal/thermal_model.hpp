// A thermal model: each canonical calibration parameter (Ka 11 12 13 22 23 33, Da x y z) as a
// polynomial in (T - Tref) of order 0..3, fitted to calibrations made at several
// temperatures, with the order of each parameter chosen by the data, and the range of
// temperatures it was fitted over. Applied at a temperature, it clips to that range and
// says when it did. Fixed size, no heap.
#pragma once

#include "psocal/status.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal {

constexpr int kThermalParameters = 9;  ///< Ka 11 12 13 22 23 33, Da x y z (record order).
constexpr int kMaxThermalOrder = 3;
constexpr std::size_t kMaxThermalPoints = 32;  ///< Calibrations one fit takes at most.

/// One calibration made at one temperature.
template <typename Scalar>
struct ThermalPoint {
  Scalar temperature_c = 0;                  ///< Mid-point of the record's range.
  Scalar value[kThermalParameters] = {};     ///< The canonical parameters.
  Scalar sigma[kThermalParameters] = {};     ///< Their 1-sigma, > 0 (the weights: see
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
  Scalar reference_c = Scalar(25);  ///< Tref of the polynomials.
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
  Scalar applied_c = 0;   ///< The temperature used: `t_c` clipped to [min_c, max_c].
  bool outside = false;   ///< `t_c` lay outside the range (or was NaN: then applied at Tref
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

/// `model` at `t_c`, clipped to its range.
template <typename Scalar>
ThermalEvaluation<Scalar> evaluate(const ThermalModel<Scalar>& model, Scalar t_c);

}  // namespace psocal
