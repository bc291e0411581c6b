// psocald's configuration file (JSON): what the board has and how the unit behaves.
// docs/linux.md lists every key; missing keys keep the defaults below.
#pragma once

#include "psocal/firmware/application.hpp"
#include "psocal/hal/gpiod/gpiod_io.hpp"
#include "psocal/hal/gpiod/gpiod_pulse_source.hpp"
#include "psocal/hal/linux/sysfs_temperature.hpp"

#include <string>

namespace psocal::linux_board {

struct DaemonConfig {
  std::string can_interface = "can0";
  bool can_fd = false;  ///< Accept CAN FD frames (of <= 8 bytes) when the interface's MTU allows.
  std::string storage_dir = "/var/lib/psocal";
  std::string device_key_file;  ///< Empty: no challenge-response (interlock only);
                                ///< "credential:NAME": systemd's $CREDENTIALS_DIRECTORY/NAME.
  bool use_gpio_io = false;     ///< LED, strap and interlock on GPIO lines.
  hal::GpioIoConfig gpio_io;
  bool use_gpio_pulses = false;  ///< Pulse source "gpio" rather than "can".
  hal::GpioPulseConfig gpio_pulses;
  hal::SysfsTemperatureConfig temperature;  ///< Empty path: no temperature sensor.
  std::uint32_t poll_timeout_ms = 1;        ///< Longest sleep of the poll loop.
  firmware::AppConfig<double> app;
};

/// Parses the file at `path`; false with `error` naming the bad key or the parse error.
bool load_daemon_config(const std::string& path, DaemonConfig& out, std::string& error);

/// The key file's path: `configured` as it is, or for "credential:NAME" the file NAME in
/// `credentials_dir` (systemd's $CREDENTIALS_DIRECTORY, from LoadCredential=). False with
/// `error` when a credential is named but there is no directory, or NAME is not a plain name.
bool key_file_path(const std::string& configured, const char* credentials_dir, std::string& path,
                   std::string& error);

}  // namespace psocal::linux_board
