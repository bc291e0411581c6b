// psocald: the psocal unit on a Linux board. The composition root: it picks the backends
// (SocketCAN, libgpiod, files, mbedTLS, CLOCK_MONOTONIC), hands them to the firmware
// application and runs its poll loop until SIGTERM or SIGINT.
#include "daemon_config.hpp"
#include "loop_policy.hpp"
#include "service_notify.hpp"

#include "psocal/firmware/application.hpp"
#include "psocal/hal/linux/file_storage.hpp"
#include "psocal/hal/linux/getrandom_entropy.hpp"
#include "psocal/hal/linux/monotonic_clock.hpp"
#include "psocal/hal/linux/sysfs_temperature.hpp"
#include "psocal/hal/mbedtls/hmac_authenticator.hpp"
#include "psocal/hal/socketcan/socketcan_link.hpp"
#include "psocal/linux/key_file.hpp"
#include "psocal/linux/protocol_text.hpp"

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <vector>

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

namespace {

using namespace psocal;
using linux_board::DaemonConfig;

// journald reads a "<N>" prefix on each stderr line as the syslog priority.
enum Priority { kError = 3, kWarning = 4, kNotice = 5, kInfo = 6, kDebug = 7 };

void log(Priority priority, const char* format, ...) __attribute__((format(printf, 2, 3)));
void log(Priority priority, const char* format, ...) {
  char text[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  std::fprintf(stderr, "<%d>psocald: %s\n", static_cast<int>(priority), text);
}

// A board without GPIO lines: no LED, no strap, no interlock.
class NoDigitalIo final : public hal::DigitalIo {
 public:
  hal::Result write(hal::LineRole role, bool) override {
    return role == hal::LineRole::kStatusLed ? hal::Result::kUnavailable
                                             : hal::Result::kInvalidArgument;
  }
  hal::Result read(hal::LineRole, bool&) override { return hal::Result::kUnavailable; }
};

// Filters of the unit's own inbound frames: its pulse, command and auth response identifiers.
std::vector<hal::CanFilter> unit_filters(std::uint8_t node) {
  return {{protocol::frame_id(protocol::Function::kPulse, node), 0x7FF},
          {protocol::frame_id(protocol::Function::kCommand, node), 0x7FF},
          {protocol::frame_id(protocol::Function::kAuthResponse, node), 0x7FF}};
}

int blocked_signal_fd() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  if (sigprocmask(SIG_BLOCK, &signals, nullptr) != 0) return -1;
  return signalfd(-1, &signals, SFD_NONBLOCK | SFD_CLOEXEC);
}

void log_counters(const firmware::AppCounters& c, const hal::SocketCanLink& can) {
  const hal::CanErrors& e = can.errors();
  log(kInfo,
      "counters: frames %u ignored %u commands %u nacks %u samples %u poses %u pulse_gaps %u "
      "pulse_overruns %u storage_failures %u",
      c.frames_received, c.frames_ignored, c.commands, c.nacks, c.samples, c.poses, c.pulse_gaps,
      c.pulse_overruns, c.storage_failures);
  log(kInfo,
      "can: bus_off %u controller %u restarted %u retried %u dropped %u malformed %u "
      "link_down %u lost_in_kernel %u",
      e.bus_off, e.controller, e.restarted, e.retried, e.dropped, e.malformed,
      can.counters().link_down, can.counters().lost_in_kernel);
}

// The backends psocald composes from its configuration; the optional ones stay null.
struct Backends {
  std::unique_ptr<hal::SocketCanLink> can;
  std::unique_ptr<hal::GpiodIo> gpio_io;
  std::unique_ptr<hal::GpiodPulseSource> gpio_pulses;
  std::unique_ptr<hal::HmacAuthenticator> mac;
  std::unique_ptr<hal::SysfsTemperature> temperature;
};

bool open_can(const DaemonConfig& config, Backends& b) {
  std::string error;
  hal::SocketCanConfig can_config;
  can_config.interface = config.can_interface;
  can_config.fd_frames = config.can_fd;
  can_config.filters = unit_filters(config.app.node_id);
  can_config.receive_buffer_bytes = 4 << 20;  // seconds of frames while the CPU is busy
  b.can = hal::SocketCanLink::open(can_config, error);
  if (!b.can) log(kError, "CAN: %s", error.c_str());
  return b.can != nullptr;
}

bool open_gpio(const DaemonConfig& config, Backends& b) {
  std::string error;
  if (config.use_gpio_io && !(b.gpio_io = hal::GpiodIo::open(config.gpio_io, error))) {
    log(kError, "GPIO: %s", error.c_str());
    return false;
  }
  if (config.use_gpio_pulses &&
      !(b.gpio_pulses = hal::GpiodPulseSource::open(config.gpio_pulses, error))) {
    log(kError, "GPIO pulses: %s", error.c_str());
    return false;
  }
  return true;
}

bool load_device_key(const DaemonConfig& config, Backends& b) {
  if (config.device_key_file.empty()) return true;
  std::string error;
  std::vector<std::uint8_t> key;
  std::string key_path;
  if (!linux_board::key_file_path(config.device_key_file, std::getenv("CREDENTIALS_DIRECTORY"),
                                  key_path, error) ||
      !linux_board::read_key_file(key_path, key, error)) {
    log(kError, "%s", error.c_str());
    return false;
  }
  b.mac = std::make_unique<hal::HmacAuthenticator>(key.data(), key.size());
  linux_board::wipe_key(key);  // the authenticator holds the only copy, wiped when it goes
  return true;
}

bool open_backends(const DaemonConfig& config, Backends& b) {
  if (!open_can(config, b) || !open_gpio(config, b) || !load_device_key(config, b)) return false;
  if (!config.temperature.path.empty()) {
    b.temperature = std::make_unique<hal::SysfsTemperature>(config.temperature);
  }
  return true;
}

// What the loop last logged of the unit and the bus, so that it logs changes only.
struct Logged {
  protocol::UnitState state;
  Status error;
  hal::BusState bus;
  std::uint32_t gaps = 0;
};

void log_changes(firmware::Application<double>& app, const hal::SocketCanLink& can, Logged& last) {
  if (app.state() != last.state) {
    last.state = app.state();
    log(kInfo, "state %s (flags %s)", protocol::to_string(last.state),
        linux_board::flags_text(app.flags()).c_str());
  }
  if (app.last_error() != last.error) {
    last.error = app.last_error();
    if (last.error != Status::kOk) log(kWarning, "failure: %s", to_string(last.error));
  }
  if (can.state() != last.bus) {
    last.bus = can.state();
    log(kWarning, "CAN controller %s", hal::to_string(last.bus));
  }
  if (app.counters().pulse_gaps != last.gaps) {
    if (last.gaps == 0) log(kWarning, "lost or out-of-order pulse frames");
    last.gaps = app.counters().pulse_gaps;
  }
}

// True when a signal asked psocald to stop.
bool signalled(int signal_fd) {
  signalfd_siginfo info{};
  if (::read(signal_fd, &info, sizeof info) != static_cast<ssize_t>(sizeof info)) return false;
  log(kNotice, "signal %u: shutting down", info.ssi_signo);
  return true;
}

// Each poll() reads a bounded number of frames; keep polling while the link still had frames
// after one, so a burst is drained, but bounded so the signal and the solver get their turn.
void poll_until_drained(firmware::Application<double>& app, linux_board::DrainWatch& link) {
  for (int slice = 0; slice < 64; ++slice) {
    link.start_poll();
    app.poll();
    if (!link.more_waiting()) break;
  }
}

// What the loop sleeps on: the signal first, the CAN socket second, then the GPIO pulse lines.
std::vector<pollfd> watched_fds(int signal_fd, const Backends& b) {
  std::vector<pollfd> fds{{signal_fd, POLLIN, 0}, {b.can->fd(), POLLIN, 0}};
  if (b.gpio_pulses) {
    for (int fd : b.gpio_pulses->fds()) fds.push_back({fd, POLLIN, 0});
  }
  return fds;
}

// Sends what the application queued; true when the socket took none of it, so that the loop
// waits for it to become writable.
bool flush_stalled(hal::SocketCanLink& can) {
  const std::size_t queued = can.queued();
  can.flush();
  return queued > 0 && can.queued() >= queued;
}

// Pings the service watchdog at half its period, when the service has one (watchdog_us > 0).
void ping_watchdog(linux_board::ServiceNotifier& notifier, const hal::Clock& clock,
                   std::uint64_t watchdog_us, std::uint64_t& next_ping_us) {
  if (watchdog_us > 0 && clock.now_us() >= next_ping_us) {
    notifier.send("WATCHDOG=1");  // only a loop that runs pings
    next_ping_us = clock.now_us() + watchdog_us / 2u;
  }
}

// The loop of a started unit: sleeps in poll(2) on the signal, the CAN socket and the GPIO
// lines, polls the application, flushes and pings the watchdog, logs what changed. The exit
// status: 0 on a signal, 1 when poll(2) itself failed.
int serve(const DaemonConfig& config, firmware::Application<double>& app, Backends& b,
          linux_board::DrainWatch& link, const hal::Clock& clock, int signal_fd) {
  linux_board::ServiceNotifier notifier;
  const std::uint64_t watchdog_us = notifier.watchdog_us();
  if (!notifier.send("READY=1")) log(kWarning, "sd_notify: %s", std::strerror(errno));
  std::uint64_t next_ping_us = clock.now_us();
  std::vector<pollfd> fds = watched_fds(signal_fd, b);
  Logged logged{app.state(), app.last_error(), b.can->state()};
  log(kInfo, "state %s", protocol::to_string(logged.state));
  bool send_stalled = false;
  int exit_status = 0;
  for (;;) {
    fds[1].events = linux_board::can_events(b.can->queued(), send_stalled);
    const bool busy = app.working();
    const int ready = ::poll(
        fds.data(), fds.size(),
        linux_board::poll_timeout_ms(config.poll_timeout_ms, busy, send_stalled, watchdog_us));
    if (ready < 0 && errno != EINTR) {
      log(kError, "poll: %s", std::strerror(errno));
      exit_status = 1;  // a failure, so that systemd's Restart=on-failure restarts it
      break;
    }
    if ((fds[0].revents & POLLIN) && signalled(signal_fd)) break;
    poll_until_drained(app, link);
    send_stalled = flush_stalled(*b.can);
    ping_watchdog(notifier, clock, watchdog_us, next_ping_us);
    log_changes(app, *b.can, logged);
  }
  b.can->flush();
  log_counters(app.counters(), *b.can);
  notifier.send("STOPPING=1");
  return exit_status;
}

int run(const DaemonConfig& config) {
  Backends b;
  if (!open_backends(config, b)) return 2;
  NoDigitalIo no_io;
  hal::DigitalIo& io = b.gpio_io ? static_cast<hal::DigitalIo&>(*b.gpio_io) : no_io;
  hal::GetrandomEntropy entropy;
  hal::MonotonicClock clock;
  hal::FileStorage storage(config.storage_dir);
  // The thermal model's two slots beside the records' (thermal0.bin, thermal1.bin).
  hal::FileStorage thermal_storage(config.storage_dir, hal::FileStorage::kThermalSlotSize,
                                   "thermal");
  linux_board::DrainWatch link(*b.can);
  firmware::Application<double> app(firmware::Platform{clock, link, io, storage,
                                                       b.gpio_pulses.get(), b.mac.get(), &entropy,
                                                       b.temperature.get(), &thermal_storage});

  const int signal_fd = blocked_signal_fd();
  if (signal_fd < 0) {
    log(kError, "signalfd: %s", std::strerror(errno));
    return 2;
  }
  const Status started = app.start(config.app);
  if (started != Status::kOk) {
    log(kError, "configuration refused by the firmware: %s", to_string(started));
    return 2;
  }
  log(kNotice, "started: node %u on %s%s, pulses from %s, storage %s, %s", config.app.node_id,
      config.can_interface.c_str(), b.can->fd_enabled() ? " (CAN FD frames accepted)" : "",
      config.use_gpio_pulses ? "GPIO" : "CAN", config.storage_dir.c_str(),
      b.mac ? "challenge-response key loaded" : "no device key");

  const int exit_status = serve(config, app, b, link, clock, signal_fd);
  log(kNotice, "stopped in state %s", protocol::to_string(app.state()));
  ::close(signal_fd);
  return exit_status;
}

// The daemon's run; main() turns an exception from it into exit status 1.
int run_main(int argc, char** argv) {
  CLI::App cli{"psocal unit daemon: in-field accelerometer calibration over CAN"};
  std::string config_path = "/etc/psocal/psocald.json";
  std::string interface_override;
  cli.add_option("-c,--config", config_path, "configuration file (JSON)")->capture_default_str();
  cli.add_option("-i,--interface", interface_override, "CAN interface, overriding the file");
  CLI11_PARSE(cli, argc, argv);

  DaemonConfig config;
  std::string error;
  if (!linux_board::load_daemon_config(config_path, config, error)) {
    log(kError, "%s", error.c_str());
    return 2;
  }
  if (!interface_override.empty()) config.can_interface = interface_override;
  return run(config);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const std::exception& e) {
    log(kError, "exception: %s", e.what());
  } catch (...) {
    log(kError, "unknown exception");
  }
  return 1;  // a failure, so that systemd's Restart=on-failure restarts it
}
