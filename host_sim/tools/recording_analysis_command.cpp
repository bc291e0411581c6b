// psocal-sim calibrate --analyse: the model terms and the noise a recording supports.
#include "recording_analysis_command.hpp"

#include "json_models.hpp"
#include "plots.hpp"

#include "psocal/sim/plot.hpp"
#include "psocal/sim/recording_analysis.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace psocal::sim::tool {
namespace {

void print_text(const RecordingAnalysis& a, std::ostream& out) {
  char line[512];
  const std::size_t n = a.intervals.size();
  double block_length = 0.0, ratio = 0.0;
  for (const IntervalMean& m : a.intervals) {
    block_length += static_cast<double>(m.block_length);
    ratio += m.block_se.norm() / m.white_se.norm();
  }
  std::snprintf(line, sizeof line,
                "%zu interval means. Norm residual expected from the intervals' standard errors: "
                "white %.1f ug, block-averaged %.1f ug (block SE / white SE %.2f on average, "
                "blocks of %.0f samples on average)\n\n",
                n, a.white_expected_ug, a.block_expected_ug, ratio / static_cast<double>(n),
                block_length / static_cast<double>(n));
  out << line;
  std::snprintf(line, sizeof line,
                "Repeats: %zu intervals of %zu poses taken more than once scatter %.1f ug about "
                "their pose's mean under the linear model (no model term separates them): "
                "noise between intervals %.1f ug; total expected %.1f ug\n\n",
                a.repeated_intervals, a.repeated_poses, a.repeat_scatter_ug, a.between_ug,
                a.total_expected_ug);
  out << line;
  std::snprintf(line, sizeof line, "%-16s %3s %9s %10s %11s %11s %11s %10s %7s\n", "model", "p",
                "RMS (ug)", "held-out", "chi2/dof w", "chi2/dof b", "chi2/dof t", "BIC (t)",
                "swarm");
  out << line;
  for (std::size_t i = 0; i < a.models.size(); ++i) {
    const ModelFit& f = a.models[i];
    const double dof = static_cast<double>(n) - f.parameters;
    const char* swarm = f.terms == kLinear                       ? "-"
                        : f.swarm_cost < f.lm_cost * (1 - 1e-6)  ? "lower"
                        : f.swarm_cost <= f.lm_cost * (1 + 1e-6) ? "same"
                                                                 : "higher";
    std::snprintf(line, sizeof line, "%-16s %3d %9.1f %10.1f %11.2f %11.2f %11.2f %10.1f %7s%s%s\n",
                  terms_name(f.terms).c_str(), f.parameters, f.rms_ug, f.held_out_rms_ug,
                  f.chi2_white / dof, f.chi2_block / dof, f.chi2_total / dof, f.bic_total, swarm,
                  i == a.chosen_bic ? "  <- BIC" : "",
                  i == a.chosen_held_out ? "  <- held-out" : "");
    out << line;
  }
  out << "\n1-sigma of f0 (ug): white / block / honest (total, scaled by sqrt(chi2/dof) when "
         "above 1); and of K's diagonal (ppm), honest\n";
  for (const ModelFit& f : a.models) {
    std::snprintf(line, sizeof line,
                  "%-16s f0 %5.1f %5.1f %5.1f / %5.1f %5.1f %5.1f / %5.1f %5.1f %5.1f   K %5.0f "
                  "%5.0f %5.0f\n",
                  terms_name(f.terms).c_str(), f.f0_sigma_white_ug(0), f.f0_sigma_white_ug(1),
                  f.f0_sigma_white_ug(2), f.f0_sigma_block_ug(0), f.f0_sigma_block_ug(1),
                  f.f0_sigma_block_ug(2), f.f0_sigma_honest_ug(0), f.f0_sigma_honest_ug(1),
                  f.f0_sigma_honest_ug(2), f.k_sigma_honest_ppm(0), f.k_sigma_honest_ppm(1),
                  f.k_sigma_honest_ppm(2));
    out << line;
  }
  const ModelFit& k2 = a.models[1];
  std::snprintf(line, sizeof line,
                "\nK2 fitted (per g): %.3g %.3g %.3g. Chosen: %s by BIC (total sigma), %s by "
                "held-out intervals.\n",
                k2.theta[9], k2.theta[10], k2.theta[11],
                terms_name(a.models[a.chosen_bic].terms).c_str(),
                terms_name(a.models[a.chosen_held_out].terms).c_str());
  out << line;
}

Json analysis_json(const RecordingAnalysis& a) {
  Json j = Json::object();
  j["intervals"] = a.intervals.size();
  j["white_expected_ug"] = number(a.white_expected_ug);
  j["block_expected_ug"] = number(a.block_expected_ug);
  j["repeat_scatter_ug"] = number(a.repeat_scatter_ug);
  j["repeated_intervals"] = a.repeated_intervals;
  j["repeated_poses"] = a.repeated_poses;
  j["between_ug"] = number(a.between_ug);
  j["total_expected_ug"] = number(a.total_expected_ug);
  Json models = Json::array();
  for (const ModelFit& f : a.models) {
    Json m = Json::object();
    m["model"] = terms_name(f.terms);
    m["parameters"] = f.parameters;
    m["rms_ug"] = number(f.rms_ug);
    m["held_out_rms_ug"] = number(f.held_out_rms_ug);
    m["chi2_white"] = number(f.chi2_white);
    m["chi2_block"] = number(f.chi2_block);
    m["chi2_total"] = number(f.chi2_total);
    m["bic_total"] = number(f.bic_total);
    m["lm_cost"] = number(f.lm_cost);
    m["swarm_cost"] = number(f.swarm_cost);
    m["theta"] = f.theta;
    m["f0_sigma_white_ug"] = to_json(f.f0_sigma_white_ug);
    m["f0_sigma_block_ug"] = to_json(f.f0_sigma_block_ug);
    m["f0_sigma_honest_ug"] = to_json(f.f0_sigma_honest_ug);
    m["k_sigma_honest_ppm"] = to_json(f.k_sigma_honest_ppm);
    models.push_back(m);
  }
  j["models"] = models;
  j["chosen_bic"] = terms_name(a.models[a.chosen_bic].terms);
  j["chosen_held_out"] = terms_name(a.models[a.chosen_held_out].terms);
  return j;
}

}  // namespace

int run_recording_analysis(const CalibrateOptions& options, const Recording& recording,
                           const AcquisitionReport& report, const AcquisitionSettings& settings,
                           std::ostream& out) {
  RecordingAnalysis analysis;
  try {
    analysis = analyse_recording(recording, report, settings, settings.seed);
  } catch (const std::invalid_argument& e) {
    std::cerr << "psocal-sim calibrate --analyse: " << options.file << ": " << e.what() << "\n";
    return 2;
  }
  if (options.json) {
    out << analysis_json(analysis).dump(2) << "\n";
  } else {
    out << options.file << ": ";
    print_text(analysis, out);
  }
  if (!options.plot_dir.empty()) {
    std::cerr << "plot: " << plot_recording_analysis(options.plot_dir, analysis) << "\n";
  }
  return 0;
}

}  // namespace psocal::sim::tool
