// The chamber experiment: calibrations at the setpoints, the thermal model, the norm errors.
#include "psocal/sim/chamber.hpp"

#include "psocal/calibration_problem.hpp"
#include "psocal/gauge.hpp"
#include "psocal/sim/accelerometer.hpp"
#include "psocal/sim/methods.hpp"
#include "psocal/sim/metrics.hpp"
#include "psocal/sim/poses.hpp"
#include "psocal/sim/seeding.hpp"
#include "psocal/sim/table2.hpp"
#include "psocal/sim/thermal.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace psocal::sim {
namespace {

// One calibration of the drifted truth at `t_c`, as the nine canonical parameters.
std::array<double, kThermalParameters> calibrate_at(const ThermalSensitivity& drift, double t_c,
                                                    double noise_ug, std::uint64_t seed) {
  AccelerometerConfig sensor;
  sensor.truth = truth_at(table2_truth(), drift, t_c);
  sensor.noise = noise_ug * 1e-6 * table2_nominal().scale(0);
  sensor.gate_seconds = 1.0;
  sensor.quantise = true;
  const auto counts = observe_schedule(sensor, PoseOptions{}, seed);
  CalibrationProblem<double> problem;
  const Status set = problem.set({counts.data(), counts.size()}, table2_nominal());
  if (set != Status::kOk) throw std::runtime_error(std::string("chamber: ") + to_string(set));
  const MethodOutcome outcome =
      solve(Method::kGuided, problem, static_cast<std::uint32_t>(seed), SolveSettings{});
  if (!outcome.has_estimate) {
    throw std::runtime_error(std::string("chamber: calibration failed, ") +
                             to_string(outcome.status));
  }
  return canonical_parameters(outcome.forward);
}

ThermalPoint<double> point(double t_c, const std::array<double, kThermalParameters>& value,
                           const std::array<double, kThermalParameters>& sigma) {
  ThermalPoint<double> p;
  p.temperature_c = t_c;
  for (int q = 0; q < kThermalParameters; ++q) {
    p.value[q] = value[static_cast<std::size_t>(q)];
    p.sigma[q] = sigma[static_cast<std::size_t>(q)];
  }
  return p;
}

InverseModel<double> inverse_of(const std::array<double, kThermalParameters>& value) {
  ThermalEvaluation<double> e;
  for (int q = 0; q < kThermalParameters; ++q) e.value[q] = value[static_cast<std::size_t>(q)];
  InverseModel<double> inverse;
  if (to_inverse(e, inverse) != Status::kOk) throw std::runtime_error("chamber: singular model");
  return inverse;
}

ThermalModel<double> fit(const std::vector<ThermalPoint<double>>& points,
                         const ChamberSettings& settings) {
  ThermalFitConfig<double> config;
  config.reference_c = settings.reference_c;
  config.criterion = settings.criterion;
  ThermalModel<double> model;
  const Status status = fit_thermal_model(points.data(), points.size(), config, model);
  if (status != Status::kOk) {
    throw std::runtime_error(std::string("chamber: thermal fit, ") + to_string(status));
  }
  return model;
}

double rms(double sum_squares, int n) { return std::sqrt(sum_squares / n); }

void check(const ChamberSettings& s) {
  const bool finite = std::isfinite(s.bias_ug_per_k) && std::isfinite(s.scale_ppm_per_k) &&
                      std::isfinite(s.noise_ug) && std::isfinite(s.reference_c) &&
                      std::isfinite(s.self_cal_c) && std::isfinite(s.step_c);
  if (!finite || s.noise_ug <= 0.0 || s.runs < 2 || s.step_c <= 0.0 || s.setpoints_c.empty() ||
      s.setpoints_c.size() + 1 > kMaxThermalPoints) {
    throw std::invalid_argument(
        "chamber: finite settings, noise > 0, runs >= 2, step > 0, 1 to 31 setpoints");
  }
  for (double t : s.setpoints_c) {
    if (!std::isfinite(t)) throw std::invalid_argument("chamber: a setpoint is not finite");
  }
}

}  // namespace

InverseModel<double> model_at(const ThermalModel<double>& model, double t_c) {
  InverseModel<double> inverse;
  if (to_inverse(evaluate(model, t_c), inverse) != Status::kOk) {
    throw std::runtime_error("singular thermal model");
  }
  return inverse;
}

double norm_error_ug(const ForwardModel<double>& truth, const InverseModel<double>& applied) {
  double sum = 0.0;
  int n = 0;
  for (int x = -1; x <= 1; ++x) {
    for (int y = -1; y <= 1; ++y) {
      for (int z = -1; z <= 1; ++z) {
        if (x == 0 && y == 0 && z == 0) continue;
        const Vec3<double> up = Vec3<double>(x, y, z).normalized();
        const double e = apply(applied, predict(truth, up)).norm() - 1.0;
        sum += e * e;
        ++n;
      }
    }
  }
  return 1e6 * std::sqrt(sum / n);
}

