#include "daemon_config.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string>
#include <type_traits>

namespace psocal::linux_board {
namespace {

using nlohmann::json;

// A JSON object with its dotted name in the file ("" at the top, "gpio.status_led"), so that
// every error names the full key as docs/linux.md spells it.
struct Section {
  const json& value;
  std::string name;

  std::string key(const char* member) const {
    return name.empty() ? std::string(member) : name + "." + member;
  }
  bool contains(const char* member) const { return value.contains(member); }
  const json& at(const char* member) const { return value.at(member); }
};

// nlohmann converts -1 to 4294967295, true to 1 and 2.5 to 2 for an integer member; a
// configuration with such a value is refused instead.
template <typename T>
void check_range(const Section& section, const char* key, const json& value) {
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (!value.is_number_integer())
      throw std::runtime_error(section.key(key) + ": need an integer");
    const bool fits = std::is_unsigned_v<T>
                          ? value.is_number_unsigned() &&
                                value.get<std::uint64_t>() <= std::numeric_limits<T>::max()
                          : value.get<std::int64_t>() >= std::numeric_limits<T>::min() &&
                                value.get<std::int64_t>() <= std::numeric_limits<T>::max();
    if (!fits) {
      throw std::runtime_error(section.key(key) + ": out of range " +
                               std::to_string(std::numeric_limits<T>::min()) + ".." +
                               std::to_string(std::numeric_limits<T>::max()));
    }
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!value.is_number()) throw std::runtime_error(section.key(key) + ": need a number");
  }
}

template <typename T>
void take(const Section& section, const char* key, T& out) {
  if (!section.contains(key)) return;
  check_range<T>(section, key, section.at(key));
  try {
    out = section.at(key).get<T>();
  } catch (const json::type_error& e) {
    // nlohmann's message ("type must be string, but is number") does not say where.
    throw std::runtime_error(section.key(key) + ": " + e.what());
  }
}

void take_vec3(const Section& section, const char* key, Vec3<double>& out) {
  if (!section.contains(key)) return;
  const json& a = section.at(key);
  const auto is_number = [](const json& element) { return element.is_number(); };
  if (!a.is_array() || a.size() != 3 || !std::all_of(a.begin(), a.end(), is_number)) {
    throw std::runtime_error(section.key(key) + ": need 3 numbers");
  }
  for (int i = 0; i < 3; ++i) out(i) = a.at(static_cast<std::size_t>(i)).get<double>();
}

// An object member; one of another type would otherwise read as empty, all defaults.
Section object_in(const Section& parent, const char* key) {
  const json& value = parent.at(key);
  if (!value.is_object()) throw std::runtime_error(parent.key(key) + ": need an object");
  return Section{value, parent.key(key)};
}

hal::GpioLineConfig line_of(const Section& parent, const char* key) {
  const json& value = parent.at(key);
  hal::GpioLineConfig line;
  if (value.is_string()) {
    line.name = value.get<std::string>();
    return line;
  }
  // Any other type would otherwise read as a line that is not fitted.
  if (!value.is_object()) {
    throw std::runtime_error(parent.key(key) + ": a name or {name, active_low, bias}");
  }
  const Section object{value, parent.key(key)};
  take(object, "name", line.name);
  take(object, "active_low", line.active_low);
  std::string bias;
  take(object, "bias", bias);
  if (object.contains("bias") && !hal::parse_gpio_bias(bias, line.bias)) {
    throw std::runtime_error(object.key("bias") + ": one of as-is, disabled, pull-up, pull-down");
  }
  return line;
}

void read_can(const Section& can, DaemonConfig& out) {
  take(can, "interface", out.can_interface);
  take(can, "fd", out.can_fd);
  take(can, "node_id", out.app.node_id);  // an integer of 0..255, checked by take()
  if (out.app.node_id > protocol::kMaxNodeId) throw std::runtime_error("can.node_id: 0..15");
}

