// The bus model (exact frame bit lengths, load meter), the simulated controller's acceptance
// filters, and psocal-sim bus: sixteen units calibrated at once on one bus.
#include "psocal/sim/backends/bus_model.hpp"
#include "psocal/protocol/codec.hpp"
#include "psocal/sim/backends/sim_can_bus.hpp"
#include "psocal/sim/backends/sim_clock.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>
#include <random>
#include <string>

namespace psocal::sim {
namespace {

hal::CanFrame frame_of(std::uint32_t id, std::uint8_t length, std::uint8_t fill) {
  hal::CanFrame f;
  f.id = id;
  f.length = length;
  for (std::uint8_t i = 0; i < length; ++i) f.data[i] = fill;
  return f;
}

TEST(BusModel, AnAllZeroFrameHasAStuffBitAfterEveryFiveZeros) {
  // SOF, identifier 0, RTR/IDE/r0, DLC 0 and CRC 0: 34 dominant bits, so six stuff bits
  // (after bits 5, 10, 15, 20, 25 and 30), plus the 13 bits of the tail.
  EXPECT_EQ(frame_bits(frame_of(0x000, 0, 0)), 34u + 6u + 13u);
}

TEST(BusModel, EveryFrameLiesBetweenItsUnstuffedAndWorstCaseLengths) {
  std::mt19937 rng(7);
  for (int k = 0; k < 2000; ++k) {
    hal::CanFrame f = frame_of(rng() & 0x7FFu, static_cast<std::uint8_t>(rng() % 9u), 0);
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
    for (std::uint8_t i = f.length; i < 8; ++i) f.data[i] = 0;
    const std::uint32_t bits = frame_bits(f);
    EXPECT_GE(bits, unstuffed_frame_bits(f.length));
    EXPECT_LE(bits, worst_case_frame_bits(f.length));
  }
  EXPECT_EQ(unstuffed_frame_bits(8), 111u);
  EXPECT_EQ(worst_case_frame_bits(8), 135u);
}

TEST(BusModel, MeterGivesTheLoadOfAKnownStream) {
  BusLoadMeter meter(100000);
  const hal::CanFrame f = frame_of(0x000, 0, 0);  // 53 bits
  for (int i = 0; i < 1000; ++i) meter.add(f, 1000000u + static_cast<std::uint64_t>(i) * 1000u);
  // 1000 frames of 53 bits in one second: 53 kbit/s, 10.6 % of 500 kbit/s.
  EXPECT_NEAR(meter.mean_load(500000.0, 2000000u), 0.106, 1e-9);
  EXPECT_NEAR(meter.peak_load(500000.0), 0.106, 1e-9);  // 100 frames per 100 ms window
  EXPECT_EQ(meter.frames(), 1000u);
}

TEST(SimCanBus, AcceptanceFiltersPassOnlyMatchingFrames) {
  SimClock clock;
  SimCanBus bus(clock);
  SimCanEndpoint& sender = bus.attach("sender");
  SimCanEndpoint& unit = bus.attach("unit");
  SimCanEndpoint& everything = bus.attach("monitor");
  unit.set_filters({{protocol::frame_id(protocol::Function::kPulse, 5), 0x7FF}});
  sender.send(frame_of(protocol::frame_id(protocol::Function::kPulse, 5), 8, 1));
  sender.send(frame_of(protocol::frame_id(protocol::Function::kPulse, 6), 8, 2));
  hal::CanFrame got;
  ASSERT_TRUE(unit.receive(got));
  EXPECT_EQ(got.data[0], 1);
  EXPECT_FALSE(unit.receive(got));
  EXPECT_EQ(unit.errors().controller, 0u);
  EXPECT_EQ(everything.pending_receive(), 2u);
}

// psocal-sim bus: the real tool as a user runs it, its JSON report checked.
TEST(PsocalSimBus, SixteenUnitsCalibrateAtOnceWithNoFrameLost) {
  const std::string command = std::string(PSOCAL_SIM_EXECUTABLE) + " bus --units 16 --json";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  ASSERT_TRUE(pipe);
  std::string out;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe.get()) != nullptr) out += buffer;
  const nlohmann::json r = nlohmann::json::parse(out);
  EXPECT_EQ(r["units"], 16);
  EXPECT_EQ(r["passed"], 16);
  EXPECT_EQ(r["frames_lost"], 0);
  EXPECT_EQ(r["pulse_gaps"], 0);
  EXPECT_LE(r["worst_error_ug"].get<double>(), 200.0);
  ASSERT_EQ(r["per_unit"].size(), 16u);
  for (const auto& u : r["per_unit"]) EXPECT_TRUE(u["stored"].get<bool>()) << u.dump();
  // 16 units x 100 pulse frames/s of 111..135 bits: between 35 % and 45 % of 500 kbit/s
  // from the pulse frames alone.
  const double load = r["bus_load"]["500000"]["mean"].get<double>();
  EXPECT_GT(load, 16 * 100 * 111 / 500000.0);
  EXPECT_LT(load, 0.6);
  EXPECT_TRUE(r["ok"].get<bool>());
}

}  // namespace
}  // namespace psocal::sim
