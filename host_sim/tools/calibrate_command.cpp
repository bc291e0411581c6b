// psocal-sim calibrate: a recorded stream through StaticDetector, PoseSet, CalibrationProblem,
// Calibrator and assess, reported as text or JSON.
#include "acquisition_commands.hpp"
#include "json_models.hpp"
#include "plots.hpp"
#include "recording_analysis_command.hpp"

#include "psocal/sim/acquisition.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace psocal::sim::tool {
namespace {

constexpr double kPi = 3.14159265358979323846;

double or_default(double value, double fallback) { return std::isnan(value) ? fallback : value; }

AcquisitionSettings settings_from(const CalibrateOptions& o) {
  const bool pulse = o.kind == "pulse";
  AcquisitionSettings s;
  s.nominal.scale.setConstant(or_default(o.scale, pulse ? 5.6e5 : 4000.0));
  s.nominal.zero_g.setConstant(or_default(o.zero_g, pulse ? 0.0 : 32768.0));
  s.nominal.scale_tolerance = o.scale_tolerance;
  s.nominal.cross_axis_bound = o.cross_axis_bound;
  s.nominal.bias_bound = or_default(o.bias_bound_g, pulse ? 0.1 : 0.25);
  s.nominal.gravity = o.gravity;
  s.sample_kind = pulse ? SampleKind::kAccumulated : SampleKind::kLevel;
  s.detector.window = o.window;
  s.detector.enter_ug = o.enter_ug;
  s.detector.exit_ug = o.exit_ug;
  s.detector.min_dwell_s = o.min_dwell_s;
  s.pose_set.min_separation_deg = o.min_separation_deg;
  s.quality.max_residual_rms_ug = o.max_residual_ug;
  s.seed = static_cast<std::uint32_t>(o.seed);
  if (!std::isnan(o.fixture_sigma_deg)) s.fixture_sigma_rad = o.fixture_sigma_deg * kPi / 180.0;
  return s;
}

const char* outcome_name(PoseAdded a) {
  switch (a) {
    case PoseAdded::kAdded: return "added";
    case PoseAdded::kReplaced: return "replaced";
    case PoseAdded::kKeptExisting: return "merged";
  }
  return "unknown";
}

std::vector<std::string> reasons(const QualityReport<double>& q, const QualityConfig<double>& c) {
  std::vector<std::string> out;
  char line[160];
  if (q.failures & kTooFewPosesForQuality) {
    std::snprintf(line, sizeof line, "too_few_poses: %u poses, %u needed", q.poses, c.min_poses);
    out.push_back(line);
  }
  if (q.failures & kPoorlyConditioned) {
    std::snprintf(line, sizeof line, "poorly_conditioned: condition %.4g > %.4g", q.condition,
                  c.max_condition);
    out.push_back(line);
  }
  if (q.failures & kParameterOutOfBounds) {
    out.push_back("parameter_out_of_bounds: outside the data sheet's tolerances");
  }
  if (q.failures & kResidualTooHigh) {
    std::snprintf(line, sizeof line, "residual_too_high: %.4g ug > %.4g ug", q.residual_rms_ug,
                  c.max_residual_rms_ug);
    out.push_back(line);
  }
  return out;
}

Json pose_json(const PoseObservation<double>& p, double start_s) {
  Json j = Json::object();
  j["mean"] = to_json(p.mean);
  j["standard_error"] = to_json(p.standard_error);
  j["duration_s"] = number(p.duration_s);
  j["samples"] = p.samples;
  j["start_s"] = number(start_s);
  return j;
}

Json report_json(const Recording& recording, const AcquisitionReport& r,
                 const QualityConfig<double>& quality) {
  Json j = Json::object();
  j["status"] = to_string(r.status);
  if (r.status != Status::kOk) j["error"] = r.error;
  j["recording"] = {{"format", recording.format},
                    {"samples", recording.samples.size()},
                    {"gate_s", number(recording.gate_seconds)},
                    {"gaps", recording.gaps}};
  j["detector"] = {
      {"gaps", r.gaps}, {"short_intervals", r.short_intervals}, {"rejected", r.rejected}};
  j["intervals"] = Json::array();
  for (const DetectedInterval& i : r.intervals) {
    Json e = pose_json(i.pose, i.start_s);
    e["end_s"] = number(i.end_s);
    e["outcome"] = outcome_name(i.outcome);
    e["pose"] = i.held;
    j["intervals"].push_back(e);
  }
  j["poses"] = Json::array();
  for (std::size_t i = 0; i < r.poses.size(); ++i) {
    j["poses"].push_back(pose_json(r.poses[i], r.pose_start_s[i]));
  }
  j["schedule_covered"] = r.covered;
  if (r.status != Status::kOk) return j;
  j["params"] = to_json(r.result.forward, r.result.inverse);
  j["sigma"] = to_json(r.quality.sigma_forward, r.quality.sigma_inverse);
  // The bias relative to the nominal zero-g (f0 itself includes the zero-g offset).
  j["params"]["bias_g"] = to_json(r.result.normalised.f0);
  j["sigma"]["bias_g"] = to_json(Vec3<double>(r.quality.sigma_normalised.tail<3>()));
  j["residual_rms_ug"] = number(r.quality.residual_rms_ug);
  j["condition"] = number(r.quality.condition);
  j["verdict"] = verdict_name(r.quality.failures);
  j["reasons"] = reasons(r.quality, quality);
  j["swarm_iterations"] = r.result.swarm_iterations;
  j["polish_iterations"] = r.result.polish_iterations;
  j["closed_form"] = to_string(r.result.closed_form);
  j["used_swarm"] = r.result.used_swarm;
  j["certificate"] = to_json(r.result.certificate);
  if (r.fixture) {
    Json f = Json::object();
    f["params"] = to_json(r.fixture->forward, r.fixture->inverse);
    f["sigma"] = to_json(r.fixture->sigma_forward, r.fixture->sigma_inverse);
    f["rms_angle_deg"] = number(r.fixture->rms_angle_rad * 180.0 / kPi);
    f["schedule_poses"] = r.fixture_schedule_index;
    j["fixture"] = f;
  }
  return j;
}

void print_vector(const char* name, const Vec3<double>& v, const Vec3<double>& s,
                  std::ostream& out) {
  char line[200];
  std::snprintf(line, sizeof line, "  %-3s [% .7g +- %.2g, % .7g +- %.2g, % .7g +- %.2g]\n", name,
                v(0), s(0), v(1), s(1), v(2), s(2));
  out << line;
}

void print_matrix(const char* name, const Mat3<double>& m, const Mat3<double>& s,
                  std::ostream& out) {
  for (int i = 0; i < 3; ++i) {
    print_vector(i == 0 ? name : "", m.row(i).transpose(), s.row(i).transpose(), out);
  }
}

void print_model(const ForwardModel<double>& forward, const InverseModel<double>& inverse,
                 const ForwardModel<double>& sigma_forward,
                 const InverseModel<double>& sigma_inverse, bool pulse, std::ostream& out) {
  out << "  Ka in counts" << (pulse ? "/s" : "") << " per g, Da in counts" << (pulse ? "/s" : "")
      << "; K in g per count" << (pulse ? "/s" : "") << ", f0 in g (1-sigma after +-)\n";
  print_matrix("Ka", forward.Ka, sigma_forward.Ka, out);
  print_vector("Da", forward.Da, sigma_forward.Da, out);
  print_matrix("K", inverse.K, sigma_inverse.K, out);
  print_vector("f0", inverse.f0, sigma_inverse.f0, out);
}

void print_report(const CalibrateOptions& o, const Recording& recording, const AcquisitionReport& r,
                  const QualityConfig<double>& quality, std::ostream& out) {
  const bool pulse = o.kind == "pulse";
  char line[256];
  std::snprintf(line, sizeof line, "%s: %s, %zu samples, gate %.6g s, %zu gaps\n", o.file.c_str(),
                recording.format.c_str(), recording.samples.size(), recording.gate_seconds,
                recording.gaps);
  out << line;
  std::snprintf(line, sizeof line,
                "%zu static intervals (%u shorter than %.3g s dropped), %zu distinct poses, "
                "%u of 12 schedule poses covered\n\n",
                r.intervals.size(), r.short_intervals, o.min_dwell_s, r.poses.size(), r.covered);
  out << line;
  out << "   #   start_s     end_s  mean x, y, z (counts" << (pulse ? "/s" : "")
      << ")            std. error x, y, z        -> pose\n";
  for (std::size_t k = 0; k < r.intervals.size(); ++k) {
    const DetectedInterval& i = r.intervals[k];
    std::snprintf(line, sizeof line,
                  "%4zu %9.2f %9.2f  %11.2f %11.2f %11.2f  %7.3f %7.3f %7.3f  -> %2zu %s\n", k,
                  i.start_s, i.end_s, i.pose.mean(0), i.pose.mean(1), i.pose.mean(2),
                  i.pose.standard_error(0), i.pose.standard_error(1), i.pose.standard_error(2),
                  i.held, outcome_name(i.outcome));
    out << line;
  }
  out << "\nPoses used:\n   #   start_s  duration_s  mean x, y, z                         "
         "std. error x, y, z\n";
  for (std::size_t k = 0; k < r.poses.size(); ++k) {
    const PoseObservation<double>& p = r.poses[k];
    std::snprintf(line, sizeof line, "%4zu %9.2f %11.2f  %11.2f %11.2f %11.2f  %7.3f %7.3f %7.3f\n",
                  k, r.pose_start_s[k], p.duration_s, p.mean(0), p.mean(1), p.mean(2),
                  p.standard_error(0), p.standard_error(1), p.standard_error(2));
    out << line;
  }
  if (r.status != Status::kOk) return;
  out << "\nCalibration (canonical gauge: Ka upper triangular), swarm " << r.result.swarm_iterations
      << " + polish " << r.result.polish_iterations << " iterations:\n";
  print_model(r.result.forward, r.result.inverse, r.quality.sigma_forward, r.quality.sigma_inverse,
              pulse, out);
  out << "  bias relative to the nominal zero-g, f0 - K zero_g, in g:\n";
  print_vector("", r.result.normalised.f0, r.quality.sigma_normalised.tail<3>(), out);
  if (r.fixture) {
    std::snprintf(line, sizeof line,
                  "\nIn the fixture's frame (all twelve; RMS pose angle %.3g deg):\n",
                  r.fixture->rms_angle_rad * 180.0 / kPi);
    out << line;
    print_model(r.fixture->forward, r.fixture->inverse, r.fixture->sigma_forward,
                r.fixture->sigma_inverse, pulse, out);
  }
  std::snprintf(line, sizeof line, "\nresidual RMS %.4g ug, condition %.4g, verdict %s\n",
                r.quality.residual_rms_ug, r.quality.condition, verdict_name(r.quality.failures));
  out << line;
  for (const std::string& reason : reasons(r.quality, quality)) out << "  " << reason << "\n";
}

}  // namespace

