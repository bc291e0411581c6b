// psocal-sim chamber: a drifting sensor calibrated in a chamber run, the thermal model fitted,
// and the applied calibration's norm error across the model's range, before and after.
#include "commands.hpp"
#include "json_models.hpp"

#include "firmware/chamber_unit.hpp"
#include "psocal/sim/chamber.hpp"
#include "psocal/sim/metrics.hpp"
#include "psocal/sim/plot.hpp"

#include <cstdio>
#include <sstream>
#include <string>

namespace psocal::sim::tool {
namespace {

const char* criterion_name(OrderCriterion c) {
  return c == OrderCriterion::kBic ? "bic" : "held_out";
}

// Orders as "1:20" (order 1 in 20 runs), the most frequent first.
std::string orders_text(const std::array<int, kMaxThermalOrder + 1>& counts) {
  std::string out;
  for (int k = 0; k <= kMaxThermalOrder; ++k) {
    if (counts[static_cast<std::size_t>(k)] == 0) continue;
    if (!out.empty()) out += ' ';
    out += std::to_string(k) + ":" + std::to_string(counts[static_cast<std::size_t>(k)]);
  }
  return out;
}

void print_text(const ChamberReport& r, std::ostream& out) {
  const ChamberSettings& s = r.settings;
  char line[512];
  out << "Chamber run: Table 2 sensor drifting " << s.bias_ug_per_k << " ug/K in bias and "
      << s.scale_ppm_per_k << " ppm/K in scale (Tref " << s.reference_c << " C), noise "
      << s.noise_ug << " ug per pose, " << s.runs << " runs, setpoints";
  for (double t : s.setpoints_c) out << ' ' << t;
  out << " C; order by " << criterion_name(s.criterion) << "\n\n";
  out << "Norm error (RMS over 26 directions, RMS over runs), micro-g\n";
  std::snprintf(line, sizeof line, "%8s %14s %14s\n", "T (C)", "before", "after");
  out << line;
  for (const ChamberCurvePoint& p : r.curve) {
    std::snprintf(line, sizeof line, "%8.1f %14.1f %14.1f\n", p.temperature_c, p.before_ug,
                  p.after_ug);
    out << line;
  }
  std::snprintf(line, sizeof line,
                "\nnoise-limited (one record at %.1f C, applied there): %.1f ug\n"
                "model, worst over the range: %.1f ug at %.1f C = %.2f x noise-limited "
                "(target <= 2): %s\n"
                "single record, worst over the range: %.1f ug = %.1f x noise-limited\n",
                s.reference_c, r.noise_limited_ug, r.worst_after_ug, r.worst_after_c,
                r.worst_after_ug / r.noise_limited_ug,
                r.worst_after_ug <= 2.0 * r.noise_limited_ug ? "met" : "missed",
                r.worst_before_ug, r.worst_before_ug / r.noise_limited_ug);
  out << line;
  out << "\nOrders chosen (order:runs)\n";
  for (std::size_t q = 0; q < kThermalParameters; ++q) {
    std::snprintf(line, sizeof line, "  %-4s %-16s sigma %.3g\n", kCanonicalNames[q],
                  orders_text(r.order_counts[q]).c_str(), r.sigma[q]);
    out << line;
  }
  std::snprintf(line, sizeof line,
                "\nSelf-calibration at %.1f C, judged at %.1f C:\n"
                "  the model before it          %8.1f ug\n"
                "  the model extended with it   %8.1f ug\n"
                "  it alone, replacing a record %8.1f ug\n",
                s.self_cal_c, s.reference_c, r.at_reference_model_ug,
                r.at_reference_extended_ug, r.at_reference_replaced_ug);
  out << line;
}

Json to_json(const ChamberReport& r) {
  const ChamberSettings& s = r.settings;
  Json j = Json::object();
  j["settings"] = {{"bias_ug_per_k", s.bias_ug_per_k}, {"scale_ppm_per_k", s.scale_ppm_per_k},
                   {"noise_ug", s.noise_ug},           {"runs", s.runs},
                   {"reference_c", s.reference_c},     {"self_cal_c", s.self_cal_c},
                   {"setpoints_c", s.setpoints_c},     {"criterion", criterion_name(s.criterion)},
                   {"seed", s.seed}};
  j["noise_limited_ug"] = number(r.noise_limited_ug);
  j["worst_after_ug"] = number(r.worst_after_ug);
  j["worst_after_c"] = number(r.worst_after_c);
  j["worst_before_ug"] = number(r.worst_before_ug);
  Json curve = Json::array();
  for (const ChamberCurvePoint& p : r.curve) {
    curve.push_back({{"t_c", p.temperature_c},
                     {"before_ug", number(p.before_ug)},
                     {"after_ug", number(p.after_ug)}});
  }
  j["curve"] = curve;
  Json orders = Json::object();
  for (std::size_t q = 0; q < kThermalParameters; ++q) orders[kCanonicalNames[q]] = r.order_counts[q];
  j["order_counts"] = orders;
  j["self_calibration"] = {{"model_ug", number(r.at_reference_model_ug)},
                           {"extended_ug", number(r.at_reference_extended_ug)},
                           {"replaced_ug", number(r.at_reference_replaced_ug)}};
  return j;
}

std::string plot(const std::string& directory, const ChamberReport& r) {
  std::ostringstream data;
  for (const ChamberCurvePoint& p : r.curve) {
    data << p.temperature_c << ' ' << p.before_ug << ' ' << p.after_ug << '\n';
  }
  std::ostringstream script;
  script << "set grid\nset logscale y\nset xlabel 'temperature (C)'\n"
            "set ylabel 'norm error, RMS over directions and runs (micro-g)'\n"
            "set title 'Applied calibration against temperature: "
         << r.settings.bias_ug_per_k << " ug/K, " << r.settings.scale_ppm_per_k
         << " ppm/K, " << r.settings.runs << " chamber runs'\n"
            "set key top center font ',9'\n"
            "plot 'chamber_error.dat' u 1:2 w lp pt 7 ps 0.6 lw 2 lc rgb '#d62728' "
            "t 'before: one record at " << r.settings.reference_c << " C', "
            "'' u 1:3 w lp pt 5 ps 0.6 lw 2 lc rgb '#1f77b4' t 'after: the thermal model', "
         << r.noise_limited_ug << " w l dt 2 lc rgb 'black' t 'noise-limited (one record at Tref)', "
         << 2.0 * r.noise_limited_ug << " w l dt 3 lc rgb 'gray40' t 'twice noise-limited'\n";
  Figure figure;
  figure.name = "chamber_error";
  figure.data = data.str();
  figure.script = script.str();
  return render(directory, figure);
}

// The unit's run: what its model holds after each calibration and the norm error of what it
// applies at each evaluation temperature.
int print_unit(const ChamberOptions& options, std::ostream& out) {
  using firmware_run::UnitChamberReport;
  using firmware_run::UnitChamberStage;
  firmware_run::UnitChamberSettings settings;
  settings.calibrations_c = options.unit_at;
  settings.bias_ug_per_k = options.bias_ug_per_k;
  settings.scale_ppm_per_k = options.scale_ppm_per_k;
  FirmwareOptions firmware;
  firmware.seed = options.seed;
  const UnitChamberReport r = firmware_run::run_unit_chamber(firmware, settings);
  if (options.json) {
    Json j = Json::object();
    j["settings"] = {{"bias_ug_per_k", settings.bias_ug_per_k},
                     {"scale_ppm_per_k", settings.scale_ppm_per_k},
                     {"noise_ug_per_gate", firmware.noise_ug},
                     {"calibrations_c", settings.calibrations_c},
                     {"evaluation_c", settings.evaluation_c},
                     {"seed", options.seed}};
    Json stages = Json::array();
    for (const UnitChamberStage& s : r.stages) {
      stages.push_back({{"t_c", s.temperature_c},
                        {"record", s.record_counter},
                        {"change", protocol::to_string(s.said.change)},
                        {"points", s.said.points},
                        {"range_c", {s.said.min_c, s.said.max_c}},
                        {"orders", std::vector<int>(std::begin(s.said.order), std::end(s.said.order))},
                        {"error_ug", s.error_ug},
                        {"worst_ug", number(s.worst_ug)}});
    }
    j["stages"] = stages;
    out << j.dump(2) << '\n';
    return 0;
  }
  char line[512];
  out << "Unit in a chamber: Table 2 sensor drifting " << settings.bias_ug_per_k
      << " ug/K in bias and " << settings.scale_ppm_per_k << " ppm/K in scale (Tref "
      << settings.reference_c << " C), noise " << firmware.noise_ug
      << " ug per 10 ms gate; no thermal model stored at first\n\n";
  out << "After each calibration: the 0x61 frame the commit sent, and the norm error (RMS over 26 "
         "directions, micro-g) of what the unit applies at each temperature\n";
  out << "  cal at  rec  change    pts  range (C)       orders      ";
  for (double t : settings.evaluation_c) {
    std::snprintf(line, sizeof line, "%7.0f", t);
    out << line;
  }
  out << "    worst\n";
  for (const UnitChamberStage& s : r.stages) {
    std::string orders;
    for (std::uint8_t o : s.said.order) orders += std::to_string(o);
    std::snprintf(line, sizeof line, "  %6.1f  %3u  %-8s  %3u  %6.2f..%6.2f  %s  ", s.temperature_c,
                  static_cast<unsigned>(s.record_counter), protocol::to_string(s.said.change),
                  static_cast<unsigned>(s.said.points), s.said.min_c, s.said.max_c, orders.c_str());
    out << line;
    for (double e : s.error_ug) {
      std::snprintf(line, sizeof line, "%7.1f", e);
      out << line;
    }
    std::snprintf(line, sizeof line, "  %7.1f\n", s.worst_ug);
    out << line;
  }
  return 0;
}

}  // namespace

int run_chamber(const ChamberOptions& options, std::ostream& out) {
  if (options.unit) return print_unit(options, out);
  ChamberSettings settings;
  settings.bias_ug_per_k = options.bias_ug_per_k;
  settings.scale_ppm_per_k = options.scale_ppm_per_k;
  settings.noise_ug = options.noise_ug;
  settings.runs = options.runs;
  settings.self_cal_c = options.self_cal_c;
  settings.seed = options.seed;
  settings.criterion = options.bic ? OrderCriterion::kBic : OrderCriterion::kHeldOut;
  const ChamberReport report = psocal::sim::run_chamber(settings);
  if (options.json) {
    out << to_json(report).dump(2) << '\n';
  } else {
    print_text(report, out);
  }
  if (!options.plot_dir.empty()) {
    const std::string png = plot(options.plot_dir, report);
    if (!options.json) out << "figure: " << png << '\n';
  }
  return report.worst_after_ug <= 2.0 * report.noise_limited_ug ? 0 : 3;
}

}  // namespace psocal::sim::tool
