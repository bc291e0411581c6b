// What every psocalctl subcommand shares: the options, the exit codes, the error report, and
// the session with one unit (its SocketCAN link, the host client over it, and waiting for an
// answer by polling the socket).
#pragma once

#include "psocal/hal/socketcan/socketcan_link.hpp"
#include "psocal/host/host_client.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace psocal::linux_board {

/// psocalctl's exit codes (docs/linux.md).
enum ExitCode : int {
  kExitOk = 0,
  kExitUsage = 1,
  kExitInterface = 2,
  kExitTimeout = 3,
  kExitRefused = 4,
  kExitCalibrationFailed = 5,
  kExitInternal = 6,  ///< An exception (out of memory, an I/O or JSON error): printed.
};

struct Options {
  std::string interface = "can0";
  int node = 0;
  bool json_output = false;
  double timeout_s = 2.0;
  std::uint32_t unit_id = 0;
  bool wait_temperature = false;  ///< status: wait for the unit's temperature frame.
};

/// Milliseconds of the steady clock.
std::uint64_t now_ms();
/// Makes SIGINT and SIGTERM end the waits (stop_requested() turns true).
void stop_on_signals();
bool stop_requested();

/// Prints a message (text mode) or a JSON document with it and the exit code.
void report_error(const Options& o, const std::string& message, int code);
/// Reports that the unit refused `what` (the ack's code and detail); returns kExitRefused.
int refused(const Options& o, const char* what, const protocol::AckFrame& ack);

class Session final : public host::AnswerWait {
 public:
  Session(std::unique_ptr<hal::SocketCanLink> link, const Options& options);

  host::HostClient& host() { return host_; }
  std::uint8_t node() const { return host_.node(); }
  std::uint64_t timeout_ms() const { return timeout_ms_; }

  /// Waits up to `ms` for the next frame on the link, unread by the client; false on
  /// timeout or a signal.
  bool next(hal::CanFrame& out, std::uint64_t ms);
  /// Feeds what arrives to the client until `done` holds; false after `ms` or a signal.
  bool wait_for(const std::function<bool()>& done, std::uint64_t ms);
  /// One answer awaited by the client: up to --timeout.
  bool until(const std::function<bool()>& done, const char* what) override;

 private:
  void poll_link(std::uint64_t ms);
  std::unique_ptr<hal::SocketCanLink> link_;
  host::HostClient host_;
  std::uint64_t timeout_ms_;
};

}  // namespace psocal::linux_board
