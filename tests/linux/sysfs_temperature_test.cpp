// SysfsTemperature against attribute files in a temporary tree laid out as the kernel's
// hwmon and IIO directories are: the values they hold, the IIO scaling, and each error.
#include "psocal/hal/linux/sysfs_temperature.hpp"

#include "psocal/hal/decimal_text.hpp"

#include "temporary_directory.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace psocal::hal {
namespace {

class SysfsTemperatureTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_FALSE(directory_.path().empty()) << directory_.error(); }

  /// Writes `text` to `relative` under the tree and returns its path.
  std::string attribute(const std::string& relative, const std::string& text) {
    const std::filesystem::path path = directory_.path() / relative;
    std::filesystem::create_directories(path.parent_path());
    std::ofstream(path, std::ios::trunc) << text;
    return path.string();
  }

  test::TemporaryDirectory directory_;
};

TEST_F(SysfsTemperatureTest, AHwmonInputReadsAsMillidegrees) {
  SysfsTemperature sensor({attribute("hwmon0/temp1_input", "41250\n")});
  std::int32_t mc = 0;
  ASSERT_EQ(sensor.read(mc), TemperatureStatus::kOk);
  EXPECT_EQ(mc, 41250);
}

TEST_F(SysfsTemperatureTest, EachReadSeesTheAttributeAsItIsNow) {
  const std::string path = attribute("hwmon0/temp1_input", "-12500\n");
  SysfsTemperature sensor({path});
  std::int32_t mc = 0;
  ASSERT_EQ(sensor.read(mc), TemperatureStatus::kOk);
  EXPECT_EQ(mc, -12500);
  attribute("hwmon0/temp1_input", "60000\n");
  ASSERT_EQ(sensor.read(mc), TemperatureStatus::kOk);
  EXPECT_EQ(mc, 60000);
}

TEST_F(SysfsTemperatureTest, AnIioRawValueIsOffsetThenScaled) {
  // A sensor with 1/8 K steps and 0 C at raw 400 (in_temp_offset -400, in_temp_scale 125).
  SysfsTemperature sensor({attribute("iio:device0/in_temp_raw", "600\n"), 125.0, -400.0});
  std::int32_t mc = 0;
  ASSERT_EQ(sensor.read(mc), TemperatureStatus::kOk);
  EXPECT_EQ(mc, 25000);
}

TEST_F(SysfsTemperatureTest, AMissingAttributeIsUnavailableAndComesBackWhenItAppears) {
  const std::string path = (directory_.path() / "hwmon1/temp1_input").string();
  SysfsTemperature sensor({path});
  std::int32_t mc = 7;
  EXPECT_EQ(sensor.read(mc), TemperatureStatus::kUnavailable);
  EXPECT_EQ(mc, 7) << "the output is written only on kOk";
  attribute("hwmon1/temp1_input", "30000\n");
  ASSERT_EQ(sensor.read(mc), TemperatureStatus::kOk);
  EXPECT_EQ(mc, 30000);
}

TEST_F(SysfsTemperatureTest, TextThatIsNotOneIntegerIsAnIoError) {
  for (const char* text :
       {"", "\n", "abc\n", "25.5\n", "25000 1\n", "12345678901234567890123456789012345\n"}) {
    SCOPED_TRACE(text);
    SysfsTemperature sensor({attribute("hwmon0/temp1_input", text)});
    std::int32_t mc = 7;
    EXPECT_EQ(sensor.read(mc), TemperatureStatus::kIoError);
    EXPECT_EQ(mc, 7);
  }
}

TEST_F(SysfsTemperatureTest, ADirectoryInPlaceOfTheAttributeIsAnIoError) {
  std::filesystem::create_directories(directory_.path() / "hwmon0/temp1_input");
  SysfsTemperature sensor({(directory_.path() / "hwmon0/temp1_input").string()});
  std::int32_t mc = 7;
  EXPECT_EQ(sensor.read(mc), TemperatureStatus::kIoError);
}

TEST_F(SysfsTemperatureTest, ImplausibleReadingsAreOutOfRangeAndTheEdgesAreNot) {
  std::int32_t mc = 7;
  EXPECT_EQ(SysfsTemperature({attribute("a", "-80001\n")}).read(mc),
            TemperatureStatus::kOutOfRange);
  EXPECT_EQ(SysfsTemperature({attribute("b", "200001\n")}).read(mc),
            TemperatureStatus::kOutOfRange);
  // A wrong scale in the configuration shows up the same way rather than as a wild value.
  EXPECT_EQ(SysfsTemperature({attribute("c", "25000\n"), 1000.0}).read(mc),
            TemperatureStatus::kOutOfRange);
  EXPECT_EQ(mc, 7);
  EXPECT_EQ(SysfsTemperature({attribute("d", "-80000\n")}).read(mc), TemperatureStatus::kOk);
  EXPECT_EQ(mc, -80000);
  EXPECT_EQ(SysfsTemperature({attribute("e", "200000\n")}).read(mc), TemperatureStatus::kOk);
  EXPECT_EQ(mc, 200000);
}

// The line parser the MCU's stand-in shares, on the edges a file read can hand it.
TEST(DecimalLine, TakesOneSignedIntegerLineAndNothingElse) {
  std::int64_t v = 7;
  EXPECT_TRUE(parse_decimal_line("-0\n", 3, v));
  EXPECT_EQ(v, 0);
  EXPECT_TRUE(parse_decimal_line("999999999999999999", 18, v));
  EXPECT_EQ(v, 999999999999999999);
  EXPECT_TRUE(parse_decimal_line("12x", 2, v)) << "only `length` bytes count";
  EXPECT_EQ(v, 12);
  v = 7;
  for (const char* bad :
       {"", "-", "\n", "-\n", "+5", " 5", "5 ", "5\n\n", "1e3", "1234567890123456789"}) {
    SCOPED_TRACE(bad);
    EXPECT_FALSE(parse_decimal_line(bad, std::char_traits<char>::length(bad), v));
    EXPECT_EQ(v, 7);
  }
}

}  // namespace
}  // namespace psocal::hal