int run_calibrate(const CalibrateOptions& options, std::ostream& out) {
  const AcquisitionSettings settings = settings_from(options);
  Recording recording;
  try {
    recording = read_recording(options.file, parse_column_map(options.columns),
                               static_cast<std::uint8_t>(options.node));
  } catch (const RecordingError& e) {
    std::cerr << "psocal-sim calibrate: " << options.file << ": " << e.what() << " ("
              << to_string(e.status()) << ")\n";
    if (options.json) {
      out << Json{{"status", to_string(e.status())}, {"error", e.what()}}.dump(2) << "\n";
    }
    return 2;
  }
  const AcquisitionReport report = acquire_and_calibrate(recording, settings);
  if (options.analyse) return run_recording_analysis(options, recording, report, settings, out);
  if (!options.plot_dir.empty()) {
    std::cerr << "plot: " << plot_acquisition(options.plot_dir, recording, report, settings)
              << "\n";
  }
  if (options.json) {
    out << report_json(recording, report, settings.quality).dump(2) << "\n";
  } else {
    print_report(options, recording, report, settings.quality, out);
  }
  if (report.status != Status::kOk) {
    std::cerr << "psocal-sim calibrate: " << report.error << " (" << report.intervals.size()
              << " static intervals, " << report.poses.size() << " distinct poses)\n";
    return 2;
  }
  return report.quality.pass() ? 0 : 3;
}

}  // namespace psocal::sim::tool
