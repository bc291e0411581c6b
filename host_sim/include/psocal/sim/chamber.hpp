// A factory chamber run measured in the simulator: a sensor whose bias and scale drift with
// temperature is calibrated at several chamber temperatures, the thermal model is fitted to
// those calibrations, and the calibration applied at each temperature is scored by its norm
// error, against one record at the reference temperature applied everywhere.
#pragma once

#include "psocal/model.hpp"
#include "psocal/thermal_model.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace psocal::sim {

struct ChamberSettings {
  std::vector<double> setpoints_c = {-20, -10, 0, 10, 20, 25, 30, 40, 50, 60};
  double bias_ug_per_k = 50.0;    ///< Linear bias drift of every axis (linear_sensitivity).
  double scale_ppm_per_k = 30.0;  ///< Linear scale-factor drift of every axis.
  double noise_ug = 50.0;         ///< White noise of each pose reading (one 1 s gate), micro-g.
  int runs = 20;                  ///< Chamber runs, each with its own noise (>= 2).
  double reference_c = 25.0;      ///< Tref of the drift, of the model and of the single record.
  double self_cal_c = 0.0;        ///< Temperature of the self-calibration added afterwards.
  double step_c = 2.5;            ///< Spacing of the error curve over the model's range.
  OrderCriterion criterion = OrderCriterion::kHeldOut;
  std::uint64_t seed = 1;
};

/// RMS over the runs of the applied calibration's norm error at one temperature.
struct ChamberCurvePoint {
  double temperature_c = 0.0;
  double before_ug = 0.0;  ///< The reference-temperature record applied at this temperature.
  double after_ug = 0.0;   ///< The thermal model evaluated at this temperature.
};

struct ChamberReport {
  ChamberSettings settings{};
  /// The reference record's norm error at the reference temperature: what one calibration's
  /// noise leaves (RMS over runs).
  double noise_limited_ug = 0.0;
  std::vector<ChamberCurvePoint> curve;  ///< From the lowest to the highest setpoint.
  double worst_after_ug = 0.0;           ///< Largest `after_ug` on the curve,
  double worst_after_c = 0.0;            ///< and where.
  double worst_before_ug = 0.0;          ///< Largest `before_ug` on the curve.
  /// order_counts[p][k]: runs in which parameter p (record order) got order k.
  std::array<std::array<int, kMaxThermalOrder + 1>, kThermalParameters> order_counts{};
  /// The self-calibration at self_cal_c, judged at the reference temperature (RMS over runs):
  double at_reference_model_ug = 0.0;     ///< The chamber model before it;
  double at_reference_extended_ug = 0.0;  ///< the model refitted with it added;
  double at_reference_replaced_ug = 0.0;  ///< it alone, replacing the record.
  /// The weights of the fits: each canonical parameter's spread over `runs` calibrations at
  /// the reference temperature (record order, counts per second per g and counts per second).
  std::array<double, kThermalParameters> sigma{};
};

/// RMS over 26 directions (the faces, edges and corners of a cube) of |f| - 1 g, in micro-g,
/// when `applied` calibrates the noise-free readings of `truth` at rest.
double norm_error_ug(const ForwardModel<double>& truth, const InverseModel<double>& applied);

/// `model` evaluated at `t_c` as a calibration. Throws std::runtime_error if singular.
InverseModel<double> model_at(const ThermalModel<double>& model, double t_c);

/// The nine canonical parameters of `evaluation` as a calibration. kSingularModel if singular.
Status to_inverse(const ThermalEvaluation<double>& evaluation, InverseModel<double>& out);

/// Runs the chamber experiment on the Table 2 sensor (12-position schedule, whole pulses,
/// calibrated by the default pipeline). Throws std::invalid_argument for bad settings and
/// std::runtime_error when a calibration or fit fails.
ChamberReport run_chamber(const ChamberSettings& settings);

}  // namespace psocal::sim
