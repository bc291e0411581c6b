// Proof that the firmware application's poll loop never touches the heap: a whole power-up
// self-calibration (collecting, solving, storing) and a CAN-triggered one committed by
// challenge-response (challenge, response, verification, store) run under the allocation
// counter, in float (the MCU's scalar) and double.
#include "heap_watch.hpp"
#include "psocal/firmware/application.hpp"
#include "psocal/hal/doubles/clock_stub.hpp"
#include "psocal/hal/doubles/digital_io_stub.hpp"
#include "psocal/hal/doubles/entropy_stub.hpp"
#include "psocal/hal/doubles/mac_stub.hpp"
#include "psocal/hal/doubles/storage_fake.hpp"
#include "psocal/protocol/auth_message.hpp"
#include "psocal/protocol/auth_response.hpp"
#include "psocal/protocol/hal_frames.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/table2.hpp"
#include "pulse_accumulator.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

namespace psocal {
namespace {

using firmware::Application;
using protocol::UnitState;

// A CAN link with fixed-size queues: the spy of hal/doubles grows std containers, which
// would count against the code under test.
class FixedCanLink final : public hal::CanLink {
 public:
  hal::CanSend send(const hal::CanFrame& frame) override {
    last_status_valid_ = false;
    const protocol::Frame f = protocol::to_protocol(frame);
    protocol::StatusFrame status;
    protocol::ResultFrame result;
    if (protocol::decode(f, status) == protocol::DecodeError::kOk) last_status = status;
    if (protocol::decode(f, result) == protocol::DecodeError::kOk) {
      results[static_cast<std::size_t>(result.item)] = f;
    }
    protocol::decode(f, last_challenge);
    protocol::decode(f, last_ack);
    ++sent;
    return hal::CanSend::kSent;
  }
  bool receive(hal::CanFrame& out) override {
    if (head == tail) return false;
    out = inbox[head++ % inbox.size()];
    return true;
  }
  void flush() override {}
  hal::BusState state() const override { return hal::BusState::kActive; }
  const hal::CanErrors& errors() const override { return counters; }
  void push(const protocol::Frame& f) { inbox[tail++ % inbox.size()] = protocol::to_hal(f); }

  std::array<hal::CanFrame, 64> inbox{};
  std::size_t head = 0, tail = 0;
  protocol::StatusFrame last_status{};
  protocol::Frame results[protocol::kResultItems]{};
  protocol::AuthChallengeFrame last_challenge{};
  protocol::AckFrame last_ack{};
  bool last_status_valid_ = false;
  long sent = 0;
  hal::CanErrors counters{};
};

// Drives a guided calibration from a simulated front-end, allocation-free itself.
template <typename Scalar>
struct LoopRig {
  hal::ClockStub clock;
  FixedCanLink can;
  hal::DigitalIoStub io;
  hal::StorageFake storage;
  const std::uint8_t key[3] = {'k', 'e', 'y'};
  hal::MacStub mac{key, sizeof key};
  hal::EntropyStub entropy{99};
  Application<Scalar> app{firmware::Platform{clock, can, io, storage, nullptr, &mac, &entropy}};
  Mat3<double> Ka = sim::table2_truth().Ka;
  Vec3<double> Da = sim::table2_truth().Da;
  Vec3<double> up{0, 0, 1};
  testing::PulseAccumulator accumulator;
  std::uint16_t sequence = 0;

  void gate(const Vec3<double>& direction) {
    const Vec3<double> rate = Ka * direction.normalized() + Da;
    protocol::PulseFrame p;
    accumulator.gate(rate, 0.01, p.counts);
    p.sequence = static_cast<std::uint16_t>(sequence++ & 0x3FF);
    can.push(protocol::encode(p, 0));
    clock.advance_ms(10);
    app.poll();
  }
  void move_to(const Vec3<double>& target) {
    for (int k = 1; k <= 100; ++k) {
      const double t = k / 100.0;
      gate(((1 - t) * up + t * target).normalized());
    }
    up = target;
    for (int k = 0; k < 300; ++k) gate(up);
  }
  void calibrate() {
    const auto schedule = twelve_position_schedule<double>();
    for (int i = 0; i < 20 && app.state() == UnitState::kCollecting; ++i) {
      Vec3<double> target = schedule[can.last_status.next_pose % kSchedulePoses];
      if (target.dot(up) > 0.99) target = (target + Vec3<double>(0.3, 0.3, 0.3)).normalized();
      move_to(target);
    }
    move_to(Vec3<double>(0.4, 0.3, 0.8));
    for (int k = 0; k < 2000 && app.state() == UnitState::kSolving; ++k) {
      clock.advance_ms(1);
      app.poll();
    }
  }
};

template <typename Scalar>
void expect_heap_free_loop() {
  auto rig = std::make_unique<LoopRig<Scalar>>();
  firmware::AppConfig<Scalar> config;
  config.nominal.scale.setConstant(Scalar(5.6e5));
  config.detector.max_dwell_s = Scalar(2.5);
  config.auto_commit = true;
  ASSERT_EQ(rig->app.start(config), Status::kOk);
  const long during_self_calibration = test::allocations_during([&] { rig->calibrate(); });
  EXPECT_EQ(during_self_calibration, 0);
  ASSERT_TRUE(rig->app.store().has_active()) << to_string(rig->app.last_error());

  // A CAN-triggered recalibration (not authorised, so it awaits its commit), the periodic
  // traffic in between, and the commit by challenge-response.
  protocol::CommandFrame start;
  start.opcode = protocol::Opcode::kStartCalibration;
  const long during_recalibration = test::allocations_during([&] {
    rig->can.push(protocol::encode(start, 0));
    rig->gate(rig->up);  // the command is read in this poll
    rig->calibrate();
  });
  EXPECT_EQ(during_recalibration, 0);
  ASSERT_EQ(rig->app.state(), UnitState::kAwaitingCommit);
  const long during_commit = test::allocations_during([&] {
    protocol::CommandFrame read;
    read.opcode = protocol::Opcode::kReadParameters;
    read.arg[0] = 1;
    rig->can.push(protocol::encode(read, 0));
    rig->gate(rig->up);
    protocol::CommandFrame ask;
    ask.opcode = protocol::Opcode::kAuthChallenge;
    ask.tag = 5;
    ask.arg[0] = static_cast<std::uint8_t>(protocol::Opcode::kCommit);
    rig->can.push(protocol::encode(ask, 0));
    rig->gate(rig->up);
    protocol::AuthRequest request;
    request.opcode = protocol::Opcode::kCommit;
    request.record_counter = rig->can.last_ack.detail;
    for (std::size_t i = 0; i < protocol::kChallengeBytes; ++i) {
      request.challenge[i] = rig->can.last_challenge.challenge[i];
    }
    protocol::result_subject(rig->can.results, request.subject);
    protocol::AuthResponseFrame response;
    protocol::auth_response_mac(rig->mac, request, response.mac);
    rig->can.push(protocol::encode(response, 0));
    rig->gate(rig->up);
  });
  EXPECT_EQ(during_commit, 0);
  EXPECT_EQ(rig->can.last_ack.code, protocol::AckCode::kOk);
  EXPECT_EQ(rig->app.store().active().write_counter, 2u);
  EXPECT_GT(rig->can.sent, 100);
}

TEST(HeapFree, FirmwarePollLoopFloat) { expect_heap_free_loop<float>(); }
TEST(HeapFree, FirmwarePollLoopDouble) { expect_heap_free_loop<double>(); }

}  // namespace
}  // namespace psocal
