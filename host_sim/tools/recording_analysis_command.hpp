// psocal-sim calibrate --analyse: what a recording's static intervals support.
#pragma once

#include "acquisition_commands.hpp"

#include "psocal/sim/acquisition.hpp"

#include <ostream>

namespace psocal::sim::tool {

/// Prints the comparison table (or JSON with --json) and, with --plot, renders the residuals.
/// 0 on success; 2 when the recording has too few intervals for the analysis.
int run_recording_analysis(const CalibrateOptions& options, const Recording& recording,
                           const AcquisitionReport& report, const AcquisitionSettings& settings,
                           std::ostream& out);

}  // namespace psocal::sim::tool
