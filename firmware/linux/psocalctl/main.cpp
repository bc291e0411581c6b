// psocalctl: the host-side client of a psocal unit over SocketCAN, with the unit's codec.
// This file is the command line: it parses the options, opens the link with the filters the
// subcommand needs, and hands over to the subcommand (commands.hpp, fleet.hpp).
//
// Exit codes (docs/linux.md): 0 success; 1 bad usage; 2 CAN interface unusable; 3 no answer
// in time (unit silent, or a calibration that stopped progressing); 4 the unit refused the
// command (ack code other than ok); 5 a calibration ended without a passing result.
#include "commands.hpp"
#include "fleet.hpp"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include <string>

namespace {

using namespace psocal;
using namespace psocal::linux_board;
using protocol::Opcode;

constexpr double kMaxSeconds = 86400.0;  // longest --timeout, --stall or --duration

// The options of every subcommand, and which subcommand was given.
struct CommandLine {
  Options o;
  std::string key_file;
  bool auto_commit = false;
  double stall_s = 150;
  bool all_nodes = false;
  long max_frames = 0;
  double seconds = 0;
  FleetOptions fleet_options;
  std::string fleet_nodes;
  CLI::App* status = nullptr;
  CLI::App* params = nullptr;
  CLI::App* calibrate = nullptr;
  CLI::App* commit = nullptr;
  CLI::App* revert = nullptr;
  CLI::App* reset = nullptr;
  CLI::App* abort_cmd = nullptr;
  CLI::App* monitor = nullptr;
  CLI::App* fleet = nullptr;
};

// The options every subcommand shares. Time options are bounded: negative ones would wrap to
// endless waits, huge ones overflow the conversion to milliseconds.
void add_common_options(CLI::App& cli, Options& o) {
  cli.require_subcommand(1);
  cli.add_option("-i,--interface", o.interface, "CAN interface")->capture_default_str();
  cli.add_option("-n,--node", o.node, "unit node id")
      ->check(CLI::Range(0, 15))
      ->capture_default_str();
  cli.add_flag("--json", o.json_output, "machine-readable output, one JSON document per line");
  cli.add_option("--timeout", o.timeout_s, "seconds to wait for each answer")
      ->check(CLI::Range(0.0, kMaxSeconds))
      ->capture_default_str();
  cli.add_option("--unit-id", o.unit_id,
                 "the unit's configured unit_id, covered by every "
                 "authorisation")
      ->capture_default_str();
}

void add_unit_commands(CLI::App& cli, CommandLine& c) {
  const auto seconds_range = CLI::Range(0.0, kMaxSeconds);
  c.status = cli.add_subcommand("status",
                                "state, flags, poses and last error, and the "
                                "temperature with the calibration's range");
  c.status->add_flag("--temperature", c.o.wait_temperature,
                     "wait up to 1.5 s for the unit's temperature frame (sent once a second)");
  c.params = cli.add_subcommand("params", "the active calibration with its uncertainties");
  c.calibrate = cli.add_subcommand("calibrate", "run a guided calibration to its result");
  c.calibrate->add_option("--key-file", c.key_file, "device key (hex) to authorise the start");
  c.calibrate->add_flag("--auto-commit", c.auto_commit,
                        "store a passing result without a commit "
                        "(needs --key-file or the interlock)");
  c.calibrate->add_option("--stall", c.stall_s, "give up after this many seconds without progress")
      ->check(seconds_range)
      ->capture_default_str();
  c.commit = cli.add_subcommand("commit", "store the result awaiting commit");
  c.commit->add_option("--key-file", c.key_file,
                       "device key (hex) for challenge-response; "
                       "without it the service interlock must be set");
  c.revert = cli.add_subcommand("revert", "make the previous stored calibration active");
  c.revert->add_option("--key-file", c.key_file, "device key (hex) for challenge-response");
  c.reset = cli.add_subcommand("factory-reset", "erase the stored calibrations");
  c.reset->add_option("--key-file", c.key_file, "device key (hex) for challenge-response");
  c.abort_cmd = cli.add_subcommand("abort", "abort a running calibration");
  c.abort_cmd->add_option("--key-file", c.key_file,
                          "device key (hex): needed to discard a "
                          "pending result or the power-up "
                          "self-calibration");
}

void add_traffic_commands(CLI::App& cli, CommandLine& c) {
  const auto seconds_range = CLI::Range(0.0, kMaxSeconds);
  c.monitor = cli.add_subcommand("monitor", "decode live traffic");
  c.monitor->add_flag("--all-nodes", c.all_nodes, "every node's frames, not only --node's");
  c.monitor->add_option("--count", c.max_frames, "stop after this many frames");
  c.monitor->add_option("--duration", c.seconds, "stop after this many seconds")
      ->check(seconds_range);
  c.fleet = cli.add_subcommand("fleet", "calibrate many units at once, with a summary");
  c.fleet->add_option("--nodes", c.fleet_nodes, "units, e.g. 0-15 or 1,4,7")->required();
  c.fleet->add_flag("--auto-commit", c.fleet_options.auto_commit,
                    "each unit stores a passing result");
  c.fleet
      ->add_option("--stall", c.fleet_options.stall_s,
                   "give up on a unit after this many "
                   "seconds without progress")
      ->check(seconds_range)
      ->capture_default_str();
}

int run_fleet_command(CommandLine& c) {
  if (!parse_node_list(c.fleet_nodes, c.fleet_options.nodes)) {
    report_error(c.o, "--nodes: not a list of node ids 0-15 such as 0-15 or 1,4,7", kExitUsage);
    return kExitUsage;
  }
  c.fleet_options.interface = c.o.interface;
  c.fleet_options.timeout_s = c.o.timeout_s;
  c.fleet_options.json_output = c.o.json_output;
  return run_fleet(c.fleet_options);
}

// The kernel filters of the link: monitor sees everything to and from the node (or the whole
// bus); the other commands only what the unit sends.
hal::SocketCanConfig link_config(const CommandLine& c) {
  hal::SocketCanConfig config;
  config.interface = c.o.interface;
  config.queue_capacity = 16;
  const auto node = static_cast<std::uint32_t>(c.o.node);
  if (c.monitor->parsed()) {
    if (!c.all_nodes) config.filters.push_back({node, 0x00F});
    return config;
  }
  // Ack, status and heartbeat, results, force, temperature.
  config.filters.push_back({0x210u | node, 0x7FF});
  config.filters.push_back({0x220u | node, 0x7FF});  // challenges
  config.filters.push_back({0x300u | node, 0x7EF});
  config.filters.push_back({0x400u | node, 0x70F});
  config.filters.push_back({0x500u | node, 0x7FF});
  config.filters.push_back({0x600u | node, 0x7FF});  // temperature
  config.receive_buffer_bytes = 1 << 18;
  return config;
}

int run_unit_command(const CommandLine& c, Session& session) {
  const Options& o = c.o;
  if (c.status->parsed()) return cmd_status(session, o);
  if (c.params->parsed()) return cmd_params(session, o);
  if (c.calibrate->parsed()) return cmd_calibrate(session, o, c.auto_commit, c.stall_s, c.key_file);
  if (c.commit->parsed()) return cmd_changing(session, o, Opcode::kCommit, c.key_file);
  if (c.revert->parsed()) return cmd_changing(session, o, Opcode::kRevert, c.key_file);
  if (c.reset->parsed()) return cmd_changing(session, o, Opcode::kFactoryReset, c.key_file);
  if (c.abort_cmd->parsed()) return cmd_changing(session, o, Opcode::kAbort, c.key_file);
  if (c.monitor->parsed()) return cmd_monitor(session, o, c.all_nodes, c.max_frames, c.seconds);
  return kExitUsage;
}

// The command line's run; main() turns an exception from it into kExitInternal.
int run_main(int argc, char** argv) {
  CommandLine c;
  CLI::App cli{"psocalctl: command a psocal unit over SocketCAN"};
  add_common_options(cli, c.o);
  add_unit_commands(cli, c);
  add_traffic_commands(cli, c);
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = cli.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  if (c.fleet->parsed()) return run_fleet_command(c);
  stop_on_signals();
  std::string error;
  auto link = hal::SocketCanLink::open(link_config(c), error);
  if (!link) {
    report_error(c.o, "CAN: " + error, kExitInterface);
    return kExitInterface;
  }
  Session session(std::move(link), c.o);
  return run_unit_command(c, session);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "psocalctl: %s\n", e.what());
  } catch (...) {
    std::fputs("psocalctl: unknown exception\n", stderr);
  }
  return kExitInternal;
}
