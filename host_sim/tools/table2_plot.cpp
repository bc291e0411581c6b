// table2 --plot: how each method's eq. (7) cost falls, iteration by iteration.
#include "plots.hpp"

#include "psocal/calibrator.hpp"
#include "psocal/gauge.hpp"
#include "psocal/newton.hpp"
#include "psocal/sim/methods.hpp"
#include "psocal/sim/plot.hpp"

#include <algorithm>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace psocal::sim::tool {
namespace {

// A cost of exactly zero has no logarithm; this floor sits below double-precision noise.
constexpr double kFloor = 1e-32;

// The swarm's best cost after each iteration (as the calibrator steps it).
std::vector<double> swarm_trace(const CalibrationProblem<double>& problem,
                                const CalibratorConfig<double>& config, std::uint32_t seed,
                                std::vector<double>* best_position) {
  auto calibrator = std::make_unique<Calibrator<double>>();
  if (calibrator->start(problem, config, seed) != Status::kOk) {
    throw std::runtime_error("plot: calibrator refused the problem");
  }
  std::vector<double> trace;
  while (calibrator->phase() == CalibrationPhase::kClosedForm) calibrator->step();
  while (calibrator->phase() == CalibrationPhase::kSwarm) {
    calibrator->step();
    trace.push_back(calibrator->swarm().best_cost());
  }
  if (best_position) {
    const double* x = calibrator->swarm().best_position();
    best_position->assign(x, x + dimension(config.space));
  }
  return trace;
}

// The polish from the swarm's best point, as Calibrator::finish_swarm starts it.
std::vector<double> polish_trace(const CalibrationProblem<double>& problem,
                                 const CalibratorConfig<double>& config,
                                 const std::vector<double>& swarm_best) {
  // The gauge acts on the normalised model as on the physical one, so canonicalise it directly.
  const NormalisedModel<double> best = unpack(config.space, swarm_best.data());
  InverseModel<double> canonical{best.K, best.f0};
  if (canonicalise(canonical, canonical) != Status::kOk) {
    throw std::runtime_error("plot: swarm result not canonicalisable");
  }
  double theta[kMaxDimension];
  pack(Parameterization::kGaugeFixed9, NormalisedModel<double>{canonical.K, canonical.f0}, theta);
  LevenbergMarquardt<double> polish;
  if (polish.start(problem, Parameterization::kGaugeFixed9, theta, config.polish_config) !=
      Status::kOk) {
    throw std::runtime_error("plot: polish refused the start");
  }
  std::vector<double> trace;
  while (polish.step()) trace.push_back(polish.cost());
  trace.push_back(polish.cost());
  return trace;
}

// Newton's cost after n iterations, for n = 1.. its budget (it keeps no history, so rerun).
std::vector<double> newton_trace(const CalibrationProblem<double>& problem) {
  std::vector<double> trace;
  const std::uint32_t budget = NewtonConfig<double>{}.max_iterations;
  for (std::uint32_t n = 1; n <= budget; ++n) {
    NewtonConfig<double> config;
    config.max_iterations = n;
    NewtonResult<double> result;
    const Status status = newton_solve(problem, config, result);
    if (status != Status::kOk && status != Status::kNotConverged) break;
    trace.push_back(result.cost);
    if (status == Status::kOk || result.iterations < n) break;  // converged: nothing more
  }
  return trace;
}

void write_block(std::ostringstream& data, const std::vector<double>& trace, std::size_t first) {
  for (std::size_t i = 0; i < trace.size(); ++i) {
    data << first + i << ' ' << std::max(trace[i], kFloor) << '\n';
  }
  data << "\n\n";
}

}  // namespace

std::string plot_table2(const std::string& directory, const CalibrationProblem<double>& problem,
                        std::uint32_t seed) {
  const std::vector<double> pso = swarm_trace(problem, swarm_only_config(), seed, nullptr);
  const CalibratorConfig<double> defaults = paper_config();
  std::vector<double> swarm_best;
  const std::vector<double> lm_swarm = swarm_trace(problem, defaults, seed, &swarm_best);
  const std::vector<double> lm = polish_trace(problem, defaults, swarm_best);
  const std::vector<double> newton = newton_trace(problem);

  std::ostringstream data;
  data.precision(10);
  write_block(data, pso, 1);
  std::vector<double> pso_lm = lm_swarm;
  pso_lm.insert(pso_lm.end(), lm.begin(), lm.end());
  write_block(data, pso_lm, 1);
  write_block(data, newton, 1);

  const double switch_at = static_cast<double>(lm_swarm.size()) + 0.5;
  std::ostringstream script;
  script << "set logscale xy\nset format y '10^{%L}'\nset grid\n"
            "set xlabel 'iteration (swarm: 20 cost evaluations each)'\n"
            "set ylabel 'eq. (7) cost (g^4)'\n"
            "set title 'Table 2 problem: cost against iteration'\n"
            "set key top right\n"
            "set arrow from "
         << switch_at << ", graph 0 to " << switch_at
         << ", graph 1 nohead dt 2 lc rgb '#ff7f0e'\n"
            "plot 'table2_cost.dat' index 0 u 1:2 w l lw 2 lc rgb '#1f77b4' t 'pso (swarm only)', "
            "'' index 1 u 1:2 w lp lw 2 pt 7 ps 0.4 lc rgb '#ff7f0e' "
            "t 'pso\\_lm (swarm, then polish after the dashed line)', "
            "'' index 2 u 1:2 w lp lw 2 pt 5 ps 0.5 lc rgb '#2ca02c' t 'newton'\n";
  Figure figure;
  figure.name = "table2_cost";
  figure.data = data.str();
  figure.script = script.str();
  return render(directory, figure);
}

}  // namespace psocal::sim::tool