void read_gpio(const Section& gpio, DaemonConfig& out) {
  out.use_gpio_io = true;
  take(gpio, "chip", out.gpio_io.chip);
  if (gpio.contains("status_led")) out.gpio_io.status_led = line_of(gpio, "status_led");
  if (gpio.contains("calibrate_strap")) {
    out.gpio_io.calibrate_strap = line_of(gpio, "calibrate_strap");
  }
  if (gpio.contains("service_interlock")) {
    out.gpio_io.service_interlock = line_of(gpio, "service_interlock");
  }
}

// Pulses counted on GPIO lines: one up line per axis, a down line where the sensor has one.
void read_gpio_pulses(const Section& pulses, DaemonConfig& out) {
  out.use_gpio_pulses = true;
  out.app.pulse_input = firmware::PulseInput::kPulseSource;
  auto& g = out.gpio_pulses;
  g.chip = out.gpio_io.chip;
  take(pulses, "chip", g.chip);
  g.gate_us = out.app.can_gate_us;
  take(pulses, "grace_us", g.grace_us);
  static const char* const kUp[] = {"x+", "y+", "z+"};
  static const char* const kDown[] = {"x-", "y-", "z-"};
  const Section lines = object_in(pulses, "lines");
  for (std::size_t a = 0; a < 3; ++a) {
    g.up[a] = line_of(lines, kUp[a]);
    if (lines.contains(kDown[a])) g.down[a] = line_of(lines, kDown[a]);
  }
}

void read_pulses(const Section& pulses, DaemonConfig& out) {
  std::string source = "can";
  take(pulses, "source", source);
  take(pulses, "gate_us", out.app.can_gate_us);
  if (source == "gpio") {
    read_gpio_pulses(pulses, out);
  } else if (source == "can") {
    std::string kind = "accumulated";
    take(pulses, "kind", kind);
    if (kind == "accumulated") out.app.can_pulse_kind = hal::PulseKind::kAccumulated;
    else if (kind == "level") out.app.can_pulse_kind = hal::PulseKind::kLevel;
    else throw std::runtime_error("pulses.kind: accumulated or level");
  } else {
    throw std::runtime_error("pulses.source: can or gpio");
  }
}

void read_temperature(const Section& t, DaemonConfig& out) {
  take(t, "path", out.temperature.path);
  if (out.temperature.path.empty()) throw std::runtime_error("temperature.path: empty");
  take(t, "scale", out.temperature.scale);
  take(t, "offset", out.temperature.offset);
  if (!(out.temperature.scale > 0)) throw std::runtime_error("temperature.scale: need > 0");
}

void read_sensor(const Section& sensor, DaemonConfig& out) {
  auto& nominal = out.app.nominal;
  take_vec3(sensor, "scale", nominal.scale);
  take_vec3(sensor, "zero_g", nominal.zero_g);
  take(sensor, "scale_tolerance", nominal.scale_tolerance);
  take(sensor, "cross_axis_bound", nominal.cross_axis_bound);
  take(sensor, "bias_bound", nominal.bias_bound);
  take(sensor, "gravity", nominal.gravity);
}

void read_thresholds(const Section& t, DaemonConfig& out) {
  auto& app = out.app;
  take(t, "max_residual_rms_ug", app.quality.max_residual_rms_ug);
  take(t, "max_condition", app.quality.max_condition);
  take(t, "min_poses", app.quality.min_poses);
  take(t, "self_check_ug", app.self_check_threshold_ug);
  take(t, "static_enter_ug", app.detector.enter_ug);
  take(t, "static_exit_ug", app.detector.exit_ug);
  take(t, "min_dwell_s", app.detector.min_dwell_s);
  take(t, "max_dwell_s", app.detector.max_dwell_s);
}

