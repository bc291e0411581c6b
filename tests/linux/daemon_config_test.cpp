// psocald's configuration parser: the shipped example file, defaults for missing keys, and the
// error (naming the key) for each kind of bad file.
#include "daemon_config.hpp"

#include "temporary_directory.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <fstream>
#include <map>
#include <ostream>
#include <string>
#include <vector>

namespace psocal::linux_board {
namespace {

using nlohmann::json;

// Every field the parser can set, compared one by one so that a failure names the field.
void expect_same_config(const DaemonConfig& actual, const DaemonConfig& expected) {
  EXPECT_EQ(actual.can_interface, expected.can_interface);
  EXPECT_EQ(actual.can_fd, expected.can_fd);
  EXPECT_EQ(actual.storage_dir, expected.storage_dir);
  EXPECT_EQ(actual.device_key_file, expected.device_key_file);
  EXPECT_EQ(actual.poll_timeout_ms, expected.poll_timeout_ms);
  EXPECT_EQ(actual.temperature.path, expected.temperature.path);
  EXPECT_EQ(actual.temperature.scale, expected.temperature.scale);
  EXPECT_EQ(actual.temperature.offset, expected.temperature.offset);

  const auto expect_same_line = [](const hal::GpioLineConfig& a, const hal::GpioLineConfig& e,
                                   const std::string& which) {
    SCOPED_TRACE(which);
    EXPECT_EQ(a.name, e.name);
    EXPECT_EQ(a.active_low, e.active_low);
    EXPECT_EQ(a.bias, e.bias);
  };
  EXPECT_EQ(actual.use_gpio_io, expected.use_gpio_io);
  EXPECT_EQ(actual.gpio_io.chip, expected.gpio_io.chip);
  expect_same_line(actual.gpio_io.status_led, expected.gpio_io.status_led, "status_led");
  expect_same_line(actual.gpio_io.calibrate_strap, expected.gpio_io.calibrate_strap,
                   "calibrate_strap");
  expect_same_line(actual.gpio_io.service_interlock, expected.gpio_io.service_interlock,
                   "service_interlock");

  EXPECT_EQ(actual.use_gpio_pulses, expected.use_gpio_pulses);
  const hal::GpioPulseConfig& pulses = actual.gpio_pulses;
  EXPECT_EQ(pulses.chip, expected.gpio_pulses.chip);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const std::string name = std::string(1, static_cast<char>('x' + axis));
    expect_same_line(pulses.up[axis], expected.gpio_pulses.up[axis], name + "+");
    expect_same_line(pulses.down[axis], expected.gpio_pulses.down[axis], name + "-");
  }
  EXPECT_EQ(pulses.gate_us, expected.gpio_pulses.gate_us);
  EXPECT_EQ(pulses.grace_us, expected.gpio_pulses.grace_us);
  EXPECT_EQ(pulses.queue_capacity, expected.gpio_pulses.queue_capacity);

  const firmware::AppConfig<double>& app = actual.app;
  const firmware::AppConfig<double>& want = expected.app;
  EXPECT_EQ(app.node_id, want.node_id);
  EXPECT_EQ(app.pulse_input, want.pulse_input);
  EXPECT_EQ(app.can_pulse_kind, want.can_pulse_kind);
  EXPECT_EQ(app.can_gate_us, want.can_gate_us);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(app.nominal.scale(i), want.nominal.scale(i)) << "axis " << i;
    EXPECT_EQ(app.nominal.zero_g(i), want.nominal.zero_g(i)) << "axis " << i;
  }
  EXPECT_EQ(app.nominal.scale_tolerance, want.nominal.scale_tolerance);
  EXPECT_EQ(app.nominal.cross_axis_bound, want.nominal.cross_axis_bound);
  EXPECT_EQ(app.nominal.bias_bound, want.nominal.bias_bound);
  EXPECT_EQ(app.nominal.gravity, want.nominal.gravity);
  EXPECT_EQ(app.quality.max_residual_rms_ug, want.quality.max_residual_rms_ug);
  EXPECT_EQ(app.quality.max_condition, want.quality.max_condition);
  EXPECT_EQ(app.quality.min_poses, want.quality.min_poses);
  EXPECT_EQ(app.self_check_threshold_ug, want.self_check_threshold_ug);
  EXPECT_EQ(app.detector.enter_ug, want.detector.enter_ug);
  EXPECT_EQ(app.detector.exit_ug, want.detector.exit_ug);
  EXPECT_EQ(app.detector.min_dwell_s, want.detector.min_dwell_s);
  EXPECT_EQ(app.detector.max_dwell_s, want.detector.max_dwell_s);
  EXPECT_EQ(app.auto_commit, want.auto_commit);
  EXPECT_EQ(app.auto_commit_self_calibration, want.auto_commit_self_calibration);
  EXPECT_EQ(app.pose_timeout_ms, want.pose_timeout_ms);
  EXPECT_EQ(app.calibration_timeout_ms, want.calibration_timeout_ms);
  EXPECT_EQ(app.force_decimation, want.force_decimation);
  EXPECT_EQ(app.in_use, want.in_use);
  EXPECT_EQ(app.seed, want.seed);
  EXPECT_EQ(app.auth.modes, want.auth.modes);
  EXPECT_EQ(app.unit_id, want.unit_id);
  EXPECT_EQ(app.auth.challenge_ms, want.auth.challenge_ms);
  EXPECT_EQ(app.auth.backoff_ms, want.auth.backoff_ms);
  EXPECT_EQ(app.auth.max_backoff_ms, want.auth.max_backoff_ms);
}

