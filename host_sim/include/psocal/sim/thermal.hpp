// Temperature in the simulator: how the true sensor drifts with temperature (bias and scale
// per axis as polynomials of T - Tref), and what temperature the sensor is at (an ambient
// profile such as a factory chamber run, plus the warm-up after power-on).
#pragma once

#include "psocal/model.hpp"

#include <array>
#include <vector>

namespace psocal::sim {

/// Drift of the true sensor with temperature, per axis. Coefficient k multiplies
/// (T - reference_c)^(k+1); at the reference the truth is as given.
struct ThermalSensitivity {
  double reference_c = 25.0;
  /// Bias drift along each sensor axis, micro-g per K^(k+1).
  std::array<Vec3<double>, 3> bias_ug{Vec3<double>::Zero(), Vec3<double>::Zero(),
                                      Vec3<double>::Zero()};
  /// Scale-factor drift of each axis, ppm per K^(k+1).
  std::array<Vec3<double>, 3> scale_ppm{Vec3<double>::Zero(), Vec3<double>::Zero(),
                                        Vec3<double>::Zero()};
};

/// The sensitivity the drift requirement is written for: linear `bias_ug_per_k` and
/// `scale_ppm_per_k` on every axis (the signs alternate by axis so no common mode hides it).
ThermalSensitivity linear_sensitivity(double bias_ug_per_k, double scale_ppm_per_k,
                                      double reference_c = 25.0);

/// Per-axis bias offset (micro-g) and relative scale change (ppm) at `t_c`.
Vec3<double> bias_drift_ug(const ThermalSensitivity& s, double t_c);
Vec3<double> scale_drift_ppm(const ThermalSensitivity& s, double t_c);

/// The true sensor at `t_c`: row i of Ka scaled by 1 + scale_i(T), and Da moved by a bias of
/// bias_i(T) g along axis i (Ka_ii bias_i counts), so N = Ka(T) f + Da(T).
ForwardModel<double> truth_at(const ForwardModel<double>& truth, const ThermalSensitivity& s,
                              double t_c);

/// One piece of an ambient profile: a linear ramp to `end_c` over `duration_s` (a hold when
/// end_c equals where the previous piece ended).
struct ProfileSegment {
  double duration_s = 0;
  double end_c = 25.0;
};

/// The sensor's self-heating after power-on: rise_c * (1 - exp(-(t - power_on_s) /
/// time_constant_s)) above ambient from power_on_s on, none before.
struct WarmUp {
  double rise_c = 0;
  double time_constant_s = 600;
  double power_on_s = 0;  ///< When the heating starts, seconds on the profile's clock.
};

/// Temperature against time since power-on: a piecewise-linear ambient plus the warm-up.
class TemperatureProfile {
 public:
  /// Throws std::invalid_argument for a negative or non-finite duration or temperature, or a
  /// non-positive warm-up time constant.
  TemperatureProfile(double start_c, std::vector<ProfileSegment> segments, WarmUp warm_up = {});

  /// Ambient at `t_s` seconds after power-on; the last temperature holds after the end.
  double ambient_c(double t_s) const;
  /// The sensor's temperature: ambient plus the warm-up.
  double sensor_c(double t_s) const;
  /// Seconds until the last segment ends.
  double duration_s() const;

 private:
  double start_c_;
  std::vector<ProfileSegment> segments_;
  WarmUp warm_up_;
};

/// A factory chamber run: from `setpoints_c[0]`, ramp at `ramp_c_per_min` to each setpoint
/// in turn and soak there `soak_s` (the first one too). Throws std::invalid_argument for no
/// setpoints or a non-positive ramp rate.
TemperatureProfile chamber_profile(const std::vector<double>& setpoints_c, double ramp_c_per_min,
                                   double soak_s, WarmUp warm_up = {});

}  // namespace psocal::sim