void read_calibration(const Section& c, DaemonConfig& out) {
  auto& app = out.app;
  take(c, "auto_commit", app.auto_commit);
  take(c, "auto_commit_self_calibration", app.auto_commit_self_calibration);
  take(c, "pose_timeout_ms", app.pose_timeout_ms);
  take(c, "calibration_timeout_ms", app.calibration_timeout_ms);
  take(c, "force_decimation", app.force_decimation);
  take(c, "in_use", app.in_use);
  take(c, "seed", app.seed);
}

void read_auth(const Section& a, DaemonConfig& out) {
  auto& app = out.app;
  if (a.contains("modes")) {
    std::uint8_t modes = 0;
    for (const auto& m : a.at("modes")) {
      const std::string mode = m.is_string() ? m.get<std::string>() : std::string();
      if (mode == "interlock") modes |= firmware::kAuthInterlock;
      else if (mode == "challenge") modes |= firmware::kAuthChallenge;
      else throw std::runtime_error("auth.modes: interlock, challenge");
    }
    app.auth.modes = modes;
  }
  take(a, "unit_id", app.unit_id);
  take(a, "challenge_ms", app.auth.challenge_ms);
  take(a, "backoff_ms", app.auth.backoff_ms);
  take(a, "max_backoff_ms", app.auth.max_backoff_ms);
}

// The sections of the file, read in this order: pulses take the GPIO chip from gpio.
using SectionReader = void (*)(const Section&, DaemonConfig&);
struct SectionEntry {
  const char* key;
  SectionReader read;
};
constexpr SectionEntry kSections[] = {
    {"gpio", read_gpio},     {"pulses", read_pulses},         {"temperature", read_temperature},
    {"sensor", read_sensor}, {"thresholds", read_thresholds}, {"calibration", read_calibration},
    {"auth", read_auth},
};

void read_document(const json& root, DaemonConfig& out) {
  // Any other document would read as all defaults.
  if (!root.is_object()) throw std::runtime_error("the configuration must be a JSON object");
  const Section top{root, ""};
  if (root.contains("can")) read_can(object_in(top, "can"), out);
  take(top, "storage_dir", out.storage_dir);
  take(top, "device_key_file", out.device_key_file);
  take(top, "poll_timeout_ms", out.poll_timeout_ms);
  for (const SectionEntry& section : kSections) {
    if (root.contains(section.key)) section.read(object_in(top, section.key), out);
  }
}

}  // namespace

bool load_daemon_config(const std::string& path, DaemonConfig& out, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = "cannot read " + path;
    return false;
  }
  try {
    read_document(json::parse(in, nullptr, true, /*ignore_comments=*/true), out);
  } catch (const std::exception& e) {
    error = path + ": " + e.what();
    return false;
  }
  // What the firmware would refuse at start, refused here with its status. GPIO pulse lines
  // count edges (GpiodPulseSource's counts accumulate).
  const hal::PulseKind kind =
      out.use_gpio_pulses ? hal::PulseKind::kAccumulated : out.app.can_pulse_kind;
  const Status firmware = firmware::validate(out.app, kind);
  if (firmware != Status::kOk) {
    error = path + ": the firmware refuses the sensor, thresholds or calibration settings (" +
            to_string(firmware) + ")";
    return false;
  }
  return true;
}

bool key_file_path(const std::string& configured, const char* credentials_dir, std::string& path,
                   std::string& error) {
  static const std::string kPrefix = "credential:";
  if (configured.compare(0, kPrefix.size(), kPrefix) != 0) {
    path = configured;
    return true;
  }
  const std::string name = configured.substr(kPrefix.size());
  if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..") {
    error = "device_key_file: credential name must be a plain file name";
    return false;
  }
  if (credentials_dir == nullptr || *credentials_dir == '\0') {
    error = "device_key_file: " + configured + " needs $CREDENTIALS_DIRECTORY (LoadCredential=)";
    return false;
  }
  path = std::string(credentials_dir) + "/" + name;
  return true;
}

}  // namespace psocal::linux_board