// The example file read as plain JSON. It remembers which values the test has taken, so that
// a key added to the file without a check here fails the test instead of going unchecked.
class ExampleValues {
 public:
  explicit ExampleValues(json root) : root_(std::move(root)) {}

  const json& at(const std::string& pointer) {
    taken_.push_back(pointer);
    return root_.at(json::json_pointer(pointer));
  }

  std::vector<std::string> not_taken() const {
    std::vector<std::string> left;
    const json leaves = root_.flatten();  // items() must not outlive what it iterates
    for (const auto& leaf : leaves.items()) {
      bool taken = false;
      for (const std::string& pointer : taken_) {
        if (leaf.key() == pointer || leaf.key().rfind(pointer + "/", 0) == 0) taken = true;
      }
      if (!taken) left.push_back(leaf.key());
    }
    return left;
  }

 private:
  json root_;
  std::vector<std::string> taken_;
};

// The names docs/linux.md gives the values, mapped here independently of the parser.
hal::GpioBias bias_named(const std::string& name) {
  static const std::map<std::string, hal::GpioBias> kBiases = {
      {"as-is", hal::GpioBias::kAsIs},
      {"disabled", hal::GpioBias::kDisabled},
      {"pull-up", hal::GpioBias::kPullUp},
      {"pull-down", hal::GpioBias::kPullDown}};
  return kBiases.at(name);
}

hal::PulseKind pulse_kind_named(const std::string& name) {
  return name == "level" ? hal::PulseKind::kLevel : hal::PulseKind::kAccumulated;
}

std::uint8_t auth_modes_named(const json& names) {
  std::uint8_t modes = 0;
  for (const json& name : names) {
    modes |= name == "challenge" ? firmware::kAuthChallenge : firmware::kAuthInterlock;
  }
  return modes;
}

// A line given as a name or as {name, active_low, bias}.
hal::GpioLineConfig line_from(const json& value) {
  hal::GpioLineConfig line;
  if (value.is_string()) {
    line.name = value.get<std::string>();
  } else {
    line.name = value.at("name").get<std::string>();
    line.active_low = value.value("active_low", false);
    line.bias = bias_named(value.value("bias", std::string("as-is")));
  }
  return line;
}

