// The figures of psocal-sim's --plot options (rendered with gnuplot, psocal/sim/plot.hpp).
#pragma once

#include "psocal/calibration_problem.hpp"
#include "psocal/sim/acquisition.hpp"
#include "psocal/sim/recording_analysis.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace psocal::sim::tool {

/// calibrate --plot: the stream per axis and its magnitude, in nominal g, against time, with
/// the static intervals shaded. Returns the PNG's path.
std::string plot_acquisition(const std::string& directory, const Recording& recording,
                             const AcquisitionReport& report, const AcquisitionSettings& settings);

/// calibrate --analyse --plot: each interval's norm residual under the linear and the K2
/// model, with the white-noise, block-averaged and total (with between-interval) 1-sigma.
/// Returns the PNG's path.
std::string plot_recording_analysis(const std::string& directory,
                                    const RecordingAnalysis& analysis);

/// table2 --plot: eq. (7) cost against iteration for pso, pso_lm and newton on `problem`.
std::string plot_table2(const std::string& directory, const CalibrationProblem<double>& problem,
                        std::uint32_t seed);

/// One method's errors of the nine canonical normalised parameters over all trials, each
/// divided by the square root of its Cramer-Rao bound.
struct StandardisedErrors {
  std::string method;
  std::vector<double> errors;
};

/// montecarlo --plot: histograms of the standardised errors against the standard normal.
std::string plot_montecarlo(const std::string& directory,
                            const std::vector<StandardisedErrors>& methods);

}  // namespace psocal::sim::tool
