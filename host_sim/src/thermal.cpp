#include "psocal/sim/thermal.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace psocal::sim {
namespace {

Vec3<double> polynomial(const std::array<Vec3<double>, 3>& coefficients, double dt) {
  Vec3<double> sum = Vec3<double>::Zero();
  double power = dt;
  for (const Vec3<double>& c : coefficients) {
    sum += c * power;
    power *= dt;
  }
  return sum;
}

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(what);
}

}  // namespace

ThermalSensitivity linear_sensitivity(double bias_ug_per_k, double scale_ppm_per_k,
                                      double reference_c) {
  ThermalSensitivity s;
  s.reference_c = reference_c;
  s.bias_ug[0] = Vec3<double>(1, -1, 1) * bias_ug_per_k;
  s.scale_ppm[0] = Vec3<double>(1, 1, -1) * scale_ppm_per_k;
  return s;
}

Vec3<double> bias_drift_ug(const ThermalSensitivity& s, double t_c) {
  return polynomial(s.bias_ug, t_c - s.reference_c);
}

Vec3<double> scale_drift_ppm(const ThermalSensitivity& s, double t_c) {
  return polynomial(s.scale_ppm, t_c - s.reference_c);
}

ForwardModel<double> truth_at(const ForwardModel<double>& truth, const ThermalSensitivity& s,
                              double t_c) {
  const Vec3<double> scale = scale_drift_ppm(s, t_c) * 1e-6;
  const Vec3<double> bias = bias_drift_ug(s, t_c) * 1e-6;
  ForwardModel<double> out = truth;
  for (int i = 0; i < 3; ++i) {
    out.Ka.row(i) *= 1.0 + scale(i);
    out.Da(i) += truth.Ka(i, i) * bias(i);
  }
  return out;
}

TemperatureProfile::TemperatureProfile(double start_c, std::vector<ProfileSegment> segments,
                                       WarmUp warm_up)
    : start_c_(start_c), segments_(std::move(segments)), warm_up_(warm_up) {
  require(std::isfinite(start_c), "profile: start temperature must be finite");
  for (const ProfileSegment& s : segments_) {
    require(std::isfinite(s.duration_s) && s.duration_s >= 0 && std::isfinite(s.end_c),
            "profile: segment durations must be >= 0 and temperatures finite");
  }
  require(std::isfinite(warm_up.rise_c) && warm_up.time_constant_s > 0 &&
              std::isfinite(warm_up.power_on_s),
          "profile: warm-up rise and power-on must be finite and its time constant > 0");
}

double TemperatureProfile::ambient_c(double t_s) const {
  double from_c = start_c_;
  double begin_s = 0;
  for (const ProfileSegment& s : segments_) {
    if (t_s < begin_s + s.duration_s) {
      return from_c + (s.end_c - from_c) * (t_s - begin_s) / s.duration_s;
    }
    from_c = s.end_c;
    begin_s += s.duration_s;
  }
  return from_c;
}

double TemperatureProfile::sensor_c(double t_s) const {
  const double on_s = t_s - warm_up_.power_on_s;
  const double heating =
      on_s <= 0 ? 0.0 : warm_up_.rise_c * (1.0 - std::exp(-on_s / warm_up_.time_constant_s));
  return ambient_c(t_s) + heating;
}

double TemperatureProfile::duration_s() const {
  double total = 0;
  for (const ProfileSegment& s : segments_) total += s.duration_s;
  return total;
}

TemperatureProfile chamber_profile(const std::vector<double>& setpoints_c, double ramp_c_per_min,
                                   double soak_s, WarmUp warm_up) {
  require(!setpoints_c.empty(), "chamber: at least one setpoint");
  require(ramp_c_per_min > 0, "chamber: ramp rate must be > 0");
  std::vector<ProfileSegment> segments;
  double at_c = setpoints_c.front();
  for (double setpoint : setpoints_c) {
    if (setpoint != at_c) {
      segments.push_back({std::abs(setpoint - at_c) / ramp_c_per_min * 60.0, setpoint});
    }
    segments.push_back({soak_s, setpoint});
    at_c = setpoint;
  }
  return TemperatureProfile(setpoints_c.front(), std::move(segments), warm_up);
}

}  // namespace psocal::sim
