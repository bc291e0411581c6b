// psocalctl fleet: many units on one bus calibrated at once (a production line), with a
// summary per unit. Kept apart from main.cpp's single-unit commands.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace psocal::linux_board {

struct FleetOptions {
  std::string interface = "can0";
  std::vector<std::uint8_t> nodes;  ///< Units to calibrate, each 0..15, no repeats.
  bool auto_commit = false;         ///< Ask each unit to store a passing result itself.
  double stall_s = 150;             ///< Give up on a unit after this long without progress.
  double timeout_s = 2.0;           ///< Wait for each unit's ack to the start command.
  bool json_output = false;
};

/// Parses "0-15", "3", "1,4,7" or a mix ("0-3,8"); false for anything else or a repeat.
bool parse_node_list(const std::string& spec, std::vector<std::uint8_t>& out);

/// Starts a calibration on every node, follows all of them at once, prints one line (or JSON
/// object) per unit and a summary. Exit codes as psocalctl's: 0 every unit passed, 2 CAN
/// interface unusable, 3 a unit silent or stalled, 4 a unit refused, 5 a unit failed.
int run_fleet(const FleetOptions& options);

}  // namespace psocal::linux_board
