// The sd_notify(3) protocol without libsystemd: datagrams of "KEY=VALUE" lines to the AF_UNIX
// socket named by $NOTIFY_SOCKET (a path, or an abstract name after '@'), and the watchdog
// interval systemd asks for in $WATCHDOG_USEC (for this process when $WATCHDOG_PID matches).
#pragma once

#include <cstdint>
#include <string>

namespace psocal::linux_board {

class ServiceNotifier {
 public:
  /// Reads the environment once; without $NOTIFY_SOCKET every send() is a no-op.
  ServiceNotifier();
  ServiceNotifier(const ServiceNotifier&) = delete;
  ServiceNotifier& operator=(const ServiceNotifier&) = delete;
  ~ServiceNotifier();

  /// Sends `state` ("READY=1", "WATCHDOG=1", "STOPPING=1"); false when it could not be sent
  /// (true when there is no socket to send to).
  bool send(const char* state);
  /// The watchdog interval in microseconds, 0 when systemd asked for none.
  std::uint64_t watchdog_us() const { return watchdog_us_; }
  /// True when a notify socket was given.
  bool enabled() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
  std::string address_;
  std::uint64_t watchdog_us_ = 0;
};

/// The watchdog interval from $WATCHDOG_USEC / $WATCHDOG_PID as sd_watchdog_enabled(3) reads
/// them: 0 when unset, unparsable, zero, or meant for another process.
std::uint64_t watchdog_interval_us(const char* usec, const char* pid, long own_pid);

}  // namespace psocal::linux_board
