// psocal-sim firmware's checks and reports of the results the host read.
#pragma once

#include "world.hpp"

namespace psocal::sim::tool::firmware_run {

/// Whether all eleven items arrived and the verdict is a pass.
bool passed(const ResultSet& r);
/// The calibration as JSON, beside the truth it should find.
Json to_json(const Calibration& c);
/// One line: Ka's diagonal, Da, residual and verdict.
std::string summary(const char* what, const ResultSet& r);
/// Whether two result sets carry the same values, sigmas and verdicts.
bool same_parameters(const ResultSet& a, const ResultSet& b);

}  // namespace psocal::sim::tool::firmware_run
