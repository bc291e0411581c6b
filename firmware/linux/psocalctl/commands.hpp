// psocalctl's single-unit subcommands, one file per group: query.cpp (status, params),
// authorise.cpp (commit, revert, factory-reset, abort, and the challenge-response they and a
// calibration may need), calibrate.cpp, monitor.cpp. Each returns the process's exit code.
#pragma once

#include "session.hpp"

#include "psocal/protocol/messages.hpp"

#include <cstdint>
#include <optional>
#include <string>

namespace psocal::linux_board {

int cmd_status(Session& session, const Options& o);
int cmd_params(Session& session, const Options& o);

/// Runs `opcode` (with arg0) authorised by challenge-response with the device key in
/// `key_file`; a commit is bound to the pending result, which it reads and shows first.
/// Returns the ack of the command, or nothing with the exit code in `rc`.
std::optional<protocol::AckFrame> authorised(Session& session, const Options& o,
                                             protocol::Opcode opcode, std::uint8_t arg0,
                                             const std::string& key_file, int& rc);
/// commit, revert, factory-reset, abort: authorised when `key_file` is given, else relying
/// on the unit's service interlock.
int cmd_changing(Session& session, const Options& o, protocol::Opcode opcode,
                 const std::string& key_file);

int cmd_calibrate(Session& session, const Options& o, bool auto_commit, double stall_s,
                  const std::string& key_file);

int cmd_monitor(Session& session, const Options& o, bool all_nodes, long max_frames,
                double seconds);

}  // namespace psocal::linux_board