TEST(DaemonConfigExample, TheShippedFileYieldsTheValuesItHoldsAndDefaultsForTheRest) {
  std::ifstream in(PSOCAL_EXAMPLE_CONFIG);
  ASSERT_TRUE(in) << "cannot read " << PSOCAL_EXAMPLE_CONFIG;
  ExampleValues file(json::parse(in, nullptr, true, /*ignore_comments=*/true));

  DaemonConfig parsed;
  std::string error;
  ASSERT_TRUE(load_daemon_config(PSOCAL_EXAMPLE_CONFIG, parsed, error)) << error;
  EXPECT_EQ(error, "");

  DaemonConfig expected;
  expected.can_interface = file.at("/can/interface").get<std::string>();
  expected.app.node_id = file.at("/can/node_id").get<std::uint8_t>();
  expected.storage_dir = file.at("/storage_dir").get<std::string>();
  expected.device_key_file = file.at("/device_key_file").get<std::string>();

  // The example uses CAN pulse frames; a GPIO pulse example would need its lines checked too.
  ASSERT_EQ(file.at("/pulses/source"), "can");
  expected.app.can_gate_us = file.at("/pulses/gate_us").get<std::uint32_t>();
  expected.app.can_pulse_kind = pulse_kind_named(file.at("/pulses/kind").get<std::string>());

  expected.use_gpio_io = true;
  expected.gpio_io.chip = file.at("/gpio/chip").get<std::string>();
  expected.gpio_io.status_led = line_from(file.at("/gpio/status_led"));
  expected.gpio_io.calibrate_strap = line_from(file.at("/gpio/calibrate_strap"));
  expected.gpio_io.service_interlock = line_from(file.at("/gpio/service_interlock"));

  for (std::size_t i = 0; i < 3; ++i) {
    const int row = static_cast<int>(i);
    expected.app.nominal.scale(row) = file.at("/sensor/scale").at(i).get<double>();
    expected.app.nominal.zero_g(row) = file.at("/sensor/zero_g").at(i).get<double>();
  }
  expected.app.nominal.scale_tolerance = file.at("/sensor/scale_tolerance").get<double>();

  expected.app.quality.max_residual_rms_ug =
      file.at("/thresholds/max_residual_rms_ug").get<double>();
  expected.app.self_check_threshold_ug = file.at("/thresholds/self_check_ug").get<double>();

  expected.app.auto_commit = file.at("/calibration/auto_commit").get<bool>();
  expected.app.pose_timeout_ms = file.at("/calibration/pose_timeout_ms").get<std::uint32_t>();

  expected.app.auth.modes = auth_modes_named(file.at("/auth/modes"));

  expect_same_config(parsed, expected);
  EXPECT_EQ(file.not_taken(), std::vector<std::string>{})
      << "the example has keys this test does not check";
}

// Writes a configuration file into a fresh directory and parses it.
class DaemonConfigFile : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_FALSE(directory_.path().empty()) << directory_.error(); }

  std::string path() const { return (directory_.path() / "psocald.json").string(); }

  bool load(const std::string& text) {
    {
      std::ofstream out(path(), std::ios::trunc);
      out << text;
      if (!out.good()) {
        ADD_FAILURE() << "cannot write " << path();
        return false;
      }
    }
    return load_daemon_config(path(), config, error);
  }

  DaemonConfig config;
  std::string error;

 private:
  test::TemporaryDirectory directory_;
};

TEST_F(DaemonConfigFile, AnEmptyObjectKeepsEveryDefault) {
  ASSERT_TRUE(load("{}")) << error;
  expect_same_config(config, DaemonConfig{});
}

TEST_F(DaemonConfigFile, KeysMissingFromASectionKeepTheirDefaults) {
  ASSERT_TRUE(load(R"({
    // A comment, as docs/linux.md allows.
    "can": {"node_id": 7, "fd": true},
    "thresholds": {"min_poses": 15},
    "calibration": {"in_use": true},
    "auth": {"modes": ["interlock"]}
  })"))
      << error;

  DaemonConfig expected;
  expected.app.node_id = 7;
  expected.can_fd = true;
  expected.app.quality.min_poses = 15;
  expected.app.in_use = true;
  expected.app.auth.modes = firmware::kAuthInterlock;
  expect_same_config(config, expected);
}

TEST_F(DaemonConfigFile, GpioPulsesTakeTheGpioChipAndTheGateUnlessGivenTheirOwn) {
  ASSERT_TRUE(load(R"({
    "gpio": {"chip": "gpiochip2"},
    "pulses": {"source": "gpio", "gate_us": 5000, "lines": {
      "x+": "pulse-x", "y+": {"name": "pulse-y", "active_low": true}, "z+": "pulse-z",
      "z-": {"name": "pulse-z-down", "bias": "pull-down"}}}
  })"))
      << error;

  DaemonConfig expected;
  expected.use_gpio_io = true;
  expected.gpio_io.chip = "gpiochip2";
  expected.use_gpio_pulses = true;
  expected.app.pulse_input = firmware::PulseInput::kPulseSource;
  expected.app.can_gate_us = 5000;
  expected.gpio_pulses.chip = "gpiochip2";
  expected.gpio_pulses.gate_us = 5000;
  expected.gpio_pulses.up[0].name = "pulse-x";
  expected.gpio_pulses.up[1].name = "pulse-y";
  expected.gpio_pulses.up[1].active_low = true;
  expected.gpio_pulses.up[2].name = "pulse-z";
  expected.gpio_pulses.down[2].name = "pulse-z-down";
  expected.gpio_pulses.down[2].bias = hal::GpioBias::kPullDown;
  expect_same_config(config, expected);
}

