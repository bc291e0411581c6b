// psocal-sim chamber: a drifting sensor calibrated in a chamber run, the thermal model fitted,
// and the applied calibration's norm error across the model's range, before and after.
#include "commands.hpp"
#include "json_models.hpp"

#include "firmware/chamber_unit.hpp"
#include "firmware/in_use_unit.hpp"
#include "psocal/sim/chamber.hpp"
#include "psocal/sim/metrics.hpp"
#include "psocal/sim/plot.hpp"

#include <cmath>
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
                r.worst_after_ug <= 2.0 * r.noise_limited_ug ? "met" : "missed", r.worst_before_ug,
                r.worst_before_ug / r.noise_limited_ug);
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
                s.self_cal_c, s.reference_c, r.at_reference_model_ug, r.at_reference_extended_ug,
                r.at_reference_replaced_ug);
  out << line;
}

Json to_json(const ChamberReport& r) {
  const ChamberSettings& s = r.settings;
  Json j = Json::object();
  j["settings"] = {{"bias_ug_per_k", s.bias_ug_per_k},
                   {"scale_ppm_per_k", s.scale_ppm_per_k},
                   {"noise_ug", s.noise_ug},
                   {"runs", s.runs},
                   {"reference_c", s.reference_c},
                   {"self_cal_c", s.self_cal_c},
                   {"setpoints_c", s.setpoints_c},
                   {"criterion", criterion_name(s.criterion)},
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
  for (std::size_t q = 0; q < kThermalParameters; ++q)
    orders[kCanonicalNames[q]] = r.order_counts[q];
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
         << r.settings.bias_ug_per_k << " ug/K, " << r.settings.scale_ppm_per_k << " ppm/K, "
         << r.settings.runs
         << " chamber runs'\n"
            "set key top center font ',9'\n"
            "plot 'chamber_error.dat' u 1:2 w lp pt 7 ps 0.6 lw 2 lc rgb '#d62728' "
            "t 'before: one record at "
         << r.settings.reference_c
         << " C', "
            "'' u 1:3 w lp pt 5 ps 0.6 lw 2 lc rgb '#1f77b4' t 'after: the thermal model', "
         << r.noise_limited_ug
         << " w l dt 2 lc rgb 'black' t 'noise-limited (one record at Tref)', "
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
    j["settings"] = {
        {"bias_ug_per_k", settings.bias_ug_per_k}, {"scale_ppm_per_k", settings.scale_ppm_per_k},
        {"noise_ug_per_gate", firmware.noise_ug},  {"calibrations_c", settings.calibrations_c},
        {"evaluation_c", settings.evaluation_c},   {"seed", options.seed}};
    Json stages = Json::array();
    for (const UnitChamberStage& s : r.stages) {
      stages.push_back(
          {{"t_c", s.temperature_c},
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

// The unit in service: what it learnt from chance poses while warming up, and the error of
// what it applied against the factory record alone.
std::string orders_of(const firmware::ThermalRecord& r) {
  std::string out;
  for (std::uint8_t o : r.model.order) out += std::to_string(o);
  return out;
}

// RMS over the samples whose time lies in [from_s, to_s).
double rms_between(const std::vector<firmware_run::InUseSample>& samples, double from_s,
                   double to_s, bool applied) {
  double sum = 0;
  int n = 0;
  for (const firmware_run::InUseSample& s : samples) {
    if (s.t_s < from_s || s.t_s >= to_s) continue;
    const double e = applied ? s.applied_ug : s.factory_ug;
    sum += e * e;
    ++n;
  }
  return n > 0 ? std::sqrt(sum / n) : NAN;
}

std::string plot_in_use(const std::string& directory, const firmware_run::InUseReport& r) {
  std::ostringstream data;
  for (const firmware_run::InUseCurvePoint& p : r.curve) {
    data << p.temperature_c << ' ' << p.factory_ug << ' ' << p.end_ug << '\n';
  }
  data << "\n\n";
  for (const firmware_run::InUseSample& s : r.samples) {
    data << s.sensor_c << ' ' << s.applied_ug << ' ' << s.t_s / 60.0 << '\n';
  }
  std::ostringstream script;
  script << "set grid\nset logscale y\nset xlabel 'sensor temperature (C)'\n"
            "set ylabel 'norm error, RMS over 26 directions (micro-g)'\n"
            "set title 'A unit warming up in service from "
         << r.settings.cold_c << " C ambient, learning from chance poses (" << r.committed
         << " candidates committed)'\n"
            "set key top center font ',9'\n"
            "plot 'in_use_error.dat' index 0 u 1:2 w lp pt 7 ps 0.6 lw 2 lc rgb '#d62728' "
            "t 'before: the factory record at "
         << r.settings.factory_c
         << " C alone', "
            "'' index 0 u 1:3 w lp pt 5 ps 0.6 lw 2 lc rgb '#1f77b4' "
            "t 'after: the model at the end of service', "
            "'' index 1 u 1:2 w p pt 1 ps 0.5 lc rgb 'gray40' "
            "t 'applied during service, every "
         << r.settings.sample_period_s << " s'\n";
  Figure figure;
  figure.name = "in_use_error";
  figure.data = data.str();
  figure.script = script.str();
  return render(directory, figure);
}

Json to_json(const firmware_run::InUseReport& r, const FirmwareOptions& firmware) {
  const firmware_run::InUseSettings& s = r.settings;
  Json j = Json::object();
  j["settings"] = {{"bias_ug_per_k", s.bias_ug_per_k},
                   {"scale_ppm_per_k", s.scale_ppm_per_k},
                   {"noise_ug_per_gate", firmware.noise_ug},
                   {"factory_c", s.factory_c},
                   {"cold_c", s.cold_c},
                   {"warm_c", s.warm_c},
                   {"cold_hold_s", s.cold_hold_s},
                   {"ramp_s", s.ramp_s},
                   {"warm_hold_s", s.warm_hold_s},
                   {"self_heating_c", s.self_heating_c},
                   {"dwell_s", {s.dwell_min_s, s.dwell_max_s}},
                   {"holdout", s.holdout},
                   {"seed", firmware.seed}};
  j["service_s"] = r.service_s;
  j["sensor_c"] = {number(r.min_c), number(r.max_c)};
  j["poses"] = r.poses;
  j["solves"] = r.solves;
  j["passed"] = r.candidates.size();
  j["committed"] = r.committed;
  j["lost"] = r.lost;
  Json candidates = Json::array();
  for (const firmware_run::InUseCandidate& c : r.candidates) {
    Json one = {{"solved_s", c.solved_s},
                {"judged_s", c.judged_s},
                {"t_c", number(c.sensor_c)},
                {"committed", c.committed}};
    if (c.committed) {
      one["change"] = protocol::to_string(c.said.change);
      one["points"] = c.said.points;
      one["range_c"] = {c.said.min_c, c.said.max_c};
    }
    candidates.push_back(one);
  }
  j["candidates"] = candidates;
  const auto model = [](const firmware::ThermalRecord& m) {
    return Json{{"points", m.count},
                {"range_c", {m.model.min_c, m.model.max_c}},
                {"reference_c", m.model.reference_c},
                {"orders", std::vector<int>(std::begin(m.model.order), std::end(m.model.order))}};
  };
  j["model_start"] = model(r.model_start);
  j["model_end"] = model(r.model_end);
  Json curve = Json::array();
  for (const firmware_run::InUseCurvePoint& p : r.curve) {
    curve.push_back({{"t_c", p.temperature_c},
                     {"factory_ug", number(p.factory_ug)},
                     {"start_ug", number(p.start_ug)},
                     {"end_ug", number(p.end_ug)}});
  }
  j["curve"] = curve;
  Json samples = Json::array();
  for (const firmware_run::InUseSample& p : r.samples) {
    samples.push_back({{"t_s", p.t_s},
                       {"t_c", number(p.sensor_c)},
                       {"applied_ug", number(p.applied_ug)},
                       {"factory_ug", number(p.factory_ug)}});
  }
  j["samples"] = samples;
  return j;
}

int print_in_use(const ChamberOptions& options, std::ostream& out) {
  firmware_run::InUseSettings settings;
  settings.bias_ug_per_k = options.bias_ug_per_k;
  settings.scale_ppm_per_k = options.scale_ppm_per_k;
  settings.cold_c = options.cold_c;
  settings.warm_c = options.warm_c;
  settings.cold_hold_s = options.cold_hold_min * 60.0;
  settings.ramp_s = options.ramp_min * 60.0;
  settings.warm_hold_s = options.warm_hold_min * 60.0;
  FirmwareOptions firmware;
  firmware.seed = options.seed;
  const firmware_run::InUseReport r = firmware_run::run_in_use(firmware, settings);
  std::string png;
  if (!options.plot_dir.empty()) png = plot_in_use(options.plot_dir, r);
  if (options.json) {
    out << to_json(r, firmware).dump(2) << '\n';
    return 0;
  }
  const firmware_run::InUseSettings& s = r.settings;
  char line[1024];
  std::snprintf(line, sizeof line,
                "Unit in service: Table 2 sensor drifting %g ug/K in bias and %g ppm/K in scale "
                "(Tref %g C), noise %g ug per 10 ms gate; factory record at %g C (its first "
                "model: %u point)\n"
                "Powered on at %g C ambient, held %g min, ramped to %g C over %g min, held %g "
                "min; self-heating %g C (tau %g min); sensor %.1f..%.1f C\n"
                "Chance poses: dwell %g..%g s, turns %g..%g deg/s, handling before %g %% of "
                "moves; in-use mode, holdout %u poses, auto-commit on local counts\n\n",
                s.bias_ug_per_k, s.scale_ppm_per_k, s.factory_c, firmware.noise_ug, s.factory_c,
                static_cast<unsigned>(r.model_start.count), s.cold_c, s.cold_hold_s / 60.0,
                s.warm_c, s.ramp_s / 60.0, s.warm_hold_s / 60.0, s.self_heating_c,
                s.self_heating_tau_s / 60.0, r.min_c, r.max_c, s.dwell_min_s, s.dwell_max_s,
                s.turn_min_deg_s, s.turn_max_deg_s, 100.0 * s.handling_chance,
                static_cast<unsigned>(s.holdout));
  out << line;
  std::snprintf(line, sizeof line,
                "Service %.0f min: %u poses found, %u candidates solved, %zu passed, %u won and "
                "committed, %u lost on held-out poses\n\n",
                r.service_s / 60.0, static_cast<unsigned>(r.poses), static_cast<unsigned>(r.solves),
                r.candidates.size(), static_cast<unsigned>(r.committed),
                static_cast<unsigned>(r.lost));
  out << line;
  out << "Candidates (ready at, sensor temperature, fate; a commit's 0x61 frame)\n";
  for (const firmware_run::InUseCandidate& c : r.candidates) {
    if (c.committed) {
      std::snprintf(line, sizeof line,
                    "  %6.1f min %6.1f C  committed at %6.1f min: %-8s %u points, %6.2f..%6.2f C\n",
                    c.solved_s / 60.0, c.sensor_c, c.judged_s / 60.0,
                    protocol::to_string(c.said.change), static_cast<unsigned>(c.said.points),
                    c.said.min_c, c.said.max_c);
    } else if (c.judged_s > 0) {
      std::snprintf(line, sizeof line, "  %6.1f min %6.1f C  lost at %6.1f min\n",
                    c.solved_s / 60.0, c.sensor_c, c.judged_s / 60.0);
    } else {
      std::snprintf(line, sizeof line, "  %6.1f min %6.1f C  still judged at the end\n",
                    c.solved_s / 60.0, c.sensor_c);
    }
    out << line;
  }
  std::snprintf(line, sizeof line,
                "\nModel at power-on: %u point(s), %.2f..%.2f C, orders %s\n"
                "Model at the end:  %u point(s), %.2f..%.2f C, orders %s\n\n",
                static_cast<unsigned>(r.model_start.count), r.model_start.model.min_c,
                r.model_start.model.max_c, orders_of(r.model_start).c_str(),
                static_cast<unsigned>(r.model_end.count), r.model_end.model.min_c,
                r.model_end.model.max_c, orders_of(r.model_end).c_str());
  out << line;
  const double ten_min = 600.0;
  std::snprintf(line, sizeof line,
                "Applied calibration's norm error (RMS over 26 directions and the samples every "
                "%g s), micro-g\n"
                "  first 10 min of service: applied %8.1f, factory record alone %8.1f\n"
                "  last 10 min of service:  applied %8.1f, factory record alone %8.1f\n\n",
                s.sample_period_s, rms_between(r.samples, 0, ten_min, true),
                rms_between(r.samples, 0, ten_min, false),
                rms_between(r.samples, r.service_s - ten_min, r.service_s + 1, true),
                rms_between(r.samples, r.service_s - ten_min, r.service_s + 1, false));
  out << line;
  out << "Norm error against temperature (RMS over 26 directions), micro-g\n";
  std::snprintf(line, sizeof line, "%8s %16s %16s %16s\n", "T (C)", "factory record",
                "model at start", "model at end");
  out << line;
  for (const firmware_run::InUseCurvePoint& p : r.curve) {
    std::snprintf(line, sizeof line, "%8.1f %16.1f %16.1f %16.1f\n", p.temperature_c, p.factory_ug,
                  p.start_ug, p.end_ug);
    out << line;
  }
  if (!png.empty()) out << "figure: " << png << '\n';
  return 0;
}

}  // namespace

int run_chamber(const ChamberOptions& options, std::ostream& out) {
  if (options.unit) return print_unit(options, out);
  if (options.in_use) return print_in_use(options, out);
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
