// The simulated HAL backends behave as the HAL contracts say, and their fault knobs do what
// they claim: bus delivery, full queues, bus-off, torn storage writes, the LED history, the
// front-end's pulse frames and the fixture following the unit's guidance.
#include "psocal/protocol/any_frame.hpp"
#include "psocal/protocol/codec.hpp"
#include "psocal/protocol/hal_frames.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/backends/candump.hpp"
#include "psocal/sim/backends/front_end.hpp"
#include "psocal/sim/backends/pose_fixture.hpp"
#include "psocal/sim/backends/sim_can_bus.hpp"
#include "psocal/sim/backends/sim_clock.hpp"
#include "psocal/sim/backends/sim_digital_io.hpp"
#include "psocal/sim/backends/sim_storage.hpp"
#include "psocal/sim/backends/sim_temperature.hpp"
#include "psocal/sim/table2.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

namespace psocal::sim {
namespace {

hal::CanFrame frame_with(std::uint32_t id, std::uint8_t first_byte) {
  hal::CanFrame f;
  f.id = id;
  f.length = 8;
  f.data[0] = first_byte;
  return f;
}

TEST(SimCanBus, AFrameReachesEveryOtherEndpointStampedWithTheBusClock) {
  SimClock clock;
  SimCanBus bus(clock);
  SimCanEndpoint& a = bus.attach("a");
  SimCanEndpoint& b = bus.attach("b");
  SimCanEndpoint& c = bus.attach("c");
  std::vector<std::uint32_t> seen;
  bus.observe([&](const hal::CanFrame& f, const SimCanEndpoint& sender) {
    seen.push_back(f.id);
    EXPECT_EQ(sender.name(), "a");
  });
  clock.advance_ms(5);
  EXPECT_EQ(a.send(frame_with(0x203, 7)), hal::CanSend::kSent);
  hal::CanFrame got;
  for (SimCanEndpoint* other : {&b, &c}) {
    ASSERT_TRUE(other->receive(got)) << other->name();
    EXPECT_EQ(got.id, 0x203u);
    EXPECT_EQ(got.data[0], 7);
    EXPECT_EQ(got.timestamp_us, clock.now_us());
    EXPECT_FALSE(other->receive(got));
  }
  EXPECT_FALSE(a.receive(got)) << "a sender does not hear itself";
  EXPECT_EQ(seen, std::vector<std::uint32_t>{0x203u});
  EXPECT_EQ(bus.frames_on_wire(), 1u);
}

TEST(SimCanBus, AFullReceiveQueueLosesFramesAndCountsThem) {
  SimClock clock;
  SimCanConfig config;
  config.receive_capacity = 4;
  SimCanBus bus(clock, config);
  SimCanEndpoint& sender = bus.attach("sender");
  SimCanEndpoint& slow = bus.attach("slow reader");
  for (std::uint8_t i = 0; i < 10; ++i) sender.send(frame_with(0x103, i));
  EXPECT_EQ(slow.pending_receive(), 4u);
  EXPECT_EQ(slow.errors().controller, 6u);
  hal::CanFrame got;
  ASSERT_TRUE(slow.receive(got));
  EXPECT_EQ(got.data[0], 0) << "the oldest frames are kept, the newest lost";
}

TEST(SimCanBus, ABlockedTransmitterQueuesThenDropsAndFlushSendsInOrder) {
  SimClock clock;
  SimCanConfig config;
  config.transmit_capacity = 2;
  SimCanBus bus(clock, config);
  SimCanEndpoint& sender = bus.attach("sender");
  SimCanEndpoint& reader = bus.attach("reader");
  sender.set_transmit_blocked(true);
  EXPECT_EQ(sender.send(frame_with(0x213, 1)), hal::CanSend::kQueued);
  EXPECT_EQ(sender.send(frame_with(0x213, 2)), hal::CanSend::kQueued);
  EXPECT_EQ(sender.send(frame_with(0x213, 3)), hal::CanSend::kDropped);
  EXPECT_EQ(sender.errors().retried, 2u);
  EXPECT_EQ(sender.errors().dropped, 1u);
  EXPECT_EQ(reader.pending_receive(), 0u);
  sender.set_transmit_blocked(false);
  sender.flush();
  hal::CanFrame got;
  ASSERT_TRUE(reader.receive(got));
  EXPECT_EQ(got.data[0], 1);
  ASSERT_TRUE(reader.receive(got));
  EXPECT_EQ(got.data[0], 2);
  EXPECT_FALSE(reader.receive(got));
  EXPECT_EQ(sender.errors().dropped, 1u) << "counters only grow";
}

TEST(SimCanBus, BusOffSilencesAnEndpointUntilItRecovers) {
  SimClock clock;
  SimCanBus bus(clock);
  SimCanEndpoint& unit = bus.attach("unit");
  SimCanEndpoint& host = bus.attach("host");
  unit.inject_bus_off(3000);
  EXPECT_EQ(unit.state(), hal::BusState::kBusOff);
  EXPECT_EQ(unit.errors().bus_off, 1u);
  EXPECT_EQ(unit.send(frame_with(0x313, 1)), hal::CanSend::kQueued);
  host.send(frame_with(0x203, 9));
  EXPECT_EQ(unit.pending_receive(), 0u) << "a bus-off controller hears nothing";
  EXPECT_EQ(host.pending_receive(), 0u);
  clock.advance_ms(3);
  unit.flush();
  EXPECT_EQ(unit.state(), hal::BusState::kActive);
  EXPECT_EQ(unit.errors().restarted, 1u);
  EXPECT_EQ(host.pending_receive(), 1u) << "the queued frame goes out on recovery";
}

TEST(SimCanBus, RefusesFramesThatAreNotClassicStandardFrames) {
  SimClock clock;
  SimCanBus bus(clock);
  SimCanEndpoint& a = bus.attach("a");
  hal::CanFrame f = frame_with(0x800, 0);
  EXPECT_EQ(a.send(f), hal::CanSend::kDropped);
  f = frame_with(0x100, 0);
  f.length = 9;
  EXPECT_EQ(a.send(f), hal::CanSend::kDropped);
  EXPECT_EQ(a.errors().dropped, 2u);
  EXPECT_EQ(bus.frames_on_wire(), 0u);
}

TEST(SimStorage, AWriteTornAtAnOffsetLandsOnlyTheBytesBeforeIt) {
  SimStorage storage;
  std::vector<std::uint8_t> data(140);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>(i);
  storage.tear_next_write_at(60);
  EXPECT_EQ(storage.write(1, data.data(), data.size()), hal::Result::kIoError);
  std::vector<std::uint8_t> back(storage.slot_size());
  ASSERT_EQ(storage.read(1, back.data(), back.size()), hal::Result::kOk);
  for (std::size_t i = 0; i < 60; ++i) EXPECT_EQ(back[i], data[i]) << i;
  for (std::size_t i = 60; i < back.size(); ++i) EXPECT_EQ(back[i], 0xFF) << i;
  for (std::uint8_t b : storage.slot(0)) ASSERT_EQ(b, 0xFF) << "the other slot is untouched";
  EXPECT_EQ(storage.write(1, data.data(), data.size()), hal::Result::kOk) << "one write only";
  EXPECT_EQ(storage.writes(), 2u);
}

TEST(SimStorage, RefusesBadSlotsAndLengthsAndFailsOnDemand) {
  SimStorage storage(64);
  std::uint8_t bytes[65] = {};
  EXPECT_EQ(storage.write(2, bytes, 8), hal::Result::kInvalidArgument);
  EXPECT_EQ(storage.read(0, bytes, 65), hal::Result::kInvalidArgument);
  storage.set_fail_reads(true);
  EXPECT_EQ(storage.read(0, bytes, 8), hal::Result::kIoError);
  storage.set_fail_writes(true);
  bytes[0] = 1;
  EXPECT_EQ(storage.write(0, bytes, 8), hal::Result::kIoError);
  EXPECT_EQ(storage.slot(0)[0], 0xFF);
}

TEST(SimStorage, AFileBackedPartKeepsItsContentsAcrossInstances) {
  const std::string path = ::testing::TempDir() + "psocal_sim_storage_test.bin";
  std::remove(path.c_str());
  const std::uint8_t record[4] = {1, 2, 3, 4};
  {
    SimStorage storage(path, 32);
    ASSERT_EQ(storage.write(1, record, sizeof record), hal::Result::kOk);
  }
  SimStorage again(path, 32);
  EXPECT_EQ(again.slot(1)[2], 3);
  EXPECT_EQ(again.slot(0)[0], 0xFF);
  EXPECT_THROW(SimStorage(path, 64), std::runtime_error) << "another part size";
  std::remove(path.c_str());
}

TEST(SimDigitalIo, RecordsLedTransitionsWithTimesAndServesTheInputs) {
  SimClock clock;
  SimDigitalIo io(clock);
  EXPECT_EQ(io.write(hal::LineRole::kStatusLed, true), hal::Result::kOk);
  clock.advance_ms(10);
  io.write(hal::LineRole::kStatusLed, true);  // no change
  clock.advance_ms(10);
  io.write(hal::LineRole::kStatusLed, false);
  ASSERT_EQ(io.led_history().size(), 2u);
  EXPECT_TRUE(io.led_history()[0].on);
  EXPECT_EQ(io.led_history()[1].time_us - io.led_history()[0].time_us, 20000u);
  EXPECT_EQ(io.led_writes(), 3u);
  EXPECT_EQ(io.write(hal::LineRole::kServiceInterlock, true), hal::Result::kInvalidArgument);
  io.set_interlock(true);
  bool level = false;
  ASSERT_EQ(io.read(hal::LineRole::kServiceInterlock, level), hal::Result::kOk);
  EXPECT_TRUE(level);
  io.set_present(hal::LineRole::kCalibrateStrap, false);
  EXPECT_EQ(io.read(hal::LineRole::kCalibrateStrap, level), hal::Result::kUnavailable);
  EXPECT_STREQ(hal::to_string(hal::LineRole::kStatusLed), "status_led");
}

using protocol::to_hal;
using protocol::to_protocol;

TEST(SimFrontEnd, SendsOnePulseFramePerGateWithWholeCountsAndASequence) {
  SimClock clock;
  SimCanBus bus(clock);
  SimCanEndpoint& front_link = bus.attach("front-end");
  SimCanEndpoint& unit = bus.attach("unit");
  FrontEndConfig config;
  config.node_id = 3;
  config.sensor.truth = table2_truth();
  SimFrontEnd front_end(front_link, clock, config);
  front_end.set_up({0, 0, 1});
  double z_sum = 0;
  int frames = 0;
  for (int ms = 0; ms < 1000; ++ms) {
    clock.advance_ms(1);
    front_end.tick();
    hal::CanFrame got;
    while (unit.receive(got)) {
      protocol::PulseFrame pulse;
      ASSERT_EQ(protocol::decode(to_protocol(got), pulse), protocol::DecodeError::kOk);
      EXPECT_EQ(got.id, protocol::frame_id(protocol::Function::kPulse, 3));
      EXPECT_EQ(pulse.sequence, frames & 0x3FF);
      z_sum += pulse.counts[2];
      ++frames;
    }
  }
  EXPECT_EQ(frames, 100);
  // One second of z-up: the pulses add up to the true rate within the carried fraction.
  EXPECT_NEAR(z_sum, table2_truth().Ka(2, 2) + table2_truth().Da(2), 1.0);
}

TEST(PoseFixture, TurnsToThePoseTheStatusAsksForAfterTheDwell) {
  SimClock clock;
  SimCanBus bus(clock);
  SimCanEndpoint& unit = bus.attach("unit");
  SimCanEndpoint& front_link = bus.attach("front-end");
  SimCanEndpoint& fixture_link = bus.attach("fixture");
  FrontEndConfig config;
  config.node_id = 3;
  config.sensor.truth = table2_truth();
  SimFrontEnd front_end(front_link, clock, config);
  FixtureConfig fixture_config;
  fixture_config.node_id = 3;
  fixture_config.dwell_s = 1.0;
  fixture_config.rate_deg_s = 90.0;
  PoseFixture fixture(fixture_link, clock, front_end, fixture_config);
  protocol::StatusFrame status;
  status.state = protocol::UnitState::kCollecting;
  status.next_pose = 1;  // x axis up: a 90 degree turn from z up
  unit.send(to_hal(protocol::encode(status, 3)));
  for (int ms = 0; ms < 900; ++ms) {
    clock.advance_ms(1);
    fixture.tick();
  }
  EXPECT_FALSE(fixture.moving()) << "still dwelling";
  for (int ms = 0; ms < 600; ++ms) {
    clock.advance_ms(1);
    fixture.tick();
  }
  EXPECT_TRUE(fixture.moving()) << "half way through a one-second turn";
  for (int ms = 0; ms < 600; ++ms) {
    clock.advance_ms(1);
    fixture.tick();
  }
  EXPECT_FALSE(fixture.moving());
  EXPECT_NEAR((front_end.up() - twelve_position_schedule<double>()[1]).norm(), 0.0, 1e-9);
  EXPECT_EQ(fixture.turns(), 1u);
}

TEST(Candump, FormatsAndParsesBackTheLogFormat) {
  hal::CanFrame f = frame_with(0x303, 2);
  EXPECT_EQ(candump_line(f), "  vcan0  303   [8]  02 00 00 00 00 00 00 00");
  EXPECT_EQ(candump_log_line(f, 1500000), "(1700000001.500000) vcan0 303#0200000000000000");
  const auto parsed = parse_candump_log_line("(1700000001.500000) vcan0 303#0200000000000000");
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed->seconds, 1700000001u);
  EXPECT_EQ(parsed->microseconds, 500000u);
  EXPECT_EQ(parsed->interface, "vcan0");
  EXPECT_EQ(parsed->frame.id, 0x303u);
  EXPECT_EQ(parsed->frame.length, 8);
  EXPECT_EQ(parsed->frame.data[0], 2);
  EXPECT_FALSE(parse_candump_log_line("vcan0 303#02").has_value());
  EXPECT_FALSE(parse_candump_log_line("(1.5) vcan0 303#02").has_value());
  EXPECT_TRUE(protocol::is_psocal_id(0x303));
  EXPECT_TRUE(protocol::is_psocal_id(0x493));
  EXPECT_TRUE(protocol::is_psocal_id(0x603));
  EXPECT_TRUE(protocol::is_psocal_id(0x613));   // the thermal model frame
  EXPECT_FALSE(protocol::is_psocal_id(0x623));  // function 0x62: not assigned
  EXPECT_NE(describe_frame(f).find("status"), std::string::npos);
}

TEST(Candump, DescribesTemperatureFramesWithTheCalibrationRange) {
  protocol::TemperatureFrame t;
  t.temperature_c = -12.5;
  t.range_min_c = 20.0;
  t.range_max_c = 30.0;
  t.flags = protocol::kTemperatureRangeKnown | protocol::kTemperatureOutsideRange;
  EXPECT_EQ(describe_frame(protocol::to_hal(protocol::encode(t, 3))),
            "temperature: -12.50 C, calibration 20.00 .. 30.00 C, OUTSIDE");
  t.state = protocol::TemperatureState::kUnavailable;
  t.flags = 0;
  EXPECT_EQ(describe_frame(protocol::to_hal(protocol::encode(t, 3))),
            "temperature: unavailable, calibration range unknown");
}

TEST(SimTemperature, ReadsTheProfileAtTheSimulationsTimeInRegisterSteps) {
  SimClock clock(5000000);
  const TemperatureProfile profile(-10.0, {{100.0, 40.0}});  // 0.5 K per second
  SimTemperatureSensor sensor(clock, profile, 5000000);
  sensor.resolution_mc = 1;
  std::int32_t mc = 0;
  ASSERT_EQ(sensor.read(mc), hal::TemperatureStatus::kOk);
  EXPECT_EQ(mc, -10000);
  clock.advance_ms(10000);
  ASSERT_EQ(sensor.read(mc), hal::TemperatureStatus::kOk);
  EXPECT_EQ(mc, -5000);
  sensor.resolution_mc = 62;
  clock.advance_ms(1);  // -4.9995 C: nearest 62 mC step is -81 steps = -5022
  ASSERT_EQ(sensor.read(mc), hal::TemperatureStatus::kOk);
  EXPECT_EQ(mc, -5022);
  sensor.offset_mc = 300000;  // a broken sensor reading 295 C
  mc = 1;
  EXPECT_EQ(sensor.read(mc), hal::TemperatureStatus::kOutOfRange);
  EXPECT_EQ(mc, 1);
  sensor.offset_mc = 0;
  sensor.fault = hal::TemperatureStatus::kIoError;
  EXPECT_EQ(sensor.read(mc), hal::TemperatureStatus::kIoError);
  EXPECT_EQ(mc, 1);
  EXPECT_EQ(sensor.reads, 5u);
}

TEST(SimFrontEnd, TheCountsFollowTheTemperatureOfTheGate) {
  // A noise-free sensor pointing z up: the z counts move with the bias and scale drift of
  // each gate's temperature, and not at all without a profile.
  SimClock clock;
  SimCanBus bus(clock);
  SimCanEndpoint& front_link = bus.attach("front-end");
  SimCanEndpoint& unit_link = bus.attach("unit");
  const TemperatureProfile profile(25.0, {{1.0, 25.0}, {0.0, 65.0}});  // a step to 65 C at 1 s
  FrontEndConfig config;
  config.gate_us = 100000;
  config.sensor.truth = table2_truth();
  config.temperature = &profile;
  config.thermal = linear_sensitivity(50.0, 30.0);
  config.power_on_us = clock.now_us();
  SimFrontEnd front(front_link, clock, config);
  clock.advance_ms(2000);
  front.tick();
  std::vector<double> z;
  hal::CanFrame frame;
  while (unit_link.receive(frame)) {
    protocol::PulseFrame pulse;
    ASSERT_EQ(protocol::decode(protocol::to_protocol(frame), pulse), protocol::DecodeError::kOk);
    z.push_back(pulse.counts[2]);
  }
  ASSERT_EQ(z.size(), 20u);
  // +40 K on z: bias +2000 ug, scale -1200 ppm of 1 g: +800 ug of Ka33 per second, times 0.1 s.
  const double expected = table2_truth().Ka(2, 2) * 800e-6 * 0.1;
  const double before = (z[2] + z[3] + z[4] + z[5] + z[6] + z[7]) / 6.0;
  const double after = (z[12] + z[13] + z[14] + z[15] + z[16] + z[17]) / 6.0;
  EXPECT_NEAR(after - before, expected, 0.05 * expected + 1.0);
}

}  // namespace
}  // namespace psocal::sim