TEST_F(DaemonConfigFile, TheTemperatureAttributeIsTakenWithItsScaleAndOffset) {
  ASSERT_TRUE(load(R"({"temperature": {"path": "/sys/bus/iio/devices/iio:device0/in_temp_raw",
                                        "scale": 0.125, "offset": -400}})"))
      << error;
  DaemonConfig expected;
  expected.temperature.path = "/sys/bus/iio/devices/iio:device0/in_temp_raw";
  expected.temperature.scale = 0.125;
  expected.temperature.offset = -400;
  expect_same_config(config, expected);
}

TEST_F(DaemonConfigFile, AMissingFileIsReportedWithItsPath) {
  const std::string missing = path() + ".absent";
  EXPECT_FALSE(load_daemon_config(missing, config, error));
  EXPECT_EQ(error, "cannot read " + missing);
}

TEST_F(DaemonConfigFile, MalformedJsonIsAParseErrorAfterThePath) {
  EXPECT_FALSE(load(R"({"can": {"interface": "can0",}})"));
  EXPECT_EQ(error.rfind(path() + ": ", 0), 0u) << error;
  EXPECT_NE(error.find("parse error at line 1"), std::string::npos) << error;
}

TEST_F(DaemonConfigFile, ADocumentOtherThanAnObjectIsRefused) {
  EXPECT_FALSE(load(R"(["can0"])"));
  EXPECT_EQ(error, path() + ": the configuration must be a JSON object");
}

TEST_F(DaemonConfigFile, AnEmptyFileIsAParseError) {
  EXPECT_FALSE(load(""));
  EXPECT_NE(error.find("parse error"), std::string::npos) << error;
}

struct BadConfig {
  const char* name;       ///< Test name suffix.
  const char* text;       ///< The file.
  const char* named_key;  ///< What the error must name, after the file's path.
};

void PrintTo(const BadConfig& bad, std::ostream* os) { *os << bad.text; }

class DaemonConfigRejects : public DaemonConfigFile,
                            public ::testing::WithParamInterface<BadConfig> {};

TEST_P(DaemonConfigRejects, TheFileWithAnErrorNamingTheKey) {
  EXPECT_FALSE(load(GetParam().text));
  // The path comes first; the key must be named in what follows, not found in the path.
  ASSERT_EQ(error.rfind(path() + ": ", 0), 0u) << error;
  EXPECT_NE(error.find(GetParam().named_key, path().size()), std::string::npos)
      << "error: " << error;
}

