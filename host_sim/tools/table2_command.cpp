// psocal-sim table2: the paper's section 4 simulation, reported in the canonical gauge.
#include "commands.hpp"
#include "json_models.hpp"
#include "plots.hpp"

#include "psocal/gauge.hpp"
#include "psocal/sim/methods.hpp"
#include "psocal/sim/metrics.hpp"
#include "psocal/sim/poses.hpp"
#include "psocal/sim/table2.hpp"

#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace psocal::sim::tool {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Scored {
  MethodOutcome outcome;
  std::array<double, kCanonicalParameters> relative{};
  double max_relative = 0.0;
  InvariantErrors invariants{};
};

std::string format(const char* pattern, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, pattern, value);
  return buffer;
}

void print_table(const Table2Options& options, const ForwardModel<double>& truth,
                 const std::vector<Scored>& methods, std::ostream& out) {
  out << "Table 2 sensor, 12-position schedule, 1 s gate, noise " << options.noise << " counts, "
      << (options.quantise ? "whole pulses per gate" : "ideal rates")
      << ", pose error <= " << options.orientation_error_deg << " deg, seed " << options.seed
      << "\n";
  out << "Canonical gauge (Ka upper triangular, positive diagonal): K21, K31 and K32 are zero by "
         "construction. |R f| = |f|, so the cost sees only 9 of the 12 numbers; the paper's "
         "Table 2 lists all 12 as recovered, which this cost cannot do.\n\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-6s %14s", "param", "true");
  out << line;
  for (const Scored& m : methods) {
    std::snprintf(line, sizeof line, "  %14s %9s", method_name(m.outcome.method), "rel.err");
    out << line;
  }
  out << "\n";
  const std::array<double, kCanonicalParameters> t = canonical_parameters(truth);
  for (std::size_t i = 0; i < kCanonicalParameters; ++i) {
    std::snprintf(line, sizeof line, "%-6s %14.6e", kCanonicalNames[i], t[i]);
    out << line;
    for (const Scored& m : methods) {
      const double estimate = canonical_parameters(m.outcome.forward)[i];
      std::snprintf(line, sizeof line, "  %14.6e %9.1e", estimate, m.relative[i]);
      out << line;
    }
    out << "\n";
  }
  auto row = [&](const char* name, auto cell) {
    std::snprintf(line, sizeof line, "%-21s", name);
    out << line;
    for (const Scored& m : methods) {
      std::snprintf(line, sizeof line, "  %24s", cell(m).c_str());
      out << line;
    }
    out << "\n";
  };
  out << "\n";
  row("max rel. error", [](const Scored& m) { return format("%.2e", m.max_relative); });
  row("Ka Ka^T rel. error", [](const Scored& m) { return format("%.2e", m.invariants.KaKaT); });
  row("Da rel. error", [](const Scored& m) { return format("%.2e", m.invariants.Da); });
  row("status", [](const Scored& m) { return std::string(to_string(m.outcome.status)); });
  row("cost (g^4)", [](const Scored& m) { return format("%.3e", m.outcome.cost); });
  row("evaluations", [](const Scored& m) { return std::to_string(m.outcome.evaluations); });
  row("solve time (us)", [](const Scored& m) { return format("%.1f", m.outcome.solve_us); });
  auto certificate = [](const Scored& m, auto cell) {
    return m.outcome.method == Method::kNewton ? std::string("-") : cell(m.outcome.certificate);
  };
  row("lower bound (g^4)", [&](const Scored& m) {
    return certificate(m,
                       [](const Certificate<double>& c) { return format("%.3e", c.lower_bound); });
  });
  row("relative gap", [&](const Scored& m) {
    return certificate(m,
                       [](const Certificate<double>& c) { return format("%.2e", c.relative_gap); });
  });
  row("better within (sigma)", [&](const Scored& m) {
    return certificate(m,
                       [](const Certificate<double>& c) { return format("%.3f", c.region_sigma); });
  });
  row("certified", [&](const Scored& m) {
    return certificate(
        m, [](const Certificate<double>& c) { return std::string(c.certified ? "yes" : "no"); });
  });
  row("swarm ran", [](const Scored& m) {
    return m.outcome.method == Method::kNewton ? std::string("-")
                                               : std::string(m.outcome.used_swarm ? "yes" : "no");
  });
  for (const Scored& m : methods) {
    if (m.outcome.method == Method::kNewton) {
      out << "\nNewton: the 12x12 Jacobian of the pose equations has rank "
          << m.outcome.jacobian_rank
          << " of 12 (the rotation gauge), so each step solves a singular system.\n";
    }
  }
  out << "Solve times: best of " << options.repetitions << " runs.\n";
  out << "Certificate: no calibration with |f0| <= "
      << format("%.4f", methods.back().outcome.certificate.bias_bound)
      << " g (the search box) has a cost below the lower bound; every calibration that fits better "
         "than the result lies within the stated number of 1-sigma of it (docs/calibration.md).\n";
}

}  // namespace

