// psocal-sim firmware as a user runs it: the whole sequence succeeds with passing verdicts,
// and the --log file is a candump -l log of psocal frames that canplayer could replay.
#include "psocal/protocol/any_frame.hpp"
#include "psocal/sim/backends/candump.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

namespace {

using Json = nlohmann::json;

struct ToolRun {
  int exit_status = -1;
  std::string output;
};

ToolRun run(const std::string& arguments) {
  const std::string command = std::string(PSOCAL_SIM_EXECUTABLE) + " " + arguments;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run " + command);
  ToolRun r;
  std::array<char, 4096> buffer{};
  for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) {
    r.output.append(buffer.data(), n);
  }
  const int status = pclose(pipe);
  r.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

void expect_passing(const Json& calibration, int record) {
  EXPECT_EQ(calibration.at("passed"), true);
  EXPECT_EQ(calibration.at("verdict"), 0);
  EXPECT_EQ(calibration.at("record_counter"), record);
  EXPECT_EQ(calibration.at("Ka").size(), 6u);
  EXPECT_EQ(calibration.at("Da").size(), 3u);
  EXPECT_LT(calibration.at("residual_rms_ug").get<double>(), 2000.0);
  // Whole pulses per 10 ms gate and 100 micro-g of noise still give Ka and Da to a few
  // counts per second in half a million.
  EXPECT_LT(calibration.at("max_abs_error_Ka").get<double>(), 100.0);
  EXPECT_LT(calibration.at("max_abs_error_Da").get<double>(), 100.0);
}

TEST(PsocalSimFirmware, JsonRunSucceedsAndTheLogIsCandumpOfPsocalFrames) {
  const std::string log = ::testing::TempDir() + "psocal_sim_firmware_test.log";
  std::remove(log.c_str());
  const ToolRun r = run("firmware --json --seed 2 --log " + log);
  ASSERT_EQ(r.exit_status, 0) << r.output;
  const Json report = Json::parse(r.output);
  EXPECT_EQ(report.at("ok"), true);
  expect_passing(report.at("self_calibration"), 1);
  expect_passing(report.at("recalibration"), 2);
  EXPECT_EQ(report.at("after_power_cycle").at("record_counter"), 2);
  EXPECT_EQ(report.at("after_power_cycle").at("suspect"), false);
  EXPECT_EQ(report.at("frames").at("lost"), 0);
  EXPECT_GT(report.at("frames").at("pulse").get<int>(), 1000);
  // Whole results only: eleven frames each (items 0-9 and the certificate, item 10).
  EXPECT_EQ(report.at("frames").at("result").get<int>() % 11, 0);
  EXPECT_GT(report.at("poll").at("max_us").get<double>(), 0.0);
  EXPECT_GT(report.at("poll").at("phases").at("solving").at("calls").get<int>(), 0);
  EXPECT_GT(report.at("poll").at("phases").at("storing").at("calls").get<int>(), 0);

  std::ifstream in(log);
  ASSERT_TRUE(in) << log;
  std::string line;
  long lines = 0;
  double last_time = 0;
  while (std::getline(in, line)) {
    const auto frame = psocal::sim::parse_candump_log_line(line);
    ASSERT_TRUE(frame.has_value()) << line;
    EXPECT_EQ(frame->interface, "vcan0");
    EXPECT_TRUE(psocal::protocol::is_psocal_id(frame->frame.id)) << line;
    EXPECT_EQ(frame->frame.length, 8) << line;
    const double t = static_cast<double>(frame->seconds) + frame->microseconds * 1e-6;
    EXPECT_GE(t, last_time) << "timestamps never go back";
    last_time = t;
    ++lines;
  }
  EXPECT_EQ(lines, report.at("frames").at("total").get<long>());
  std::remove(log.c_str());
}

TEST(PsocalSimFirmware, TrafficIsPrintedInCandumpFormatWithTheAskedPosesInWords) {
  const ToolRun r = run("firmware --node 5 --quiet-pulses");
  ASSERT_EQ(r.exit_status, 0) << r.output;
  EXPECT_NE(r.output.find("  vcan0  305   [8]  "), std::string::npos) << "status frames";
  EXPECT_NE(r.output.find("unit asks for pose 1: x axis up"), std::string::npos);
  EXPECT_NE(r.output.find("ack commit"), std::string::npos);
  EXPECT_EQ(r.output.find("pulse frames (seq"), std::string::npos) << "--quiet-pulses";
  EXPECT_NE(r.output.find("# OK:"), std::string::npos);
}

}  // namespace