// Keys are named dotted, as docs/linux.md spells them.
const BadConfig kBadConfigs[] = {
    // Wrong types.
    {"interface_not_a_string", R"({"can": {"interface": 5}})", "can.interface"},
    {"fd_not_a_bool", R"({"can": {"fd": "yes"}})", "can.fd"},
    {"storage_dir_not_a_string", R"({"storage_dir": ["/var/lib/psocal"]})", "storage_dir"},
    {"poll_timeout_not_a_number", R"({"poll_timeout_ms": "1"})", "poll_timeout_ms"},
    {"auto_commit_not_a_boolean", R"({"calibration": {"auto_commit": "yes"}})",
     "calibration.auto_commit"},
    {"scale_element_not_a_number", R"({"sensor": {"scale": [1, "2", 3]}})", "sensor.scale"},
    {"scale_of_two_numbers", R"({"sensor": {"scale": [1, 2]}})", "sensor.scale"},
    {"auth_mode_not_a_string", R"({"auth": {"modes": [1]}})", "auth.modes"},
    {"section_not_an_object", R"({"gpio": "gpiochip0"})", "gpio"},
    {"line_neither_name_nor_object", R"({"gpio": {"status_led": 17}})", "gpio.status_led"},
    {"bias_not_a_string", R"({"gpio": {"calibrate_strap": {"name": "strap", "bias": 1}}})",
     "gpio.calibrate_strap.bias"},
    // Bad bias strings.
    {"bias_unknown", R"({"gpio": {"calibrate_strap": {"name": "strap", "bias": "pull-sideways"}}})",
     "gpio.calibrate_strap.bias"},
    {"pulse_line_bias_unknown", R"({"pulses": {"source": "gpio", "lines": {
       "x+": {"name": "a", "bias": "up"}, "y+": "b", "z+": "c"}}})",
     "pulses.lines.x+.bias"},
    {"temperature_path_not_a_string", R"({"temperature": {"path": 1}})", "temperature.path"},
    {"temperature_without_path", R"({"temperature": {"scale": 1}})", "temperature.path"},
    {"temperature_scale_zero", R"({"temperature": {"path": "t", "scale": 0}})",
     "temperature.scale"},
    {"temperature_offset_not_a_number", R"({"temperature": {"path": "t", "offset": "1"}})",
     "temperature.offset"},
    // Unknown names.
    {"pulse_source_unknown", R"({"pulses": {"source": "spi"}})", "pulses.source"},
    {"pulse_kind_unknown", R"({"pulses": {"kind": "delta"}})", "pulses.kind"},
    {"auth_mode_unknown", R"({"auth": {"modes": ["interlock", "password"]}})", "auth.modes"},
    // Required keys of GPIO pulses.
    {"gpio_pulses_without_lines", R"({"pulses": {"source": "gpio"}})", "lines"},
    {"gpio_pulse_lines_not_an_object",
     R"({"pulses": {"source": "gpio", "lines": ["a", "b", "c"]}})", "pulses.lines"},
    {"gpio_pulses_without_an_up_line",
     R"({"pulses": {"source": "gpio", "lines": {"x+": "a", "y+": "b"}}})", "z+"},
    // Node ids outside 0..15, including ones a narrowing conversion would bring into range.
    {"node_id_16", R"({"can": {"node_id": 16}})", "can.node_id"},
    {"node_id_negative", R"({"can": {"node_id": -1}})", "can.node_id"},
    {"node_id_wrapping_to_0", R"({"can": {"node_id": 4294967296}})", "can.node_id"},
    {"node_id_fraction", R"({"can": {"node_id": 2.5}})", "can.node_id"},
    {"node_id_boolean", R"({"can": {"node_id": true}})", "can.node_id"},
    // Other integers: negative, boolean, fractional or too large for the field.
    {"poll_timeout_negative", R"({"poll_timeout_ms": -1})", "poll_timeout_ms"},
    {"poll_timeout_boolean", R"({"poll_timeout_ms": true})", "poll_timeout_ms"},
    {"pose_timeout_fraction", R"({"calibration": {"pose_timeout_ms": 2.5}})",
     "calibration.pose_timeout_ms"},
    {"gate_beyond_32_bits", R"({"pulses": {"gate_us": 4294967296}})", "pulses.gate_us"},
    {"residual_threshold_boolean", R"({"thresholds": {"max_residual_rms_ug": false}})",
     "thresholds.max_residual_rms_ug"},
    // Values of the right type that the firmware refuses at start (firmware::validate()):
    // refused here, named by the firmware's status.
    {"sensor_scale_zero", R"({"sensor": {"scale": [560000, 560000, 0]}})", "zero_norm"},
    {"gravity_negative", R"({"sensor": {"gravity": -9.8}})", "zero_norm"},
    {"static_exit_below_enter",
     R"({"thresholds": {"static_enter_ug": 2000, "static_exit_ug": 1000}})", "invalid_argument"},
    {"max_dwell_below_min_dwell", R"({"thresholds": {"min_dwell_s": 3, "max_dwell_s": 1}})",
     "invalid_argument"},
};

INSTANTIATE_TEST_SUITE_P(BadFiles, DaemonConfigRejects, ::testing::ValuesIn(kBadConfigs),
                         [](const ::testing::TestParamInfo<BadConfig>& bad_file) {
                           return std::string(bad_file.param.name);
                         });

}  // namespace
}  // namespace psocal::linux_board
