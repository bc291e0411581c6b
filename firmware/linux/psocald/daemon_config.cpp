#include "daemon_config.hpp"

#include <nlohmann/json.hpp>

#include <fstream>

namespace psocal::linux_board {
namespace {

using nlohmann::json;

template <typename T>
void take(const json& object, const char* key, T& out) {
  if (object.contains(key)) out = object.at(key).get<T>();
}

void take_vec3(const json& object, const char* key, Vec3<double>& out) {
  if (!object.contains(key)) return;
  const json& a = object.at(key);
  if (!a.is_array() || a.size() != 3) throw std::runtime_error(std::string(key) + ": need 3 numbers");
  for (int i = 0; i < 3; ++i) out(i) = a.at(static_cast<std::size_t>(i)).get<double>();
}

hal::GpioLineConfig line_of(const json& value) {
  hal::GpioLineConfig line;
  if (value.is_string()) {
    line.name = value.get<std::string>();
    return line;
  }
  take(value, "name", line.name);
  take(value, "active_low", line.active_low);
  if (value.contains("bias") &&
      !hal::parse_gpio_bias(value.at("bias").get<std::string>(), line.bias)) {
    throw std::runtime_error("bias: one of as-is, disabled, pull-up, pull-down");
  }
  return line;
}

}  // namespace

bool load_daemon_config(const std::string& path, DaemonConfig& out, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = "cannot read " + path;
    return false;
  }
  try {
    const json root = json::parse(in, nullptr, true, /*ignore_comments=*/true);
    auto& app = out.app;
    if (root.contains("can")) {
      const json& can = root.at("can");
      take(can, "interface", out.can_interface);
      int node = app.node_id;
      take(can, "node_id", node);
      if (node < 0 || node > protocol::kMaxNodeId) throw std::runtime_error("can.node_id: 0..15");
      app.node_id = static_cast<std::uint8_t>(node);
    }
    take(root, "storage_dir", out.storage_dir);
    take(root, "device_key_file", out.device_key_file);
    take(root, "poll_timeout_ms", out.poll_timeout_ms);

    if (root.contains("gpio")) {
      const json& gpio = root.at("gpio");
      out.use_gpio_io = true;
      take(gpio, "chip", out.gpio_io.chip);
      if (gpio.contains("status_led")) out.gpio_io.status_led = line_of(gpio.at("status_led"));
      if (gpio.contains("calibrate_strap")) {
        out.gpio_io.calibrate_strap = line_of(gpio.at("calibrate_strap"));
      }
      if (gpio.contains("service_interlock")) {
        out.gpio_io.service_interlock = line_of(gpio.at("service_interlock"));
      }
    }

    if (root.contains("pulses")) {
      const json& pulses = root.at("pulses");
      std::string source = "can";
      take(pulses, "source", source);
      take(pulses, "gate_us", app.can_gate_us);
      if (source == "gpio") {
        out.use_gpio_pulses = true;
        app.pulse_input = firmware::PulseInput::kPulseSource;
        auto& g = out.gpio_pulses;
        g.chip = out.gpio_io.chip;
        take(pulses, "chip", g.chip);
        g.gate_us = app.can_gate_us;
        take(pulses, "grace_us", g.grace_us);
        static const char* const kUp[] = {"x+", "y+", "z+"};
        static const char* const kDown[] = {"x-", "y-", "z-"};
        const json& lines = pulses.at("lines");
        for (std::size_t a = 0; a < 3; ++a) {
          g.up[a] = line_of(lines.at(kUp[a]));
          if (lines.contains(kDown[a])) g.down[a] = line_of(lines.at(kDown[a]));
        }
      } else if (source == "can") {
        std::string kind = "accumulated";
        take(pulses, "kind", kind);
        if (kind == "accumulated") app.can_pulse_kind = hal::PulseKind::kAccumulated;
        else if (kind == "level") app.can_pulse_kind = hal::PulseKind::kLevel;
        else throw std::runtime_error("pulses.kind: accumulated or level");
      } else {
        throw std::runtime_error("pulses.source: can or gpio");
      }
    }

    if (root.contains("sensor")) {
      const json& sensor = root.at("sensor");
      take_vec3(sensor, "scale", app.nominal.scale);
      take_vec3(sensor, "zero_g", app.nominal.zero_g);
      take(sensor, "scale_tolerance", app.nominal.scale_tolerance);
      take(sensor, "cross_axis_bound", app.nominal.cross_axis_bound);
      take(sensor, "bias_bound", app.nominal.bias_bound);
      take(sensor, "gravity", app.nominal.gravity);
    }

    if (root.contains("thresholds")) {
      const json& t = root.at("thresholds");
      take(t, "max_residual_rms_ug", app.quality.max_residual_rms_ug);
      take(t, "max_condition", app.quality.max_condition);
      take(t, "min_poses", app.quality.min_poses);
      take(t, "self_check_ug", app.self_check_threshold_ug);
      take(t, "static_enter_ug", app.detector.enter_ug);
      take(t, "static_exit_ug", app.detector.exit_ug);
      take(t, "min_dwell_s", app.detector.min_dwell_s);
      take(t, "max_dwell_s", app.detector.max_dwell_s);
    }

    if (root.contains("calibration")) {
      const json& c = root.at("calibration");
      take(c, "auto_commit", app.auto_commit);
      take(c, "auto_commit_self_calibration", app.auto_commit_self_calibration);
      take(c, "pose_timeout_ms", app.pose_timeout_ms);
      take(c, "calibration_timeout_ms", app.calibration_timeout_ms);
      take(c, "force_decimation", app.force_decimation);
      take(c, "in_use", app.in_use);
      take(c, "seed", app.seed);
    }

    if (root.contains("auth")) {
      const json& a = root.at("auth");
      if (a.contains("modes")) {
        std::uint8_t modes = 0;
        for (const auto& m : a.at("modes")) {
          const std::string mode = m.get<std::string>();
          if (mode == "interlock") modes |= firmware::kAuthInterlock;
          else if (mode == "challenge") modes |= firmware::kAuthChallenge;
          else throw std::runtime_error("auth.modes: interlock, challenge");
        }
        app.auth.modes = modes;
      }
      take(a, "unlock_ms", app.auth.unlock_ms);
      take(a, "challenge_ms", app.auth.challenge_ms);
      take(a, "backoff_ms", app.auth.backoff_ms);
      take(a, "max_backoff_ms", app.auth.max_backoff_ms);
    }
  } catch (const std::exception& e) {
    error = path + ": " + e.what();
    return false;
  }
  return true;
}

}  // namespace psocal::linux_board
