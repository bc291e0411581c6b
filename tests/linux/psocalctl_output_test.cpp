// psocalctl's output of the temperature frame (0x60n): the JSON document of `status --json`
// and `monitor --json`, and the text of `status`. The frames are written byte by byte from
// docs/can-protocol.md's table, not with the codec.
#include "output.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace psocal::linux_board {
namespace {

constexpr std::uint32_t kTemperatureOfNode2 = 0x602;
constexpr std::uint8_t kRangeKnown = 1u << 0;
constexpr std::uint8_t kModelApplied = 1u << 2;
constexpr std::uint8_t kModelAside = 1u << 3;

// 21.50 C, range 10.00 .. 40.00 C, state ok, then the flag byte (bits 56-63).
hal::CanFrame temperature_frame(std::uint8_t flags) {
  hal::CanFrame f;
  f.id = kTemperatureOfNode2;
  f.length = 8;
  const std::uint8_t bytes[8] = {0x66, 0x08, 0xE8, 0x03, 0xA0, 0x0F, 0x00, flags};
  for (int i = 0; i < 8; ++i) f.data[i] = bytes[i];
  return f;
}

TEST(PsocalctlOutput, TheTemperatureDocumentSaysWhetherTheThermalModelIsApplied) {
  const nlohmann::json j = frame_json(temperature_frame(kRangeKnown | kModelApplied));
  EXPECT_EQ(j.at("type"), "temperature");
  EXPECT_DOUBLE_EQ(j.at("temperature_c").get<double>(), 21.50);
  EXPECT_DOUBLE_EQ(j.at("range_c")[0].get<double>(), 10.00);
  EXPECT_DOUBLE_EQ(j.at("range_c")[1].get<double>(), 40.00);
  EXPECT_EQ(j.at("model_applied"), true);
  EXPECT_EQ(j.at("model_aside"), false);
}

TEST(PsocalctlOutput, TheTemperatureDocumentSaysWhetherTheThermalModelIsSetAside) {
  const nlohmann::json aside = frame_json(temperature_frame(kRangeKnown | kModelAside));
  EXPECT_EQ(aside.at("model_applied"), false);
  EXPECT_EQ(aside.at("model_aside"), true);
  // A unit without a thermal model: both false, and said so (not left out).
  const nlohmann::json none = frame_json(temperature_frame(kRangeKnown));
  EXPECT_EQ(none.at("model_applied"), false);
  EXPECT_EQ(none.at("model_aside"), false);
}

std::string status_text(std::uint8_t temperature_flags) {
  protocol::StatusFrame status;
  status.state = protocol::UnitState::kIdle;
  const nlohmann::json j = status_json(status);
  protocol::TemperatureFrame temperature;
  temperature.temperature_c = 21.5;
  temperature.range_min_c = 10;
  temperature.range_max_c = 40;
  temperature.flags = temperature_flags;
  ::testing::internal::CaptureStdout();
  print_status(2, j, status, &temperature, false);
  return ::testing::internal::GetCapturedStdout();
}

TEST(PsocalctlOutput, TheStatusTextNamesTheThermalModelsState) {
  const std::string applied = status_text(kRangeKnown | kModelApplied);
  EXPECT_NE(applied.find("calibration range 10.00..40.00 C"), std::string::npos) << applied;
  EXPECT_NE(applied.find("thermal model applied"), std::string::npos) << applied;
  EXPECT_EQ(applied.find("set aside"), std::string::npos) << applied;

  const std::string aside = status_text(kRangeKnown | kModelAside);
  EXPECT_NE(aside.find("thermal model set aside"), std::string::npos) << aside;
  EXPECT_EQ(aside.find("model applied"), std::string::npos) << aside;

  EXPECT_EQ(status_text(kRangeKnown).find("thermal model"), std::string::npos);
}

}  // namespace
}  // namespace psocal::linux_board