Status to_inverse(const ThermalEvaluation<double>& evaluation, InverseModel<double>& out) {
  ForwardModel<double> forward;
  const double* v = evaluation.value;
  forward.Ka << v[0], v[1], v[2], 0.0, v[3], v[4], 0.0, 0.0, v[5];
  forward.Da << v[6], v[7], v[8];
  return psocal::to_inverse(forward, out);
}

ChamberReport run_chamber(const ChamberSettings& settings) {
  check(settings);
  ChamberReport report;
  report.settings = settings;
  const ThermalSensitivity drift =
      linear_sensitivity(settings.bias_ug_per_k, settings.scale_ppm_per_k, settings.reference_c);
  const double t_min = *std::min_element(settings.setpoints_c.begin(), settings.setpoints_c.end());
  const double t_max = *std::max_element(settings.setpoints_c.begin(), settings.setpoints_c.end());

  // The weights: each parameter's spread over calibrations at the reference, drawn apart from
  // the runs so that the fits' weights do not know the runs' noise.
  {
    std::array<double, kThermalParameters> mean{}, square{};
    for (int r = 0; r < settings.runs; ++r) {
      const auto v = calibrate_at(drift, settings.reference_c, settings.noise_ug,
                                  derive_seed(settings.seed, 1000000u + static_cast<unsigned>(r)));
      for (std::size_t q = 0; q < kThermalParameters; ++q) {
        mean[q] += v[q];
        square[q] += v[q] * v[q];
      }
    }
    const double n = settings.runs;
    for (std::size_t q = 0; q < kThermalParameters; ++q) {
      const double m = mean[q] / n;
      const double var = std::max(0.0, (square[q] - n * m * m) / (n - 1.0));
      report.sigma[q] = std::max(std::sqrt(var), 1e-9 * std::max(1.0, std::abs(m)));
    }
  }

  std::vector<double> grid;
  for (double t = t_min; t < t_max + 1e-9; t += settings.step_c) grid.push_back(t);
  if (grid.back() < t_max - 1e-9) grid.push_back(t_max);
  std::vector<double> before(grid.size(), 0.0), after(grid.size(), 0.0);
  double noise_limited = 0.0, at_model = 0.0, extended = 0.0, replaced = 0.0;
  const ForwardModel<double> truth_ref = truth_at(table2_truth(), drift, settings.reference_c);

  for (int r = 0; r < settings.runs; ++r) {
    const std::uint64_t run_seed = derive_seed(settings.seed, static_cast<unsigned>(r));
    std::vector<ThermalPoint<double>> points;
    for (std::size_t i = 0; i < settings.setpoints_c.size(); ++i) {
      const double t = settings.setpoints_c[i];
      points.push_back(point(t, calibrate_at(drift, t, settings.noise_ug, derive_seed(run_seed, i)),
                             report.sigma));
    }
    // The single record: a calibration at the reference temperature.
    const InverseModel<double> record = inverse_of(
        calibrate_at(drift, settings.reference_c, settings.noise_ug, derive_seed(run_seed, 100)));
    const ThermalModel<double> model = fit(points, settings);
    for (int q = 0; q < kThermalParameters; ++q) {
      ++report.order_counts[static_cast<std::size_t>(q)][model.order[q]];
    }
    for (std::size_t g = 0; g < grid.size(); ++g) {
      const ForwardModel<double> truth = truth_at(table2_truth(), drift, grid[g]);
      const double b = norm_error_ug(truth, record);
      const double a = norm_error_ug(truth, model_at(model, grid[g]));
      before[g] += b * b;
      after[g] += a * a;
    }
    const double n0 = norm_error_ug(truth_ref, record);
    noise_limited += n0 * n0;

    // The self-calibration: added to the model, or replacing the record.
    const auto self_cal =
        calibrate_at(drift, settings.self_cal_c, settings.noise_ug, derive_seed(run_seed, 200));
    std::vector<ThermalPoint<double>> with_self = points;
    with_self.push_back(point(settings.self_cal_c, self_cal, report.sigma));
    const double m0 = norm_error_ug(truth_ref, model_at(model, settings.reference_c));
    const double e0 =
        norm_error_ug(truth_ref, model_at(fit(with_self, settings), settings.reference_c));
    const double p0 = norm_error_ug(truth_ref, inverse_of(self_cal));
    at_model += m0 * m0;
    extended += e0 * e0;
    replaced += p0 * p0;
  }

  const int n = settings.runs;
  report.noise_limited_ug = rms(noise_limited, n);
  report.at_reference_model_ug = rms(at_model, n);
  report.at_reference_extended_ug = rms(extended, n);
  report.at_reference_replaced_ug = rms(replaced, n);
  for (std::size_t g = 0; g < grid.size(); ++g) {
    ChamberCurvePoint p{grid[g], rms(before[g], n), rms(after[g], n)};
    if (p.after_ug > report.worst_after_ug) {
      report.worst_after_ug = p.after_ug;
      report.worst_after_c = p.temperature_c;
    }
    report.worst_before_ug = std::max(report.worst_before_ug, p.before_ug);
    report.curve.push_back(p);
  }
  return report;
}

}  // namespace psocal::sim