int run_table2(const Table2Options& options, std::ostream& out) {
  AccelerometerConfig sensor;
  sensor.truth = table2_truth();
  sensor.noise = options.noise;
  sensor.gate_seconds = 1.0;
  sensor.quantise = options.quantise;
  PoseOptions poses;
  poses.orientation_error = options.orientation_error_deg * kPi / 180.0;
  const std::array<Vec3<double>, kSchedulePoses> counts =
      observe_schedule(sensor, poses, options.seed);

  CalibrationProblem<double> problem;
  const Status set = problem.set({counts.data(), counts.size()}, table2_nominal());
  if (set != Status::kOk) {
    throw std::runtime_error(std::string("calibration problem rejected: ") + to_string(set));
  }
  ForwardModel<double> truth;
  if (canonicalise(sensor.truth, truth) != Status::kOk) throw std::runtime_error("singular truth");
  InverseModel<double> truth_inverse;
  if (to_inverse(truth, truth_inverse) != Status::kOk) throw std::runtime_error("singular truth");

  std::vector<Scored> methods;
  for (Method method : kAllMethods) {
    Scored s;
    SolveSettings settings;
    settings.repetitions = options.repetitions;
    s.outcome = solve(method, problem, static_cast<std::uint32_t>(options.seed), settings);
    s.relative = relative_errors(s.outcome.forward, truth);
    s.max_relative = max_relative_error(s.outcome.forward, truth);
    s.invariants = invariant_errors(s.outcome.forward, truth);
    methods.push_back(s);
  }

  if (!options.plot_dir.empty()) {
    std::cerr << "plot: "
              << plot_table2(options.plot_dir, problem, static_cast<std::uint32_t>(options.seed))
              << "\n";
  }
  if (!options.json) {
    print_table(options, truth, methods, out);
    return 0;
  }
  Json report = Json::object();
  report["truth"] = to_json(truth, truth_inverse);
  report["methods"] = Json::array();
  for (const Scored& s : methods) {
    Json m = Json::object();
    m["name"] = method_name(s.outcome.method);
    m["status"] = to_string(s.outcome.status);
    m["max_rel_err"] = number(s.max_relative);
    m["cost"] = number(s.outcome.cost);
    m["evaluations"] = s.outcome.evaluations;
    m["solve_us"] = number(s.outcome.solve_us);
    if (s.outcome.method == Method::kNewton) m["jacobian_rank"] = s.outcome.jacobian_rank;
    if (s.outcome.method != Method::kNewton) {
      m["certificate"] = to_json(s.outcome.certificate);
      m["used_swarm"] = s.outcome.used_swarm;
    }
    m["params"] = to_json(s.outcome.forward, s.outcome.inverse);
    report["methods"].push_back(m);
  }
  out << report.dump(2) << "\n";
  return 0;
}

}  // namespace psocal::sim::tool
