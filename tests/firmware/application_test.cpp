// End-to-end tests of the firmware application on the HAL test doubles: a simulated pulse
// front-end on the CAN bus, a host sending commands, storage that can tear, a clock.
#include "psocal/firmware/application.hpp"
#include "psocal/firmware/record_model.hpp"
#include "psocal/firmware/thermal_store.hpp"
#include "psocal/gauge.hpp"
#include "psocal/hal/doubles/can_link_spy.hpp"
#include "psocal/hal/doubles/clock_stub.hpp"
#include "psocal/hal/doubles/digital_io_stub.hpp"
#include "psocal/hal/doubles/entropy_stub.hpp"
#include "psocal/hal/doubles/mac_stub.hpp"
#include "psocal/hal/doubles/pulse_source_script.hpp"
#include "psocal/hal/doubles/storage_fake.hpp"
#include "psocal/hal/doubles/temperature_stub.hpp"
#include "psocal/protocol/auth_message.hpp"
#include "psocal/protocol/auth_response.hpp"
#include "psocal/protocol/hal_frames.hpp"
#include "psocal/schedule.hpp"
#include "pulse_accumulator.hpp"

#include "psocal/sim/table2.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <vector>

namespace psocal::firmware {
namespace {

using protocol::AckCode;
using protocol::Opcode;
using protocol::UnitState;

constexpr std::uint8_t kNode = 3;
/// Polls a write, with the model fit before it (a step a poll), may take at most.
constexpr int kStoringPolls = 5000;
const std::uint8_t kKey[] = {'k', 'e', 'y'};

struct FirmwareRig {
  hal::ClockStub clock;
  hal::CanLinkSpy can;
  hal::DigitalIoStub io;
  hal::StorageFake storage;
  hal::MacStub mac{kKey, sizeof kKey};
  hal::PulseSourceScript<512> source;  // the front-end when config.pulse_input is kPulseSource
  hal::PulseSource* source_fitted = nullptr;
  hal::EntropyStub entropy{0xC0FFEE};  // kept across boots, as a hardware source is
  hal::EntropySource* entropy_fitted = &entropy;
  hal::TemperatureStub temperature;
  hal::TemperatureSensor* temperature_fitted = nullptr;  ///< No sensor unless a test fits one.
  hal::SizedStorageFake<2048> thermal_storage;           ///< The thermal model's area.
  hal::Storage* thermal_fitted = nullptr;                ///< No model area unless a test fits one.
  double warming_mc_per_s = 0;  ///< The stub's temperature rises this fast with each gate.
  AppConfig<double> config;
  std::unique_ptr<Application<double>> app;
  ForwardModel<double> sensor = sim::table2_truth();
  Eigen::Vector3d up{0, 0, 1};
  testing::PulseAccumulator accumulator;
  double norm = 1.0;  // specific force in g: above 1 a steady acceleration along gravity
  std::uint16_t sequence = 0;

  FirmwareRig() {
    config.node_id = kNode;
    config.unit_id = 0x00C0FFEEu;
    config.nominal.scale.setConstant(5.6e5);
    config.pose_timeout_ms = 30000;
    config.detector.max_dwell_s = 2.5;  // a pose taken while still is reported anyway
  }

  // A recalibration started under the interlock (released after), left awaiting its commit.
  void recalibrate_to_pending() {
    io.interlock = true;
    ASSERT_EQ(command(Opcode::kStartCalibration)->code, AckCode::kOk);
    io.interlock = false;
    dwell(3.0);
    follow_guidance();
    ASSERT_EQ(app->state(), UnitState::kAwaitingCommit);
  }
  // Boots on blank storage and follows the power-up self-calibration to its stored record.
  void boot_self_calibrated() {
    ASSERT_EQ(boot(), Status::kOk);
    dwell(3.0);
    follow_guidance();
    finish_refit();
    ASSERT_TRUE(app->store().has_active());
  }
  // Polls through a commit's or revert's model fit (no time passes; it is a step a poll).
  void finish_refit() {
    for (int k = 0; k < kMaxRefitPolls && app->thermal_store().refitting(); ++k) app->poll();
  }

  Status boot() {
    app = std::make_unique<Application<double>>(Platform{clock, can, io, storage, source_fitted,
                                                         &mac, entropy_fitted, temperature_fitted,
                                                         thermal_fitted});
    return app->start(config);
  }

  // One 10 ms gate of the front-end: integer pulses, fractions carried.
  void gate(const Eigen::Vector3d& direction) {
    const Eigen::Vector3d rate = predict(sensor, Vec3<double>(norm * direction.normalized()));
    protocol::PulseFrame p;
    accumulator.gate(rate, 0.01, p.counts);
    if (config.pulse_input == PulseInput::kPulseSource) {
      source.push(p.counts);
    } else {
      p.sequence = static_cast<std::uint16_t>(sequence++ & 0x3FF);
      deliver(protocol::encode(p, kNode));
    }
    clock.advance_ms(10);
    temperature.millicelsius += static_cast<std::int32_t>(warming_mc_per_s * 0.01);
    app->poll();
  }
  void dwell(double seconds) {
    for (int k = 0; k < static_cast<int>(seconds * 100); ++k) gate(up);
  }
  void turn_to(const Eigen::Vector3d& target, double seconds = 1.0) {
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(up, target);
    const int n = static_cast<int>(seconds * 100);
    for (int k = 1; k <= n; ++k) {
      gate(Eigen::Quaterniond::Identity().slerp(static_cast<double>(k) / n, q) * up);
    }
    up = target.normalized();
  }
  void deliver(const protocol::Frame& f) { can.inbox.push_back(protocol::to_hal(f)); }
  void idle_ms(int milliseconds) {
    for (int k = 0; k < milliseconds; ++k) {
      clock.advance_ms(1);
      app->poll();
    }
  }

  // Sends a command and returns the ack the unit answered it with.
  std::optional<protocol::AckFrame> command(Opcode opcode, std::uint8_t arg0 = 0,
                                            const std::uint8_t* args = nullptr) {
    protocol::CommandFrame c;
    c.opcode = opcode;
    c.tag = static_cast<std::uint8_t>(sequence);
    c.arg[0] = arg0;
    if (args)
      for (int i = 0; i < 6; ++i) c.arg[i] = args[i];
    return raw_command(protocol::encode(c, kNode));
  }
  std::optional<protocol::AckFrame> raw_command(const protocol::Frame& f) {
    const std::size_t mark = can.sent.size();
    deliver(f);
    app->poll();
    // A poll that read input leaves the work's step (a write's) to the next: the ack of a
    // command that began a write comes from there.
    if (!ack_since(mark)) app->poll();
    // A commit's or revert's model fit runs a step a poll before its writes, and its ack
    // waits for them: polled through (no time passes; the fake media write at once).
    refit_polls = 0;
    while (app->thermal_store().refitting() && refit_polls < kMaxRefitPolls) {
      app->poll();
      ++refit_polls;
    }
    // A write to a slot a torn write left dirty is two (the slot erased, then the record's):
    // polled through as well while the fake media write at once (slow writes are the tests').
    const bool at_once = storage.bytes_per_step == 0 && thermal_storage.bytes_per_step == 0;
    for (int k = 0; k < kMaxRefitPolls && at_once && !ack_since(mark) &&
                    app->state() == protocol::UnitState::kStoring;
         ++k) {
      app->poll();
    }
    return ack_since(mark);
  }
  std::optional<protocol::AckFrame> ack_since(std::size_t mark) const {
    for (std::size_t i = mark; i < can.sent.size(); ++i) {
      protocol::Frame out;
      out.id = can.sent[i].id;
      out.length = can.sent[i].length;
      for (int b = 0; b < 8; ++b) out.data[b] = can.sent[i].data[b];
      protocol::AckFrame ack;
      if (protocol::decode(out, ack) == protocol::DecodeError::kOk) return ack;
    }
    return std::nullopt;
  }
  static constexpr int kMaxRefitPolls = 5000;
  int refit_polls = 0;  ///< Polls the last command's model fit took.
  protocol::Frame sent_frame(std::size_t i) const {
    protocol::Frame out;
    out.id = can.sent[i].id;
    out.length = can.sent[i].length;
    for (int b = 0; b < 8; ++b) out.data[b] = can.sent[i].data[b];
    return out;
  }
  // The subject a host computes for a commit: the result frames read_parameters 1 returns.
  void pending_subject(std::uint8_t (&subject)[protocol::kAuthSubjectSize]) {
    const std::size_t mark = can.sent.size();
    const auto ack = command(Opcode::kReadParameters, 1);
    ASSERT_TRUE(ack && ack->code == AckCode::kOk);
    protocol::Frame frames[protocol::kResultItems];
    int seen = 0;
    for (std::size_t i = mark; i < can.sent.size(); ++i) {
      protocol::ResultFrame r;
      if (protocol::decode(sent_frame(i), r) != protocol::DecodeError::kOk) continue;
      frames[static_cast<int>(r.item)] = sent_frame(i);
      ++seen;
    }
    ASSERT_EQ(seen, protocol::kResultItems);
    protocol::result_subject(frames, subject);
  }
  // The host's side of challenge-response: asks for a challenge bound to `opcode` (with
  // `arg0`), answers it under `key` and returns the ack of the command it ran, or of the
  // refused challenge. `response_out` receives the response frame sent.
  std::optional<protocol::AckFrame> authorised(Opcode opcode, std::uint8_t arg0 = 0,
                                               const std::uint8_t* key = kKey,
                                               std::size_t key_size = sizeof kKey,
                                               protocol::Frame* response_out = nullptr) {
    protocol::AuthRequest request;
    request.opcode = opcode;
    request.args[0] = arg0;
    if (opcode == Opcode::kCommit) pending_subject(request.subject);
    const std::uint8_t args[6] = {static_cast<std::uint8_t>(opcode), arg0};
    const std::size_t mark = can.sent.size();
    const auto ack = command(Opcode::kAuthChallenge, 0, args);
    if (!ack || ack->code != AckCode::kOk) return ack;
    protocol::AuthChallengeFrame challenge;
    bool found = false;
    for (std::size_t i = mark; i < can.sent.size() && !found; ++i) {
      found = protocol::decode(sent_frame(i), challenge) == protocol::DecodeError::kOk &&
              challenge.tag == static_cast<std::uint8_t>(sequence);
    }
    EXPECT_TRUE(found);
    request.node_id = kNode;
    request.unit_id = config.unit_id;
    request.record_counter = ack->detail;
    for (std::size_t i = 0; i < protocol::kChallengeBytes; ++i)
      request.challenge[i] = challenge.challenge[i];
    return respond(request, key, key_size, response_out);
  }
  std::optional<protocol::AckFrame> respond(const protocol::AuthRequest& request,
                                            const std::uint8_t* key, std::size_t key_size,
                                            protocol::Frame* response_out = nullptr) {
    hal::MacStub host(key, key_size);
    protocol::AuthResponseFrame response;
    response.tag = 0x5A;
    EXPECT_EQ(protocol::auth_response_mac(host, request, response.mac), hal::Result::kOk);
    const protocol::Frame frame = protocol::encode(response, kNode);
    if (response_out) *response_out = frame;
    return raw_command(frame);
  }
  // The newest status frame the unit sent.
  std::optional<protocol::StatusFrame> last_status() const {
    for (std::size_t i = can.sent.size(); i-- > 0;) {
      protocol::Frame out;
      out.id = can.sent[i].id;
      out.length = can.sent[i].length;
      for (int b = 0; b < 8; ++b) out.data[b] = can.sent[i].data[b];
      protocol::StatusFrame s;
      if (protocol::decode(out, s) == protocol::DecodeError::kOk) return s;
    }
    return std::nullopt;
  }
  // The first static pose after a boot (z up), where the self-check runs, then a turn.
  void first_pose_after_boot() {
    turn_to({0, 0, 1});
    dwell(3.0);
    turn_to({1, 0, 0});
  }
  // In use: chance poses of the schedule until the unit has a candidate.
  void offer_schedule_until_candidate() {
    const auto schedule = twelve_position_schedule<double>();
    for (std::size_t k = 0; k < kSchedulePoses && !(app->flags() & protocol::kFlagCandidateReady);
         ++k) {
      turn_to(schedule[k]);
      dwell(3.0);
    }
    turn_to(Eigen::Vector3d(0.2, 0.3, 0.9));
    idle_ms(200);
  }
  // In use: three poses away from the schedule's, to judge a candidate on.
  void offer_held_out_poses() {
    const Eigen::Vector3d held_out[] = {{0.6, 0.7, 0.4}, {-0.5, 0.8, -0.3}, {0.3, -0.9, 0.3}};
    for (const auto& pose : held_out) {
      turn_to(pose);
      dwell(3.0);
    }
    turn_to(Eigen::Vector3d(0, 0, 1));
  }
  // Turns the unit as the status frames ask until it stops collecting.
  void follow_guidance(int max_poses = 20) {
    const auto schedule = twelve_position_schedule<double>();
    for (int i = 0; i < max_poses && app->state() == UnitState::kCollecting; ++i) {
      const auto status = last_status();
      ASSERT_TRUE(status.has_value());
      ASSERT_LT(status->next_pose, kSchedulePoses);
      turn_to(schedule[status->next_pose]);
      dwell(3.0);
    }
    turn_to(Eigen::Vector3d(0.3, 0.2, 1.0));  // end the last dwell
    for (int k = 0; k < 2000 && app->state() == UnitState::kSolving; ++k) idle_ms(1);
  }
};

void expect_calibration_of(const CalibrationRecord& record, const ForwardModel<double>& sensor) {
  ForwardModel<double> canonical;
  ASSERT_EQ(canonicalise(sensor, canonical), Status::kOk);
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      EXPECT_NEAR(record.Ka[ka_index(i, j)], canonical.Ka(i, j), 30.0) << i << j;
    }
    EXPECT_NEAR(record.Da[i], canonical.Da(i), 30.0);
  }
}

TEST(Application, EmptyStorageAtPowerUpSelfCalibratesAndStores) {
  FirmwareRig rig;
  ASSERT_EQ(rig.boot(), Status::kOk);
  EXPECT_EQ(rig.app->state(), UnitState::kCollecting);
  rig.dwell(3.0);
  rig.follow_guidance();
  EXPECT_EQ(rig.app->state(), UnitState::kIdle) << to_string(rig.app->last_error());
  ASSERT_TRUE(rig.app->store().has_active())
      << to_string(rig.app->last_error()) << " poses " << rig.app->poses().size() << " seen "
      << rig.app->counters().poses << " samples " << rig.app->counters().samples;
  expect_calibration_of(rig.app->store().active(), rig.sensor);
  EXPECT_TRUE(rig.app->calibrated());
  EXPECT_EQ(rig.app->store().active().verdict, 0);
}

/// The temperature frames the unit sent, oldest first.
std::vector<protocol::TemperatureFrame> temperature_frames(const hal::CanLinkSpy& can) {
  std::vector<protocol::TemperatureFrame> out;
  for (const hal::CanFrame& frame : can.sent) {
    protocol::TemperatureFrame t;
    if (protocol::decode(protocol::to_protocol(frame), t) == protocol::DecodeError::kOk) {
      out.push_back(t);
    }
  }
  return out;
}

TEST(Application, ASelfCalibrationRecordsTheTemperatureRangeOfItsPoses) {
  FirmwareRig rig;
  rig.temperature_fitted = &rig.temperature;
  rig.temperature.millicelsius = 18000;
  rig.warming_mc_per_s = 100;  // 0.1 K/s while the poses are taken
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.dwell(3.0);
  rig.follow_guidance();
  ASSERT_TRUE(rig.app->store().has_active()) << to_string(rig.app->last_error());
  const CalibrationRecord& record = rig.app->store().active();
  ASSERT_TRUE(has_temperature(record));
  const float end_c = static_cast<float>(rig.temperature.millicelsius) * 1e-3f;
  // The first pose is taken after at least a second still, the last before the end.
  EXPECT_GT(record.temperature_min_c, 18.0f);
  EXPECT_LT(record.temperature_max_c, end_c + 1e-3f);
  EXPECT_GT(record.temperature_max_c, record.temperature_min_c + 0.5f)
      << "the poses span more than five seconds of warming";

  // Once a second the unit reports the reading against the record's range; the reading is
  // now past the range's top (still warming after the last pose).
  const std::vector<protocol::TemperatureFrame> sent = temperature_frames(rig.can);
  ASSERT_GE(sent.size(), 10u);
  const protocol::TemperatureFrame& first = sent.front();
  EXPECT_EQ(first.state, protocol::TemperatureState::kOk);
  EXPECT_NEAR(first.temperature_c, 18.0, 0.02);
  EXPECT_EQ(first.flags, 0) << "no calibration yet, so no range";
  rig.idle_ms(1500);
  const protocol::TemperatureFrame last = temperature_frames(rig.can).back();
  EXPECT_EQ(last.flags, protocol::kTemperatureRangeKnown | protocol::kTemperatureOutsideRange);
  EXPECT_NEAR(last.range_min_c, record.temperature_min_c, 0.006);
  EXPECT_NEAR(last.range_max_c, record.temperature_max_c, 0.006);
  // Back inside the range, and a failing sensor reported by name.
  rig.temperature.millicelsius =
      static_cast<std::int32_t>((record.temperature_min_c + record.temperature_max_c) * 500.0f);
  rig.idle_ms(1000);
  EXPECT_EQ(temperature_frames(rig.can).back().flags, protocol::kTemperatureRangeKnown);
  rig.temperature.status = hal::TemperatureStatus::kIoError;
  rig.idle_ms(1000);
  EXPECT_EQ(temperature_frames(rig.can).back().state, protocol::TemperatureState::kIoError);
  EXPECT_EQ(temperature_frames(rig.can).back().flags, protocol::kTemperatureRangeKnown);
}

TEST(Application, WithoutASensorNoTemperatureIsSentOrStored) {
  FirmwareRig rig;
  rig.boot_self_calibrated();
  EXPECT_FALSE(has_temperature(rig.app->store().active()));
  rig.idle_ms(2000);
  EXPECT_TRUE(temperature_frames(rig.can).empty());
  EXPECT_EQ(rig.temperature.reads, 0u);
}

TEST(Application, ValidStorageSelfChecksAndFlagsADriftedSensor) {
  FirmwareRig rig;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.dwell(3.0);
  rig.follow_guidance();
  ASSERT_TRUE(rig.app->store().has_active());

  // Power cycle, same sensor: the first static pose passes the check.
  ASSERT_EQ(rig.boot(), Status::kOk);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  rig.dwell(3.0);
  rig.turn_to({1, 0, 0});
  EXPECT_FALSE(rig.app->flags() & protocol::kFlagSuspect);

  // Power cycle with a sensor whose z scale drifted 3 %: flagged, not recalibrated.
  rig.sensor.Ka(2, 2) *= 1.03;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.turn_to({0, 0, 1});
  rig.dwell(3.0);
  rig.turn_to({1, 0, 0});
  EXPECT_TRUE(rig.app->flags() & protocol::kFlagSuspect);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
}

/// The canonical parameters of `sensor` with its scale diagonals drifting `ppm_per_k` from
/// 25 C, at `t_c`.
void drifted(const ForwardModel<double>& sensor, double ppm_per_k, double t_c, double (&value)[9]) {
  ForwardModel<double> canonical;
  ASSERT_EQ(canonicalise(sensor, canonical), Status::kOk);
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      value[ka_index(i, j)] =
          canonical.Ka(i, j) * (i == j ? 1.0 + ppm_per_k * 1e-6 * (t_c - 25.0) : 1.0);
    }
    value[kRecordKaEntries + i] = canonical.Da(i);
  }
}

/// A thermal model of `sensor` drifting `ppm_per_k` in scale, fitted at `temps`.
ThermalRecord thermal_model_of(const ForwardModel<double>& sensor, double ppm_per_k,
                               std::initializer_list<float> temps) {
  ThermalRecord r;
  for (float t : temps) {
    ThermalRecordPoint& p = r.points[r.count++];
    p.temperature_c = t;
    drifted(sensor, ppm_per_k, static_cast<double>(t), p.value);
    for (float& sigma : p.sigma) sigma = 1.0f;
  }
  EXPECT_EQ(refit_stored(r, 25.0), Status::kOk);
  return r;
}

/// The model a factory writes beside `factory` (its record): thermal_model_of at `temps`, the
/// point nearest the record's temperature being the record itself (a model applies only
/// while the active record is one of its points).
ThermalRecord factory_model_of(const CalibrationRecord& factory, const ForwardModel<double>& sensor,
                               double ppm_per_k, std::initializer_list<float> temps) {
  ThermalRecord r = thermal_model_of(sensor, ppm_per_k, temps);
  ThermalRecordPoint own;
  EXPECT_TRUE(point_of(factory, own));
  std::size_t nearest = 0;
  for (std::size_t i = 1; i < r.count; ++i) {
    if (std::abs(r.points[i].temperature_c - own.temperature_c) <
        std::abs(r.points[nearest].temperature_c - own.temperature_c)) {
      nearest = i;
    }
  }
  EXPECT_LT(std::abs(r.points[nearest].temperature_c - own.temperature_c), 1.0f);
  r.points[nearest] = own;
  EXPECT_EQ(refit_stored(r, 25.0), Status::kOk);
  EXPECT_TRUE(holds(r, factory));
  return r;
}

/// The sensor as the model says it is at `t_c`.
ForwardModel<double> sensor_at(const ForwardModel<double>& sensor, double ppm_per_k, double t_c) {
  double v[9];
  drifted(sensor, ppm_per_k, t_c, v);
  ForwardModel<double> f;
  f.Ka << v[0], v[1], v[2], 0, v[3], v[4], 0, 0, v[5];
  f.Da << v[6], v[7], v[8];
  return f;
}

/// Worst | |f| - g | of `app`'s applied calibration over the twelve poses of `sensor`, ug.
double worst_norm_error_ug(const Application<double>& app, const ForwardModel<double>& sensor) {
  double worst = 0;
  for (const Vec3<double>& g : twelve_position_schedule<double>()) {
    const Vec3<double> f = apply(app.active(), predict(sensor, Vec3<double>(g.normalized())));
    worst = std::max(worst, std::abs(f.norm() - 1.0) * 1e6);
  }
  return worst;
}

// A stored model (1000 ppm/K in scale, fitted from -10 to 60 C) is applied at the temperature
// read, clipped outside its range and said so; without a model the record is applied as it is.
TEST(Application, TheUnitAppliesTheModelAtTheTemperatureReadAndClipsOutsideItsRange) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  rig.temperature_fitted = &rig.temperature;
  rig.temperature.millicelsius = 25000;
  rig.boot_self_calibrated();  // the factory record, at 25 C
  {
    ThermalStore factory(&rig.thermal_storage);
    ASSERT_EQ(factory.load(), Status::kOk);
    ASSERT_EQ(factory.store(factory_model_of(rig.app->store().active(), rig.sensor, kDrift,
                                             {-10, 5, 25, 40, 60})),
              Status::kOk);
  }
  rig.thermal_fitted = &rig.thermal_storage;
  const ForwardModel<double> at_25 = rig.sensor;
  for (double t_c : {50.0, -5.0}) {
    rig.temperature.millicelsius = static_cast<std::int32_t>(t_c * 1000.0);
    ASSERT_EQ(rig.boot(), Status::kOk);
    EXPECT_EQ(rig.app->last_error(), Status::kOk) << to_string(rig.app->last_error());
    rig.idle_ms(1100);
    ASSERT_TRUE(rig.app->model_applied()) << t_c;
    EXPECT_FALSE(rig.app->model_outside());
    const ForwardModel<double> sensor = sensor_at(at_25, kDrift, t_c);
    // The model at T corrects the drifted sensor as the 25 C record corrected it at 25 C;
    // the record alone is 2.5 % off in scale.
    EXPECT_LT(worst_norm_error_ug(*rig.app, sensor), 100.0) << t_c;
    const protocol::TemperatureFrame frame = temperature_frames(rig.can).back();
    EXPECT_EQ(frame.flags, protocol::kTemperatureRangeKnown | protocol::kTemperatureModelApplied);
    EXPECT_NEAR(frame.range_min_c, -10.0, 0.006);
    EXPECT_NEAR(frame.range_max_c, 60.0, 0.006);
  }
  // At 75 C the model is clipped at 60 C and the unit says it is outside the range.
  rig.temperature.millicelsius = 75000;
  rig.idle_ms(1000);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_TRUE(rig.app->model_outside());
  EXPECT_LT(worst_norm_error_ug(*rig.app, sensor_at(at_25, kDrift, 60.0)), 100.0);
  EXPECT_EQ(temperature_frames(rig.can).back().flags, protocol::kTemperatureRangeKnown |
                                                          protocol::kTemperatureOutsideRange |
                                                          protocol::kTemperatureModelApplied);

  // Without a model area, the same unit applies its record as it is.
  rig.thermal_fitted = nullptr;
  rig.temperature.millicelsius = 50000;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.idle_ms(1100);
  EXPECT_FALSE(rig.app->model_applied());
  EXPECT_GT(worst_norm_error_ug(*rig.app, sensor_at(at_25, kDrift, 50.0)), 10000.0);
  EXPECT_LT(worst_norm_error_ug(*rig.app, at_25), 100.0);
}

// At 50 C a sensor drifting as its model says passes the power-up self-check (the record
// alone would call it suspect); a sensor that drifted away from its model is still flagged.
TEST(Application, TheSelfCheckComparesWithTheModelAtTheTemperatureRead) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  rig.temperature_fitted = &rig.temperature;
  rig.boot_self_calibrated();
  const ForwardModel<double> at_25 = rig.sensor;
  rig.sensor = sensor_at(at_25, kDrift, 50.0);
  rig.temperature.millicelsius = 50000;
  // No model: the 2.5 % drift is suspect.
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.first_pose_after_boot();
  EXPECT_TRUE(rig.app->flags() & protocol::kFlagSuspect);
  // With the model: it passes.
  {
    ThermalStore factory(&rig.thermal_storage);
    ASSERT_EQ(factory.load(), Status::kOk);
    ASSERT_EQ(
        factory.store(factory_model_of(rig.app->store().active(), at_25, kDrift, {0, 25, 60})),
        Status::kOk);
  }
  rig.thermal_fitted = &rig.thermal_storage;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.first_pose_after_boot();
  ASSERT_TRUE(rig.app->model_applied());
  EXPECT_FALSE(rig.app->flags() & protocol::kFlagSuspect);
  // The sensor's z scale moved 3 % away from what the model predicts: flagged.
  rig.sensor.Ka(2, 2) *= 1.03;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.first_pose_after_boot();
  EXPECT_TRUE(rig.app->flags() & protocol::kFlagSuspect);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
}

// A model area holding a hostile model (valid CRC, an order of 7) is refused by name at boot
// and the record is applied as it is.
TEST(Application, AHostileStoredModelIsRefusedByNameAndTheRecordApplied) {
  FirmwareRig rig;
  rig.temperature_fitted = &rig.temperature;
  rig.boot_self_calibrated();
  ThermalRecord hostile = thermal_model_of(rig.sensor, 1000.0, {0, 25, 60});
  hostile.model.order[4] = 7;
  hostile.write_counter = 1;
  std::uint8_t bytes[kThermalRecordSize];
  serialise(hostile, bytes);
  std::memcpy(rig.thermal_storage.slots[0].data(), bytes, kThermalRecordSize);
  rig.thermal_fitted = &rig.thermal_storage;
  rig.temperature.millicelsius = 50000;
  ASSERT_EQ(rig.boot(), Status::kOk);
  EXPECT_EQ(rig.app->last_error(), Status::kInvalidThermalModel);
  EXPECT_EQ(rig.app->thermal_store().last_fault(), ThermalFault::kOrder);
  rig.idle_ms(1100);
  EXPECT_FALSE(rig.app->model_applied());
  EXPECT_TRUE(rig.app->calibrated());
}

// A factory reset (authorised) erases the model with the records; refused, it erases nothing.
TEST(Application, AFactoryResetErasesTheModelTooAndOnlyWhenAuthorised) {
  FirmwareRig rig;
  rig.temperature_fitted = &rig.temperature;
  rig.boot_self_calibrated();
  {
    ThermalStore factory(&rig.thermal_storage);
    ASSERT_EQ(factory.load(), Status::kOk);
    ASSERT_EQ(
        factory.store(factory_model_of(rig.app->store().active(), rig.sensor, 1000.0, {0, 25, 60})),
        Status::kOk);
  }
  rig.thermal_fitted = &rig.thermal_storage;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.idle_ms(1100);
  ASSERT_TRUE(rig.app->model_applied());
  EXPECT_EQ(rig.command(Opcode::kFactoryReset)->code, AckCode::kNotAuthorised);
  EXPECT_TRUE(rig.app->thermal_store().has_active());
  rig.idle_ms(1100);  // the back-off after the refusal
  rig.io.interlock = true;
  const std::size_t mark = rig.can.sent.size();
  // The records' erase, then the model's: the ack waits for the second to end.
  protocol::CommandFrame reset_command;
  reset_command.opcode = Opcode::kFactoryReset;
  rig.deliver(protocol::encode(reset_command, kNode));
  rig.app->poll();
  EXPECT_FALSE(rig.ack_since(mark).has_value());
  rig.idle_ms(2);
  std::optional<protocol::AckFrame> reset;
  for (std::size_t i = mark; i < rig.can.sent.size(); ++i) {
    protocol::AckFrame ack;
    if (protocol::decode(rig.sent_frame(i), ack) == protocol::DecodeError::kOk) reset = ack;
  }
  ASSERT_TRUE(reset);
  EXPECT_EQ(reset->opcode, Opcode::kFactoryReset);
  EXPECT_EQ(reset->code, AckCode::kOk);
  rig.io.interlock = false;
  EXPECT_FALSE(rig.app->thermal_store().has_active());
  EXPECT_FALSE(rig.app->calibrated());
  ThermalStore after(&rig.thermal_storage);
  ASSERT_EQ(after.load(), Status::kOk);
  EXPECT_FALSE(after.has_active());
}

/// A unit self-calibrated at 25 C (the factory record) with a stored model fitted at `temps`
/// of its sensor drifting `ppm_per_k`, booted again with the model.
void factory_unit_with_model(FirmwareRig& rig, double ppm_per_k,
                             std::initializer_list<float> temps) {
  rig.temperature_fitted = &rig.temperature;
  rig.temperature.millicelsius = 25000;
  rig.boot_self_calibrated();
  ThermalStore factory(&rig.thermal_storage);
  ASSERT_EQ(factory.load(), Status::kOk);
  ASSERT_EQ(
      factory.store(factory_model_of(rig.app->store().active(), rig.sensor, ppm_per_k, temps)),
      Status::kOk);
  rig.thermal_fitted = &rig.thermal_storage;
}

/// factory_unit_with_model() at 10, 25 and 40 C, then the unit in the cold: its sensor as it
/// drifts to 0 C, the temperature read there, booted again.
void factory_unit_booted_at_0c(FirmwareRig& rig, double ppm_per_k) {
  factory_unit_with_model(rig, ppm_per_k, {10, 25, 40});
  rig.sensor = sensor_at(rig.sensor, ppm_per_k, 0.0);
  rig.temperature.millicelsius = 0;
  ASSERT_EQ(rig.boot(), Status::kOk);
}

// A power-up self-calibration in the cold, beyond the model's 10..40 C, extends the model to
// 0 C and keeps the factory record; the output is good at 0 C and at 25 C as before.
TEST(Application, ASelfCalibrationBeyondTheModelsRangeExtendsItAndKeepsTheFactoryRecord) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  factory_unit_with_model(rig, kDrift, {10, 25, 40});
  const ForwardModel<double> at_25 = rig.sensor;
  const CalibrationRecord factory = rig.app->store().active();
  rig.sensor = sensor_at(at_25, kDrift, 0.0);
  rig.temperature.millicelsius = 0;
  rig.io.strap = true;  // calibrate at power-up
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.io.strap = false;
  ASSERT_EQ(rig.app->state(), UnitState::kCollecting);
  rig.dwell(3.0);
  rig.follow_guidance();
  for (int k = 0; k < kStoringPolls && rig.app->state() == UnitState::kStoring; ++k) rig.idle_ms(1);
  ASSERT_EQ(rig.app->state(), UnitState::kIdle) << to_string(rig.app->last_error());
  // The factory record stands; the model holds the new point and reaches 0 C now.
  EXPECT_EQ(rig.app->store().active().write_counter, factory.write_counter);
  EXPECT_EQ(rig.app->store().active().Ka[0], factory.Ka[0]);
  const ThermalActive& model = rig.app->thermal_store().active();
  EXPECT_EQ(model.write_counter, 2u);
  EXPECT_EQ(model.count, 4);
  EXPECT_EQ(model.model.min_c, 0.0);
  EXPECT_EQ(model.model.max_c, 40.0);
  EXPECT_EQ(model.model.order[0], 1) << "the scale drift stays linear";
  // The unit said so on the bus: the new range, the points, the orders, the record kept.
  std::optional<protocol::ThermalModelFrame> said;
  for (const hal::CanFrame& frame : rig.can.sent) {
    protocol::ThermalModelFrame m;
    if (protocol::decode(protocol::to_protocol(frame), m) == protocol::DecodeError::kOk) said = m;
  }
  ASSERT_TRUE(said);
  EXPECT_EQ(said->change, protocol::ModelChange::kExtended);
  EXPECT_TRUE(said->record_kept);
  EXPECT_EQ(said->min_c, 0.0);
  EXPECT_EQ(said->max_c, 40.0);
  EXPECT_EQ(said->points, 4);
  for (int p = 0; p < 9; ++p) EXPECT_EQ(said->order[p], model.model.order[p]) << p;
  rig.idle_ms(1100);
  ASSERT_TRUE(rig.app->model_applied());
  EXPECT_FALSE(rig.app->model_outside());
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 100.0);
  // Back at 25 C after a power cycle: as good as before the cold calibration.
  rig.sensor = at_25;
  rig.temperature.millicelsius = 25000;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.idle_ms(1100);
  EXPECT_LT(worst_norm_error_ug(*rig.app, at_25), 100.0);
  EXPECT_EQ(rig.app->thermal_store().active().model.min_c, 0.0);
}

// A CAN-triggered calibration at 0 C changes the model only when its commit is authorised:
// refused, neither the record nor the model moves; authorised, both do (the record replaced,
// the model extended to 0 C).
TEST(Application, AModelChangeIsAuthorisedExactlyAsACommit) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  factory_unit_booted_at_0c(rig, kDrift);
  rig.recalibrate_to_pending();
  rig.idle_ms(1100);  // the back-off window of any earlier refusal is over
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kNotAuthorised);
  EXPECT_EQ(rig.app->thermal_store().active().write_counter, 1u);
  EXPECT_EQ(rig.app->thermal_store().active().model.min_c, 10.0);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  // A challenge taken now is bound to the model as well as the record.
  rig.idle_ms(1100);
  const auto ack = rig.authorised(Opcode::kCommit);
  ASSERT_TRUE(ack);
  for (int k = 0; k < kStoringPolls && rig.app->state() == UnitState::kStoring; ++k) rig.idle_ms(1);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  EXPECT_EQ(rig.app->thermal_store().active().write_counter, 2u);
  EXPECT_EQ(rig.app->thermal_store().active().model.min_c, 0.0);
  EXPECT_EQ(rig.app->thermal_store().active().count, 4);
}

// A commit that changes the model fits it a step a poll before anything is written: the
// stored model is, bit for bit, what the one-shot extend() of the stored record gives.
TEST(Application, ACommitsSteppedRefitStoresTheModelTheOneShotFitGives) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  factory_unit_booted_at_0c(rig, kDrift);
  ThermalRecord expected;
  ASSERT_EQ(rig.app->thermal_store().active_record(expected), Status::kOk);
  rig.recalibrate_to_pending();
  rig.idle_ms(1100);
  const int model_writes = rig.thermal_storage.writes;
  const auto ack = rig.authorised(Opcode::kCommit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kOk);
  // Four points: 4 scanned, then per parameter its variance and, per order tried, the
  // points summed, the solve and the points left out in turn; the check and its end.
  EXPECT_GT(rig.refit_polls, 9 * (1 + 4 + 1 + 4)) << "the fit took many polls";
  EXPECT_EQ(rig.thermal_storage.writes, model_writes + 1);
  // The one-shot fit of the stored model with the calibration committed (now the record).
  ThermalRecordPoint point;
  ASSERT_TRUE(point_of(rig.app->store().active(), point));
  ASSERT_EQ(extend(expected, point), Status::kOk);
  ThermalRecord stored;
  ASSERT_EQ(rig.app->thermal_store().active_record(stored), Status::kOk);
  EXPECT_EQ(stored.write_counter, expected.write_counter + 1);
  EXPECT_EQ(stored.count, 4);
  stored.write_counter = expected.write_counter;
  std::uint8_t a[kThermalRecordSize], b[kThermalRecordSize];
  serialise(stored, a);
  serialise(expected, b);
  EXPECT_EQ(std::memcmp(a, b, kThermalRecordSize), 0) << "bit for bit";
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
}

// An authorised abort while a commit's model fit runs writes nothing: record and model stay
// as stored, the commit is refused, the result discarded; an unauthorised one is refused.
TEST(Application, AnAbortDuringTheModelFitWritesNothing) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  factory_unit_booted_at_0c(rig, kDrift);
  rig.recalibrate_to_pending();
  const auto records = rig.storage.slots;
  const auto models = rig.thermal_storage.slots;
  const int record_writes = rig.storage.writes;
  const int model_writes = rig.thermal_storage.writes;
  rig.io.interlock = true;
  protocol::CommandFrame c;
  c.opcode = Opcode::kCommit;
  c.tag = 0x42;
  rig.deliver(protocol::encode(c, kNode));
  rig.app->poll();  // the commit: its fit begins
  for (int k = 0; k < 20; ++k) rig.app->poll();
  rig.io.interlock = false;
  ASSERT_TRUE(rig.app->thermal_store().refitting());
  EXPECT_EQ(rig.app->state(), UnitState::kStoring);
  // The abort is read by a poll that steps no work (raw_command() would poll the fit through).
  const auto abort_now = [&] {
    protocol::CommandFrame a;
    a.opcode = Opcode::kAbort;
    const std::size_t from = rig.can.sent.size();
    rig.deliver(protocol::encode(a, kNode));
    rig.app->poll();
    rig.app->poll();
    return rig.ack_since(from);
  };
  const auto refused = abort_now();
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->code, AckCode::kNotAuthorised);
  ASSERT_TRUE(rig.app->thermal_store().refitting());
  const std::size_t mark = rig.can.sent.size();
  rig.io.interlock = true;
  const auto abort_ack = abort_now();
  rig.io.interlock = false;
  ASSERT_TRUE(abort_ack);
  bool commit_refused = false;
  for (std::size_t i = mark; i < rig.can.sent.size(); ++i) {
    protocol::AckFrame ack;
    if (protocol::decode(rig.sent_frame(i), ack) != protocol::DecodeError::kOk) continue;
    if (ack.opcode == Opcode::kCommit && ack.tag == 0x42) {
      commit_refused = ack.code == AckCode::kBadState;
    }
    if (ack.opcode == Opcode::kAbort) {
      EXPECT_EQ(ack.code, AckCode::kOk);
    }
  }
  EXPECT_TRUE(commit_refused) << "the commit waiting for the fit is answered, refused";
  EXPECT_FALSE(rig.app->thermal_store().refitting());
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_FALSE(rig.app->flags() & protocol::kFlagResultPending);
  rig.idle_ms(100);
  EXPECT_EQ(rig.storage.writes, record_writes);
  EXPECT_EQ(rig.thermal_storage.writes, model_writes);
  EXPECT_EQ(rig.storage.slots, records);
  EXPECT_EQ(rig.thermal_storage.slots, models);
  EXPECT_EQ(rig.app->thermal_store().active().write_counter, 1u);
  ThermalRecord kept;
  EXPECT_EQ(rig.app->thermal_store().active_record(kept), Status::kOk)
      << "the store's copy of the active record is back";
  EXPECT_EQ(kept.count, 3);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
}

// A torn model write during a commit keeps the model and the record as they were, and the
// result still awaits its commit.
TEST(Application, ATornModelWriteKeepsTheModelTheRecordAndTheResult) {
  FirmwareRig rig;
  factory_unit_with_model(rig, 1000.0, {10, 25, 40});
  rig.sensor = sensor_at(rig.sensor, 1000.0, 0.0);
  rig.temperature.millicelsius = 0;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.recalibrate_to_pending();
  rig.thermal_storage.tear_at = 300;
  rig.io.interlock = true;
  const auto ack = rig.command(Opcode::kCommit);
  rig.io.interlock = false;
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kStorageError);
  EXPECT_EQ(rig.app->state(), UnitState::kAwaitingCommit);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  ThermalStore after(&rig.thermal_storage);
  ASSERT_EQ(after.load(), Status::kOk);
  EXPECT_EQ(after.active().write_counter, 1u);
  EXPECT_EQ(after.active().model.min_c, 10.0);
}

// In use at 0 C, below a model fitted from 10 to 40 C: the chance poses give a candidate
// that beats the clipped model on held-out poses; its authorised commit fills the model to
// 0 C (records and model both written, the refused commit writing neither).
TEST(Application, AnInUseCandidateAtANewTemperatureFillsTheModelWhenCommitted) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  factory_unit_with_model(rig, kDrift, {10, 25, 40});
  rig.sensor = sensor_at(rig.sensor, kDrift, 0.0);
  rig.temperature.millicelsius = 0;
  rig.config.in_use = true;
  rig.config.in_use_auto_commit = true;
  rig.config.in_use_holdout = 3;
  ASSERT_EQ(rig.boot(), Status::kOk);
  ASSERT_EQ(rig.app->state(), UnitState::kIdle);
  rig.offer_schedule_until_candidate();
  ASSERT_TRUE(rig.app->flags() & protocol::kFlagCandidateReady);
  ASSERT_TRUE(rig.app->model_outside()) << "0 C is below the model's range";
  rig.offer_held_out_poses();
  ASSERT_TRUE(rig.app->flags() & protocol::kFlagCandidateReady);
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kNotAuthorised);
  EXPECT_EQ(rig.app->thermal_store().active().write_counter, 1u);
  rig.clock.advance_ms(1100);
  const auto ack = rig.authorised(Opcode::kCommit);
  for (int k = 0; k < kStoringPolls && rig.app->state() == UnitState::kStoring; ++k) rig.idle_ms(1);
  ASSERT_TRUE(ack);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  EXPECT_EQ(rig.app->thermal_store().active().write_counter, 2u);
  EXPECT_EQ(rig.app->thermal_store().active().model.min_c, 0.0);
  rig.idle_ms(1100);
  EXPECT_FALSE(rig.app->model_outside());
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 200.0);
}

/// The thermal model frames (0x61) the unit sent from `mark` on, oldest first.
std::vector<protocol::ThermalModelFrame> model_frames(const hal::CanLinkSpy& can,
                                                      std::size_t mark = 0) {
  std::vector<protocol::ThermalModelFrame> out;
  for (std::size_t i = mark; i < can.sent.size(); ++i) {
    protocol::ThermalModelFrame m;
    if (protocol::decode(protocol::to_protocol(can.sent[i]), m) == protocol::DecodeError::kOk) {
      out.push_back(m);
    }
  }
  return out;
}

/// True when neither slot of the model area was ever written (every byte erased).
bool model_area_blank(const hal::SizedStorageFake<2048>& area) {
  for (const auto& slot : area.slots) {
    for (std::uint8_t b : slot) {
      if (b != 0xFF) return false;
    }
  }
  return true;
}

/// Polls until a running write has ended.
void until_stored(FirmwareRig& rig) {
  for (int k = 0; k < kStoringPolls && rig.app->state() == UnitState::kStoring; ++k) rig.idle_ms(1);
}

/// A unit self-calibrated at 25 C (sensor fitted, no model area then: every unit in the
/// field), now booted with a model area at `t_c` with its sensor drifted `ppm_per_k` there.
void field_unit_at(FirmwareRig& rig, double ppm_per_k, double t_c) {
  rig.temperature_fitted = &rig.temperature;
  rig.temperature.millicelsius = 25000;
  rig.boot_self_calibrated();
  rig.thermal_fitted = &rig.thermal_storage;
  rig.sensor = sensor_at(rig.sensor, ppm_per_k, t_c);
  rig.temperature.millicelsius = static_cast<std::int32_t>(t_c * 1000.0);
  ASSERT_EQ(rig.boot(), Status::kOk);
  ASSERT_FALSE(rig.app->thermal_store().has_active());
}

// Power-up on blank storage, with a sensor and a model area: the self-calibration's
// auto-commit writes the unit's first model, of that one calibration (order 0, its
// temperature as Tref and range), and says so; the model applied is the record.
TEST(Application, APowerUpSelfCalibrationWritesTheUnitsFirstModel) {
  FirmwareRig rig;
  rig.temperature_fitted = &rig.temperature;
  rig.temperature.millicelsius = 25000;
  rig.thermal_fitted = &rig.thermal_storage;
  rig.boot_self_calibrated();
  until_stored(rig);
  ASSERT_EQ(rig.app->state(), UnitState::kIdle) << to_string(rig.app->last_error());
  const CalibrationRecord record = rig.app->store().active();
  ASSERT_TRUE(has_temperature(record));
  ASSERT_TRUE(rig.app->thermal_store().has_active());
  ThermalRecord model;
  ASSERT_EQ(rig.app->thermal_store().active_record(model), Status::kOk);
  EXPECT_EQ(model.write_counter, 1u);
  EXPECT_EQ(model.count, 1);
  EXPECT_NEAR(model.model.min_c, 25.0, 1e-4);
  EXPECT_EQ(model.model.max_c, model.model.min_c);
  EXPECT_EQ(model.model.reference_c, model.model.min_c);
  for (int p = 0; p < 9; ++p) EXPECT_EQ(model.model.order[p], 0) << p;
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(model.points[0].value[k], record.Ka[k]) << k;
    EXPECT_NEAR(model.model.coefficient[k][0], record.Ka[k], 1e-9 * std::abs(record.Ka[k]) + 1e-9);
  }
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(model.points[0].value[kRecordKaEntries + a], record.Da[a]) << a;
  }
  const auto said = model_frames(rig.can);
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0].change, protocol::ModelChange::kCreated);
  EXPECT_EQ(said[0].points, 1);
  EXPECT_FALSE(said[0].record_kept);
  EXPECT_NEAR(said[0].min_c, 25.0, 0.006);
  EXPECT_NEAR(said[0].max_c, 25.0, 0.006);
  rig.idle_ms(1100);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 100.0);
  // It survives a power cycle.
  ASSERT_EQ(rig.boot(), Status::kOk);
  EXPECT_EQ(rig.app->thermal_store().active().write_counter, 1u);
}

// A unit in the field (a 25 C record, no model) recalibrated over CAN at 0 C: refused, an
// auto-commit start and a commit write nothing; authorised, the commit writes a first model
// of both records (0 and 25 C, a slope in each scale), so the output is right at 0 C and
// still at 25 C, where the new record alone is 2.5 % off.
TEST(Application, AnAuthorisedGuidedCommitWritesAFirstModelOfBothRecords) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  field_unit_at(rig, kDrift, 0.0);
  const ForwardModel<double> at_0 = rig.sensor;
  const ForwardModel<double> at_25 = sim::table2_truth();  // the rig's sensor at 25 C
  EXPECT_EQ(rig.command(Opcode::kStartCalibration, protocol::kStartAutoCommit)->code,
            AckCode::kNotAuthorised);
  rig.recalibrate_to_pending();
  rig.idle_ms(1100);
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kNotAuthorised);
  EXPECT_TRUE(model_area_blank(rig.thermal_storage));
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  rig.idle_ms(1100);
  const auto ack = rig.authorised(Opcode::kCommit);
  until_stored(rig);
  ASSERT_TRUE(ack);
  ASSERT_EQ(rig.app->state(), UnitState::kIdle) << to_string(rig.app->last_error());
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  ASSERT_TRUE(rig.app->thermal_store().has_active());
  ThermalRecord model;
  ASSERT_EQ(rig.app->thermal_store().active_record(model), Status::kOk);
  EXPECT_EQ(model.write_counter, 1u);
  EXPECT_EQ(model.count, 2);
  EXPECT_EQ(model.model.min_c, 0.0);
  EXPECT_NEAR(model.model.max_c, 25.0, 1e-4);
  EXPECT_EQ(model.model.reference_c, 0.0) << "Tref: the committed calibration's temperature";
  for (int k : {0, 3, 5}) EXPECT_EQ(model.model.order[k], 1) << "scale " << k;
  const auto said = model_frames(rig.can);
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0].change, protocol::ModelChange::kCreated);
  EXPECT_EQ(said[0].points, 2);
  rig.idle_ms(1100);
  ASSERT_TRUE(rig.app->model_applied());
  EXPECT_LT(worst_norm_error_ug(*rig.app, at_0), 200.0);
  // At 25 C after a power cycle: the previous record's point, not the new record.
  rig.sensor = at_25;
  rig.temperature.millicelsius = 25000;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.idle_ms(1100);
  ASSERT_TRUE(rig.app->model_applied());
  EXPECT_LT(worst_norm_error_ug(*rig.app, at_25), 200.0);
  rig.thermal_fitted = nullptr;  // the new record alone
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.idle_ms(1100);
  EXPECT_GT(worst_norm_error_ug(*rig.app, at_25), 10000.0);
}

// In use at 0 C on a field unit: the winning candidate's refused commit writes no model; its
// authorised commit writes the first one, of the candidate and the 25 C record.
TEST(Application, ACommittedInUseCandidateWritesTheFirstModel) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  field_unit_at(rig, kDrift, 0.0);
  rig.config.in_use = true;
  rig.config.in_use_auto_commit = true;  // counts from the bus: it still waits for a commit
  rig.config.in_use_holdout = 3;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.offer_schedule_until_candidate();
  rig.offer_held_out_poses();
  ASSERT_TRUE(rig.app->flags() & protocol::kFlagCandidateReady);
  EXPECT_TRUE(model_area_blank(rig.thermal_storage)) << "no interlock: no commit by itself";
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kNotAuthorised);
  EXPECT_TRUE(model_area_blank(rig.thermal_storage));
  rig.clock.advance_ms(1100);
  const auto ack = rig.authorised(Opcode::kCommit);
  until_stored(rig);
  ASSERT_TRUE(ack);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  ASSERT_TRUE(rig.app->thermal_store().has_active());
  EXPECT_EQ(rig.app->thermal_store().active().count, 2);
  EXPECT_EQ(rig.app->thermal_store().active().model.min_c, 0.0);
  EXPECT_NEAR(rig.app->thermal_store().active().model.max_c, 25.0, 1e-4);
  ASSERT_FALSE(model_frames(rig.can).empty());
  EXPECT_EQ(model_frames(rig.can).back().change, protocol::ModelChange::kCreated);
  rig.idle_ms(1100);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 200.0);
}

// A power-up self-calibration at 0 C (the strap) on a field unit: no model to extend, so the
// record is replaced and the first model holds the 0 C and the 25 C records.
TEST(Application, AStrapSelfCalibrationOnAFieldUnitWritesAFirstModelOfBothRecords) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  field_unit_at(rig, kDrift, 0.0);
  rig.io.strap = true;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.io.strap = false;
  rig.dwell(3.0);
  rig.follow_guidance();
  until_stored(rig);
  ASSERT_EQ(rig.app->state(), UnitState::kIdle) << to_string(rig.app->last_error());
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  ASSERT_TRUE(rig.app->thermal_store().has_active());
  EXPECT_EQ(rig.app->thermal_store().active().count, 2);
  ASSERT_EQ(model_frames(rig.can).size(), 1u);
  EXPECT_EQ(model_frames(rig.can)[0].change, protocol::ModelChange::kCreated);
  EXPECT_FALSE(model_frames(rig.can)[0].record_kept);
}

// A record without a temperature range (no sensor when it was made; a version-1 record
// loads the same) cannot be a point: the first model holds the new calibration alone. The
// revert of that commit takes the model's only point out, so the model is erased and the
// old record applies as it is.
TEST(Application, ARecordWithoutTemperatureIsNoPointAndItsRevertErasesTheModel) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  rig.boot_self_calibrated();  // no sensor
  ASSERT_FALSE(has_temperature(rig.app->store().active()));
  const ForwardModel<double> at_25 = rig.sensor;
  rig.temperature_fitted = &rig.temperature;
  rig.thermal_fitted = &rig.thermal_storage;
  rig.sensor = sensor_at(at_25, kDrift, 0.0);
  rig.temperature.millicelsius = 0;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.recalibrate_to_pending();
  rig.io.interlock = true;
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kOk);
  until_stored(rig);
  rig.io.interlock = false;
  ASSERT_TRUE(rig.app->thermal_store().has_active());
  EXPECT_EQ(rig.app->thermal_store().active().count, 1);
  EXPECT_EQ(rig.app->thermal_store().active().model.max_c, 0.0);
  rig.idle_ms(1100);
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 200.0);

  const std::size_t mark = rig.can.sent.size();
  rig.io.interlock = true;
  rig.command(Opcode::kRevert);
  until_stored(rig);
  rig.io.interlock = false;
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_FALSE(rig.app->thermal_store().has_active());
  const auto said = model_frames(rig.can, mark);
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0].change, protocol::ModelChange::kErased);
  EXPECT_EQ(rig.app->store().active().write_counter, 3u);
  EXPECT_FALSE(has_temperature(rig.app->store().active()));
  rig.idle_ms(1100);
  EXPECT_FALSE(rig.app->model_applied());
  EXPECT_LT(worst_norm_error_ug(*rig.app, at_25), 200.0) << "the first record, as it is";
  ThermalStore after(&rig.thermal_storage);
  ASSERT_EQ(after.load(), Status::kOk);
  EXPECT_FALSE(after.has_active());
}

// Power lost while the first model is written: nothing changed, the result still awaits its
// commit. Lost after the model, during the record: the new calibration is applied through
// the model, before and after a power cycle; the commit's retry then stores the record.
TEST(Application, APowerLossAroundTheFirstModelNeverLosesTheCalibration) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  field_unit_at(rig, kDrift, 0.0);
  rig.recalibrate_to_pending();
  rig.io.interlock = true;
  rig.thermal_storage.tear_at = 300;
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kStorageError);
  EXPECT_EQ(rig.app->state(), UnitState::kAwaitingCommit);
  EXPECT_FALSE(rig.app->thermal_store().has_active());
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  EXPECT_EQ(rig.storage.writes, 1) << "the record is written after the model only";

  rig.storage.tear_at = 60;
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kStorageError);
  EXPECT_EQ(rig.app->state(), UnitState::kAwaitingCommit);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  ASSERT_TRUE(rig.app->thermal_store().has_active());
  EXPECT_EQ(rig.app->thermal_store().active().count, 2);
  rig.idle_ms(1100);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 200.0);
  const std::uint32_t model_counter = rig.app->thermal_store().active().write_counter;
  rig.io.interlock = false;

  ASSERT_EQ(rig.boot(), Status::kOk);  // power cycle: the result is gone, the model stays
  rig.idle_ms(1100);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 200.0);
  EXPECT_EQ(rig.app->thermal_store().active().write_counter, model_counter);
}

/// field_unit_at, then an authorised guided commit at `t_c`: the record at `t_c` active, the
/// 25 C one previous, the first model of both.
void field_unit_committed_at(FirmwareRig& rig, double ppm_per_k, double t_c) {
  field_unit_at(rig, ppm_per_k, t_c);
  rig.recalibrate_to_pending();
  rig.io.interlock = true;
  ASSERT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kOk);
  until_stored(rig);
  rig.io.interlock = false;
  ASSERT_EQ(rig.app->store().active().write_counter, 2u);
  ASSERT_EQ(rig.app->thermal_store().active().count, 2);
  rig.idle_ms(1100);
}

// A revert with a model applied changes the output: the reverted 0 C calibration leaves the
// model, so at 0 C the unit applies the 25 C record again (its only point). Refused, it
// writes nothing.
TEST(Application, ARevertTakesTheRevertedCalibrationOutOfTheModelOnlyWhenAuthorised) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  field_unit_committed_at(rig, kDrift, 0.0);
  const ForwardModel<double> at_0 = rig.sensor;
  const CalibrationRecord first = rig.app->store().previous();
  ASSERT_LT(worst_norm_error_ug(*rig.app, at_0), 200.0);

  EXPECT_EQ(rig.command(Opcode::kRevert)->code, AckCode::kNotAuthorised);
  EXPECT_EQ(rig.app->thermal_store().active().write_counter, 1u);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  rig.idle_ms(1100);
  const std::size_t mark = rig.can.sent.size();
  const auto ack = rig.authorised(Opcode::kRevert);
  until_stored(rig);
  ASSERT_TRUE(ack);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_EQ(rig.app->store().active().write_counter, 3u);
  EXPECT_EQ(rig.app->store().active().Ka[0], first.Ka[0]);
  ThermalRecord model;
  ASSERT_EQ(rig.app->thermal_store().active_record(model), Status::kOk);
  EXPECT_EQ(model.write_counter, 2u) << "written anew, not rolled back";
  EXPECT_EQ(model.count, 1);
  EXPECT_NEAR(model.model.min_c, 25.0, 1e-4);
  EXPECT_EQ(model.model.max_c, model.model.min_c);
  EXPECT_EQ(model.points[0].value[0], first.Ka[0]);
  const auto said = model_frames(rig.can, mark);
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0].change, protocol::ModelChange::kReverted);
  EXPECT_EQ(said[0].points, 1);
  rig.idle_ms(1100);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_GT(worst_norm_error_ug(*rig.app, at_0), 10000.0) << "the 25 C record at 0 C";
  EXPECT_LT(worst_norm_error_ug(*rig.app, sim::table2_truth()), 200.0);
}

// A revert cannot roll back past something else: after a commit at 0 C, a power-up
// self-calibration at 50 C extended the model only (record kept); reverting the 0 C commit
// takes its point out and puts the factory record's back, and the 50 C point stays.
TEST(Application, ARevertKeepsTheModelsLaterExtension) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  factory_unit_with_model(rig, kDrift, {10, 25, 40});
  const ForwardModel<double> at_25 = rig.sensor;
  const CalibrationRecord factory = rig.app->store().active();
  rig.sensor = sensor_at(at_25, kDrift, 0.0);
  rig.temperature.millicelsius = 0;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.recalibrate_to_pending();
  rig.io.interlock = true;
  ASSERT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kOk);
  until_stored(rig);
  rig.io.interlock = false;
  ASSERT_EQ(rig.app->thermal_store().active().count, 4);

  rig.sensor = sensor_at(at_25, kDrift, 50.0);
  rig.temperature.millicelsius = 50000;
  rig.io.strap = true;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.io.strap = false;
  rig.dwell(3.0);
  rig.follow_guidance();
  until_stored(rig);
  ASSERT_NEAR(rig.app->thermal_store().active().model.max_c, 50.0, 1e-4);
  ASSERT_EQ(rig.app->thermal_store().active().write_counter, 3u);
  ASSERT_EQ(rig.app->store().active().write_counter, 2u) << "the extension kept the record";

  rig.io.interlock = true;
  rig.command(Opcode::kRevert);
  until_stored(rig);
  rig.io.interlock = false;
  EXPECT_EQ(rig.app->store().active().Ka[0], factory.Ka[0]);
  ThermalRecord model;
  ASSERT_EQ(rig.app->thermal_store().active_record(model), Status::kOk);
  EXPECT_EQ(model.write_counter, 4u);
  EXPECT_EQ(model.count, 4);
  EXPECT_EQ(model.model.min_c, 10.0) << "the 0 C calibration left";
  EXPECT_NEAR(model.model.max_c, 50.0, 1e-4) << "the 50 C extension stays";
  bool factory_point = false;
  for (std::size_t i = 0; i < model.count; ++i) {
    factory_point = factory_point || (std::abs(model.points[i].temperature_c - 25.0f) < 1e-4f &&
                                      model.points[i].value[0] == factory.Ka[0]);
  }
  EXPECT_TRUE(factory_point) << "the factory record replaced the 25 C point";
  rig.idle_ms(1100);
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 200.0) << "still right at 50 C";
}

// Power lost during a revert's model write: model and records as they were. Lost after it,
// during the record's revert: the record reverted to is the one left active (the torn slot
// was the reverted one), consistent with the model written, before and after a power cycle.
TEST(Application, APowerLossDuringARevertLeavesModelAndRecordConsistent) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  field_unit_committed_at(rig, kDrift, 0.0);
  const CalibrationRecord first = rig.app->store().previous();
  rig.io.interlock = true;
  rig.thermal_storage.tear_at = 300;
  EXPECT_EQ(rig.command(Opcode::kRevert)->code, AckCode::kStorageError);
  EXPECT_EQ(rig.app->thermal_store().active().write_counter, 1u);
  EXPECT_EQ(rig.app->thermal_store().active().count, 2);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  rig.idle_ms(1100);
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 200.0) << "the 0 C calibration";

  rig.storage.tear_at = 60;
  EXPECT_EQ(rig.command(Opcode::kRevert)->code, AckCode::kStorageError);
  rig.io.interlock = false;
  EXPECT_EQ(rig.app->thermal_store().active().count, 1);
  ASSERT_TRUE(rig.app->store().has_active());
  EXPECT_EQ(rig.app->store().active().Ka[0], first.Ka[0]);
  rig.idle_ms(1100);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_GT(worst_norm_error_ug(*rig.app, rig.sensor), 10000.0) << "the 25 C record at 0 C";
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.idle_ms(1100);
  EXPECT_EQ(rig.app->store().active().Ka[0], first.Ka[0]);
  EXPECT_EQ(rig.app->thermal_store().active().count, 1);
  ThermalRecord model;
  ASSERT_EQ(rig.app->thermal_store().active_record(model), Status::kOk);
  EXPECT_EQ(model.points[0].value[0], first.Ka[0]);
}

/// A recalibration (guided, at the rig's temperature) whose sensor fails while it runs, so
/// that its record carries no temperature range, left awaiting its commit; the sensor reads
/// again after.
void recalibrate_without_temperature(FirmwareRig& rig) {
  rig.temperature.status = hal::TemperatureStatus::kIoError;
  rig.idle_ms(1100);
  rig.recalibrate_to_pending();
  rig.temperature.status = hal::TemperatureStatus::kOk;
  rig.idle_ms(1100);
}

/// Commits what awaits a commit under the interlock; the ack's code.
AckCode commit_under_interlock(FirmwareRig& rig) {
  rig.io.interlock = true;
  const auto ack = rig.command(Opcode::kCommit);
  until_stored(rig);
  rig.io.interlock = false;
  return ack ? ack->code : AckCode::kUnknownCommand;
}

// Over a stored model (10, 25, 40 C, the factory record its 25 C point), a calibration of an
// aged sensor committed without a temperature range is no point of the model: the model is
// set aside (not written, not applied over the new record) and the temperature frame says
// so, before and after a power cycle. Refused, the commit changes nothing. The revert makes
// the factory record, a point, active again: the model applies again, still not written.
TEST(Application, ACommitWithoutTemperatureSetsTheModelAsideAndTheNewRecordApplies) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  factory_unit_with_model(rig, kDrift, {10, 25, 40});
  const ForwardModel<double> factory_sensor = rig.sensor;
  const CalibrationRecord factory = rig.app->store().active();
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.idle_ms(1100);
  ASSERT_TRUE(rig.app->model_applied());
  ASSERT_FALSE(rig.app->model_aside());
  const auto model_bytes = rig.thermal_storage.slots;
  rig.sensor.Ka(0, 0) *= 1.01;  // aged: 1 % in x scale, which no model point knows
  const ForwardModel<double> aged = rig.sensor;
  recalibrate_without_temperature(rig);

  rig.idle_ms(1100);
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kNotAuthorised);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  EXPECT_EQ(rig.thermal_storage.slots, model_bytes);
  rig.idle_ms(1100);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_GT(worst_norm_error_ug(*rig.app, aged), 5000.0) << "the model's 25 C point, still";

  const std::size_t mark = rig.can.sent.size();
  ASSERT_EQ(commit_under_interlock(rig), AckCode::kOk);
  ASSERT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  EXPECT_FALSE(has_temperature(rig.app->store().active()));
  EXPECT_EQ(rig.thermal_storage.slots, model_bytes) << "the model is not written";
  EXPECT_TRUE(model_frames(rig.can, mark).empty());
  rig.idle_ms(1100);
  EXPECT_FALSE(rig.app->model_applied());
  EXPECT_TRUE(rig.app->model_aside());
  EXPECT_LT(worst_norm_error_ug(*rig.app, aged), 100.0) << "the commit took effect";
  EXPECT_EQ(temperature_frames(rig.can).back().flags, protocol::kTemperatureModelAside);
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.idle_ms(1100);
  EXPECT_FALSE(rig.app->model_applied());
  EXPECT_TRUE(rig.app->model_aside());
  EXPECT_LT(worst_norm_error_ug(*rig.app, aged), 100.0);

  rig.io.interlock = true;
  EXPECT_EQ(rig.command(Opcode::kRevert)->code, AckCode::kOk);
  until_stored(rig);
  rig.io.interlock = false;
  EXPECT_EQ(rig.app->store().active().write_counter, 3u);
  EXPECT_EQ(rig.app->store().active().Ka[0], factory.Ka[0]);
  EXPECT_EQ(rig.thermal_storage.slots, model_bytes) << "the model still holds the factory record";
  rig.idle_ms(1100);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_FALSE(rig.app->model_aside());
  EXPECT_LT(worst_norm_error_ug(*rig.app, factory_sensor), 100.0);
  EXPECT_EQ(temperature_frames(rig.can).back().flags,
            protocol::kTemperatureRangeKnown | protocol::kTemperatureModelApplied);
}

// A power-up self-calibration beyond the range of a model set aside (the active record, made
// without a temperature range, is none of its points) cannot keep that record and extend the
// model only, which would then still not apply: it extends the model and replaces the record.
TEST(Application, ASelfCalibrationBeyondTheRangeOfAModelSetAsideReplacesTheRecord) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  factory_unit_with_model(rig, kDrift, {10, 25, 40});
  const ForwardModel<double> at_25 = rig.sensor;
  ASSERT_EQ(rig.boot(), Status::kOk);
  recalibrate_without_temperature(rig);
  ASSERT_EQ(commit_under_interlock(rig), AckCode::kOk);
  ASSERT_EQ(rig.app->store().active().write_counter, 2u);
  rig.idle_ms(1100);
  ASSERT_TRUE(rig.app->model_aside());

  rig.sensor = sensor_at(at_25, kDrift, 0.0);
  rig.temperature.millicelsius = 0;
  rig.io.strap = true;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.io.strap = false;
  const std::size_t mark = rig.can.sent.size();
  rig.dwell(3.0);
  rig.follow_guidance();
  until_stored(rig);
  ASSERT_EQ(rig.app->state(), UnitState::kIdle) << to_string(rig.app->last_error());
  EXPECT_EQ(rig.app->store().active().write_counter, 3u) << "the record is replaced";
  ThermalRecord model;
  ASSERT_EQ(rig.app->thermal_store().active_record(model), Status::kOk);
  EXPECT_EQ(model.write_counter, 2u);
  EXPECT_EQ(model.count, 4);
  EXPECT_EQ(model.model.min_c, 0.0);
  EXPECT_TRUE(holds(model, rig.app->store().active()));
  const auto said = model_frames(rig.can, mark);
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0].change, protocol::ModelChange::kExtended);
  EXPECT_FALSE(said[0].record_kept);
  rig.idle_ms(1100);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_FALSE(rig.app->model_aside());
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 100.0);
}

// A commit at 25 C whose point replaces the factory record's in the model, its record write
// torn after the model's: the factory record stays active and is no point of the model
// written, so the model is set aside and the factory record applies as it is (the commit did
// not take effect): at 40 C it no longer follows the drift, before and after a power cycle.
// A later commit that ends applies the model again.
TEST(Application, ARecordWriteTornAfterTheModelsAppliesTheRecordThatStayed) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  factory_unit_with_model(rig, kDrift, {10, 25, 40});
  const ForwardModel<double> at_25 = rig.sensor;
  const CalibrationRecord factory = rig.app->store().active();
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.idle_ms(1100);
  ASSERT_TRUE(rig.app->model_applied());
  rig.recalibrate_to_pending();
  rig.storage.tear_at = 60;
  EXPECT_EQ(commit_under_interlock(rig), AckCode::kStorageError);
  EXPECT_EQ(rig.app->state(), UnitState::kAwaitingCommit);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  ASSERT_EQ(rig.app->thermal_store().active().write_counter, 2u);
  EXPECT_EQ(rig.app->thermal_store().active().count, 3) << "the 25 C point replaced";
  EXPECT_FALSE(holds(rig.app->thermal_store().active(), factory));
  rig.sensor = sensor_at(at_25, kDrift, 40.0);
  rig.temperature.millicelsius = 40000;
  rig.idle_ms(1100);
  EXPECT_FALSE(rig.app->model_applied());
  EXPECT_TRUE(rig.app->model_aside());
  EXPECT_GT(worst_norm_error_ug(*rig.app, rig.sensor), 10000.0) << "the factory record at 40 C";
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.idle_ms(1100);
  EXPECT_FALSE(rig.app->model_applied());
  EXPECT_TRUE(rig.app->model_aside());
  EXPECT_GT(worst_norm_error_ug(*rig.app, rig.sensor), 10000.0);

  rig.recalibrate_to_pending();  // at 40 C: replaces the model's 40 C point
  EXPECT_EQ(commit_under_interlock(rig), AckCode::kOk);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  EXPECT_EQ(rig.app->thermal_store().active().write_counter, 3u);
  rig.idle_ms(1100);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_FALSE(rig.app->model_aside());
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 100.0);
}

// A factory reset whose model erase fails after the records' erase leaves a model without
// records: it applies to nothing, and the next power-up self-calibration writes a first model
// of its own calibration in its place (with a higher counter) rather than extending it.
TEST(Application, AModelLeftByATornFactoryResetIsReplacedByTheNextFirstModel) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  factory_unit_with_model(rig, kDrift, {10, 25, 40});
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.io.interlock = true;
  rig.thermal_storage.fail_writes = true;
  rig.command(Opcode::kFactoryReset);
  rig.idle_ms(5);
  rig.thermal_storage.fail_writes = false;
  rig.io.interlock = false;
  EXPECT_FALSE(rig.app->store().has_active());
  ASSERT_TRUE(rig.app->thermal_store().has_active());
  EXPECT_EQ(rig.app->thermal_store().active().count, 3);
  EXPECT_FALSE(rig.app->model_applied());

  const std::size_t mark = rig.can.sent.size();
  rig.boot_self_calibrated();
  until_stored(rig);
  ASSERT_EQ(rig.app->state(), UnitState::kIdle) << to_string(rig.app->last_error());
  ThermalRecord model;
  ASSERT_EQ(rig.app->thermal_store().active_record(model), Status::kOk);
  EXPECT_EQ(model.write_counter, 2u);
  EXPECT_EQ(model.count, 1);
  EXPECT_TRUE(holds(model, rig.app->store().active()));
  const auto said = model_frames(rig.can, mark);
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0].change, protocol::ModelChange::kCreated);
  rig.idle_ms(1100);
  EXPECT_TRUE(rig.app->model_applied());
  EXPECT_LT(worst_norm_error_ug(*rig.app, rig.sensor), 100.0);
}

// A revert whose refit fails: with the reverted 0 C calibration taken out, the two points
// left (30 and 35 C, the x scale rising 20 % per kelvin between them) extrapolate to a
// negative x scale at Tref 0 C, which no model may hold. The revert is refused with
// bad_state, the fit's status in last_error, and nothing is written; refused for want of
// authorisation, it writes nothing either.
TEST(Application, ARevertWhoseRefitFailsIsRefusedAndWritesNothing) {
  constexpr double kDrift = 1000.0;
  FirmwareRig rig;
  field_unit_committed_at(rig, kDrift, 0.0);
  const CalibrationRecord active = rig.app->store().active();
  ThermalRecord crafted;
  ASSERT_TRUE(point_of(active, crafted.points[0]));
  for (int i = 1; i < 3; ++i) crafted.points[i] = crafted.points[0];
  crafted.points[1].temperature_c = 30.0f;
  crafted.points[2].temperature_c = 35.0f;
  crafted.points[2].value[0] *= 2.0;
  crafted.count = 3;
  ASSERT_EQ(refit(crafted, 0.0, OrderCriterion::kHeldOut), Status::kOk);
  ASSERT_EQ(check(crafted), ThermalFault::kNone);
  ThermalRecord left = crafted;
  ASSERT_EQ(without(left, crafted.points[0]), Status::kInvalidThermalModel);
  {
    ThermalStore writer(&rig.thermal_storage);
    ASSERT_EQ(writer.load(), Status::kOk);
    ASSERT_EQ(writer.store(crafted), Status::kOk);
  }
  rig.temperature.status = hal::TemperatureStatus::kIoError;  // the model is not evaluated
  ASSERT_EQ(rig.boot(), Status::kOk);
  ASSERT_EQ(rig.app->last_error(), Status::kOk);
  ASSERT_EQ(rig.app->thermal_store().active().count, 3);
  ASSERT_TRUE(rig.app->store().has_previous());
  const auto records = rig.storage.slots;
  const auto models = rig.thermal_storage.slots;
  const int record_writes = rig.storage.writes;
  const int model_writes = rig.thermal_storage.writes;

  rig.idle_ms(1100);
  EXPECT_EQ(rig.command(Opcode::kRevert)->code, AckCode::kNotAuthorised);
  EXPECT_EQ(rig.app->last_error(), Status::kOk);
  rig.idle_ms(1100);
  rig.io.interlock = true;
  const auto ack = rig.command(Opcode::kRevert);
  rig.io.interlock = false;
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kBadState);
  EXPECT_EQ(rig.app->last_error(), Status::kInvalidThermalModel);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_EQ(rig.storage.writes, record_writes);
  EXPECT_EQ(rig.thermal_storage.writes, model_writes);
  EXPECT_EQ(rig.storage.slots, records);
  EXPECT_EQ(rig.thermal_storage.slots, models);
  EXPECT_EQ(rig.app->store().active().write_counter, active.write_counter);
  EXPECT_EQ(rig.app->thermal_store().active().count, 3);
  EXPECT_TRUE(holds(rig.app->thermal_store().active(), rig.app->store().active()));
}

TEST(Application, CanTriggeredRecalibrationCommitsAndSurvivesAPowerCycle) {
  FirmwareRig rig;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.dwell(3.0);
  rig.follow_guidance();
  ASSERT_TRUE(rig.app->store().has_active());

  rig.sensor.Ka(0, 0) *= 1.01;  // the sensor has aged
  auto ack = rig.command(Opcode::kStartCalibration);
  ASSERT_TRUE(ack && ack->code == AckCode::kOk);
  EXPECT_EQ(rig.app->state(), UnitState::kCollecting);
  rig.dwell(3.0);
  rig.follow_guidance();
  ASSERT_EQ(rig.app->state(), UnitState::kAwaitingCommit) << to_string(rig.app->last_error());

  ack = rig.command(Opcode::kCommit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kNotAuthorised);
  EXPECT_EQ(rig.app->state(), UnitState::kAwaitingCommit);

  rig.io.interlock = true;
  ack = rig.command(Opcode::kCommit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kOk);
  rig.io.interlock = false;

  ASSERT_EQ(rig.boot(), Status::kOk);  // power cycle
  ASSERT_TRUE(rig.app->store().has_active());
  expect_calibration_of(rig.app->store().active(), rig.sensor);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  EXPECT_NEAR(1.0 / rig.app->active().K(0, 0), rig.sensor.Ka(0, 0), 300.0);
}

TEST(Application, GuidedCalibrationAsksAgainForAPoseTheRobustFitRejects) {
  FirmwareRig rig;
  rig.boot_self_calibrated();
  rig.io.interlock = true;
  ASSERT_EQ(rig.command(Opcode::kStartCalibration)->code, AckCode::kOk);
  rig.dwell(3.0);
  // The operator follows the guidance, but one pose is taken under a steady 20 mg
  // acceleration along gravity: static, and 20 mg off in norm.
  const auto schedule = twelve_position_schedule<double>();
  std::optional<std::uint8_t> bumped;
  for (int i = 0; i < 20 && rig.app->state() == UnitState::kCollecting; ++i) {
    const auto status = rig.last_status();
    ASSERT_TRUE(status.has_value());
    ASSERT_LT(status->next_pose, kSchedulePoses);
    rig.turn_to(schedule[status->next_pose]);
    if (i == 4) bumped = status->next_pose;
    rig.norm = i == 4 ? 1.02 : 1.0;
    // The pose is reported 2.5 s in; the dwell's rest leaves the sufficiency check of it
    // (about 50 steps at a poll a gate here) time to end before the operator moves on.
    rig.dwell(3.5);
    rig.norm = 1.0;
  }
  rig.turn_to(Eigen::Vector3d(0.3, 0.2, 1.0));
  for (int k = 0; k < 2000 && rig.app->state() == UnitState::kSolving; ++k) rig.idle_ms(1);
  // Rejected: collecting again, and the next pose asked for is the bumped one.
  ASSERT_TRUE(bumped.has_value());
  ASSERT_EQ(rig.app->state(), UnitState::kCollecting) << to_string(rig.app->last_error());
  rig.idle_ms(200);
  ASSERT_TRUE(rig.last_status().has_value());
  EXPECT_EQ(rig.last_status()->next_pose, *bumped);
  rig.follow_guidance();
  ASSERT_EQ(rig.app->state(), UnitState::kAwaitingCommit) << to_string(rig.app->last_error());
  ASSERT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kOk);
  rig.io.interlock = false;
  expect_calibration_of(rig.app->store().active(), rig.sensor);
}

TEST(Application, GuidedCalibrationAsksAgainForBothPosesOfAnAmbiguousPair) {
  // Schedule poses 6 and 7 are the only ones that see P12: with one of them 20 mg off, the
  // fits without 6 and without 7 explain the poses equally well. The unit cannot know which
  // is bad, so it asks for both again, and the fresh measurements give the truth.
  FirmwareRig rig;
  rig.boot_self_calibrated();
  const auto schedule = twelve_position_schedule<double>();
  rig.turn_to(schedule[0]);  // every pose a schedule pose, the first one too
  rig.io.interlock = true;
  ASSERT_EQ(rig.command(Opcode::kStartCalibration)->code, AckCode::kOk);
  rig.dwell(3.0);
  std::size_t collected = 0;
  for (int i = 0; i < 20 && rig.app->state() == UnitState::kCollecting; ++i) {
    const auto status = rig.last_status();
    ASSERT_TRUE(status.has_value());
    ASSERT_LT(status->next_pose, kSchedulePoses);
    rig.turn_to(schedule[status->next_pose]);
    rig.norm = status->next_pose == 7 ? 1.02 : 1.0;
    rig.dwell(3.5);  // the sufficiency check ends before the operator moves on (above)
    rig.norm = 1.0;
    collected = rig.app->poses().size();
  }
  rig.turn_to(Eigen::Vector3d(0.3, 0.2, 1.0));
  for (int k = 0; k < 2000 && rig.app->state() == UnitState::kSolving; ++k) rig.idle_ms(1);
  ASSERT_EQ(rig.app->state(), UnitState::kCollecting) << to_string(rig.app->last_error());
  EXPECT_EQ(rig.app->poses().size() + 2, collected) << "both poses of the pair are asked again";
  rig.idle_ms(200);
  ASSERT_TRUE(rig.last_status().has_value());
  EXPECT_TRUE(rig.last_status()->next_pose == 6 || rig.last_status()->next_pose == 7);
  rig.follow_guidance();
  ASSERT_EQ(rig.app->state(), UnitState::kAwaitingCommit) << to_string(rig.app->last_error());
  ASSERT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kOk);
  rig.io.interlock = false;
  expect_calibration_of(rig.app->store().active(), rig.sensor);
}

TEST(Application, AbortWorksInEveryCalibratingStateAndIsRefusedWhenIdle) {
  FirmwareRig rig;
  // The paper's swarm solves over hundreds of polls, long enough to abort it while solving
  // (the default closed form finishes within a few polls of the last pose).
  rig.config.calibrator.search = Search::kSwarm;
  ASSERT_EQ(rig.boot(), Status::kOk);
  auto ack = rig.command(Opcode::kAbort);  // collecting (power-up self-calibration)
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kNotAuthorised) << "the power-up self-calibration is kept";
  EXPECT_EQ(rig.app->state(), UnitState::kCollecting);
  rig.io.interlock = true;
  ack = rig.command(Opcode::kAbort);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kOk);
  rig.io.interlock = false;
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  ack = rig.command(Opcode::kAbort);  // idle
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kBadState);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);

  // Solving: stop feeding poses once twelve are in, abort before the solver finishes.
  ASSERT_TRUE(rig.command(Opcode::kStartCalibration)->code == AckCode::kOk);
  rig.dwell(3.0);
  const auto schedule = twelve_position_schedule<double>();
  while (rig.app->state() == UnitState::kCollecting) {
    rig.turn_to(schedule[rig.last_status()->next_pose], 1.0);
    rig.dwell(3.0);
    if (rig.app->poses().size() >= 11) break;
  }
  rig.turn_to(schedule[rig.last_status()->next_pose], 1.0);
  rig.dwell(3.0);
  // The pose ends when the unit moves; the solve starts in that same poll.
  for (int k = 0; k < 100 && rig.app->state() == UnitState::kCollecting; ++k) {
    rig.gate(Eigen::Vector3d(0.5, 0.5, 0.7));
  }
  ASSERT_EQ(rig.app->state(), UnitState::kSolving);
  ack = rig.command(Opcode::kAbort);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kOk);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_FALSE(rig.app->store().has_active()) << "an aborted calibration stores nothing";

  // Awaiting commit.
  rig.config.auto_commit_self_calibration = false;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.dwell(3.0);
  rig.follow_guidance();
  ASSERT_EQ(rig.app->state(), UnitState::kAwaitingCommit);
  ack = rig.command(Opcode::kAbort);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kNotAuthorised) << "the pending result is kept";
  EXPECT_EQ(rig.app->state(), UnitState::kAwaitingCommit);
  ack = rig.authorised(Opcode::kAbort);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->opcode, Opcode::kAbort);
  EXPECT_EQ(ack->code, AckCode::kOk);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_FALSE(rig.app->store().has_active());
}

TEST(Application, AStoppedFrontEndIsATimeoutNotAHang) {
  FirmwareRig rig;
  ASSERT_EQ(rig.boot(), Status::kOk);
  ASSERT_EQ(rig.app->state(), UnitState::kCollecting);
  rig.dwell(3.0);
  rig.idle_ms(static_cast<int>(rig.config.pose_timeout_ms) + 100);  // no more frames
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_EQ(rig.app->last_error(), Status::kTimeout);
  EXPECT_EQ(rig.last_status().has_value(), true);
}

TEST(Application, MalformedCommandsAreRefusedWithTheirCodeAndChangeNothing) {
  FirmwareRig rig;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.io.interlock = true;
  ASSERT_TRUE(rig.command(Opcode::kAbort)->code == AckCode::kOk);
  rig.io.interlock = false;
  const UnitState before = rig.app->state();

  protocol::Frame short_frame;
  short_frame.id = protocol::frame_id(protocol::Function::kCommand, kNode);
  short_frame.length = 3;
  short_frame.data[0] = static_cast<std::uint8_t>(Opcode::kStartCalibration);
  auto ack = rig.raw_command(short_frame);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kBadLength);

  protocol::Frame unknown;
  unknown.id = protocol::frame_id(protocol::Function::kCommand, kNode);
  unknown.length = 8;
  unknown.data[0] = 0x7E;
  ack = rig.raw_command(unknown);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kUnknownCommand);

  ack = rig.command(Opcode::kStartCalibration, 0x80);  // undefined flag
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kBadArgument);
  ack = rig.command(Opcode::kReadParameters, 7);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kBadArgument);
  ack = rig.command(Opcode::kRevert);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kNoCalibration);
  EXPECT_EQ(rig.app->state(), before);
  EXPECT_EQ(rig.app->counters().nacks, 5u);
}

TEST(Application, ChallengeResponseAuthorisesFactoryReset) {
  FirmwareRig rig;
  rig.boot_self_calibrated();
  ASSERT_TRUE(rig.app->store().has_active());
  EXPECT_EQ(rig.command(Opcode::kFactoryReset)->code, AckCode::kNotAuthorised);
  const std::uint8_t wrong_key[] = {'y', 'e', 'k'};
  auto ack = rig.authorised(Opcode::kFactoryReset, 0, wrong_key, sizeof wrong_key);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kNotAuthorised);
  EXPECT_TRUE(rig.app->store().has_active());
  rig.clock.advance_ms(1100);  // the back-off after the failure
  ack = rig.authorised(Opcode::kFactoryReset);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->opcode, Opcode::kFactoryReset);
  EXPECT_EQ(ack->tag, 0x5A);
  EXPECT_EQ(ack->code, AckCode::kOk);
  EXPECT_FALSE(rig.app->store().has_active());
  EXPECT_FALSE(rig.app->calibrated());
  EXPECT_EQ(rig.command(Opcode::kAuthChallenge, 0x03)->code, AckCode::kBadArgument)
      << "status_request needs no authorisation, so none is issued for it";
}

// Scenario "forged auto-commit": a locked unit, pulse frames forged on the bus, and a start
// with the auto-commit flag from any node. Nothing may be committed without authorisation.
TEST(Application, AForgedAutoCommitOnALockedUnitCommitsNothing) {
  FirmwareRig rig;
  rig.boot_self_calibrated();
  ASSERT_EQ(rig.app->store().active().write_counter, 1u);

  rig.sensor.Ka(0, 0) *= 1.05;  // the forger's sensor
  auto ack = rig.command(Opcode::kStartCalibration, protocol::kStartAutoCommit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kNotAuthorised);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);

  // Configured to auto-commit: a start nobody authorised still only yields a pending result.
  rig.config.auto_commit = true;
  ASSERT_EQ(rig.boot(), Status::kOk);
  ASSERT_EQ(rig.command(Opcode::kStartCalibration)->code, AckCode::kOk);
  rig.dwell(3.0);
  rig.follow_guidance();
  ASSERT_EQ(rig.app->state(), UnitState::kAwaitingCommit) << to_string(rig.app->last_error());
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  EXPECT_EQ(rig.command(Opcode::kStartCalibration)->code, AckCode::kNotAuthorised)
      << "a new start may not discard the pending result";
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kNotAuthorised);
  ASSERT_EQ(rig.boot(), Status::kOk);  // survives a reboot: the old calibration
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  EXPECT_NEAR(1.0 / rig.app->active().K(0, 0), rig.sensor.Ka(0, 0) / 1.05, 300.0);

  // Authorised, the same start commits by itself.
  ack = rig.authorised(Opcode::kStartCalibration, protocol::kStartAutoCommit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kOk);
  rig.dwell(3.0);
  rig.follow_guidance();
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
}

// Scenario "predicted challenge": the configured seed and a clock that reads the same at
// every start must not let anyone know the next challenge, nor replay a recorded response.
TEST(Application, ARecordedResponseDoesNotReplayAfterAResetWithTheSameClock) {
  FirmwareRig rig;
  rig.boot_self_calibrated();
  ASSERT_TRUE(rig.app->store().has_active());
  const std::uint64_t boot_time = rig.clock.now;

  // The operator's exchange, recorded by an eavesdropper: answered, authorised the reset.
  // (Not sent here: the unit reboots first, as a board with a fixed start time does.)
  const std::uint8_t args[6] = {static_cast<std::uint8_t>(Opcode::kFactoryReset)};
  std::size_t mark = rig.can.sent.size();
  ASSERT_EQ(rig.command(Opcode::kAuthChallenge, 0, args)->code, AckCode::kOk);
  protocol::AuthChallengeFrame first;
  for (std::size_t i = mark; i < rig.can.sent.size(); ++i)
    protocol::decode(rig.sent_frame(i), first);
  protocol::AuthRequest recorded;
  recorded.node_id = kNode;
  recorded.unit_id = rig.config.unit_id;
  recorded.opcode = Opcode::kFactoryReset;
  recorded.record_counter = 2;
  std::memcpy(recorded.challenge, first.challenge, sizeof recorded.challenge);

  for (int reset = 0; reset < 3; ++reset) {
    rig.clock.now = boot_time;  // the same clock reading at every start, the same seed
    ASSERT_EQ(rig.boot(), Status::kOk);
    mark = rig.can.sent.size();
    ASSERT_EQ(rig.command(Opcode::kAuthChallenge, 0, args)->code, AckCode::kOk);
    protocol::AuthChallengeFrame again;
    for (std::size_t i = mark; i < rig.can.sent.size(); ++i)
      protocol::decode(rig.sent_frame(i), again);
    EXPECT_NE(std::memcmp(again.challenge, first.challenge, sizeof first.challenge), 0)
        << "a challenge repeated after reset " << reset;
    const auto ack = rig.respond(recorded, kKey, sizeof kKey);  // the replay
    ASSERT_TRUE(ack);
    EXPECT_EQ(ack->code, AckCode::kNotAuthorised);
    EXPECT_TRUE(rig.app->store().has_active());
    rig.clock.advance_ms(70000);  // past any back-off
  }

  // No entropy source fitted: no challenge at all, never one from a seeded generator; the
  // interlock still works.
  rig.entropy_fitted = nullptr;
  ASSERT_EQ(rig.boot(), Status::kOk);
  EXPECT_EQ(rig.command(Opcode::kAuthChallenge, 0, args)->code, AckCode::kEntropyUnavailable);
  rig.entropy.fail = hal::Result::kIoError;
  rig.entropy_fitted = &rig.entropy;
  ASSERT_EQ(rig.boot(), Status::kOk);
  EXPECT_EQ(rig.command(Opcode::kAuthChallenge, 0, args)->code, AckCode::kEntropyUnavailable);
  rig.io.interlock = true;
  EXPECT_EQ(rig.command(Opcode::kFactoryReset)->code, AckCode::kOk);
}

// Scenario "reused unlock": one good response for one command, then another node tries a
// factory reset, a replay of the response, and the response against a new challenge.
TEST(Application, AGoodResponseForOneCommandAuthorisesNothingElse) {
  FirmwareRig rig;
  rig.boot_self_calibrated();
  rig.sensor.Ka(0, 0) *= 1.01;
  rig.recalibrate_to_pending();

  protocol::Frame response;
  auto ack = rig.authorised(Opcode::kCommit, 0, kKey, sizeof kKey, &response);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->opcode, Opcode::kCommit);
  EXPECT_EQ(ack->code, AckCode::kOk);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);

  rig.clock.advance_ms(30000);
  EXPECT_EQ(rig.command(Opcode::kFactoryReset)->code, AckCode::kNotAuthorised);
  EXPECT_EQ(rig.command(Opcode::kRevert)->code, AckCode::kNotAuthorised);
  EXPECT_EQ(rig.raw_command(response)->code, AckCode::kBadState) << "replayed: nothing open";
  const std::uint8_t args[6] = {static_cast<std::uint8_t>(Opcode::kFactoryReset)};
  ASSERT_EQ(rig.command(Opcode::kAuthChallenge, 0, args)->code, AckCode::kOk);
  EXPECT_EQ(rig.raw_command(response)->code, AckCode::kNotAuthorised);
  EXPECT_TRUE(rig.app->store().has_active());
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  EXPECT_FALSE(rig.app->flags() & protocol::kFlagUnlocked);
}

// A commit is bound to the result reviewed: a response over other result bytes (a forged
// result frame on the bus, say) stores nothing.
TEST(Application, ACommitResponseForAnotherResultStoresNothing) {
  FirmwareRig rig;
  rig.boot_self_calibrated();
  rig.recalibrate_to_pending();

  protocol::AuthRequest request;
  request.opcode = Opcode::kCommit;
  rig.pending_subject(request.subject);
  request.subject[3] ^= 0x01;  // Ka11 as the host saw it differs in one bit
  const std::uint8_t args[6] = {static_cast<std::uint8_t>(Opcode::kCommit)};
  const std::size_t mark = rig.can.sent.size();
  const auto challenge_ack = rig.command(Opcode::kAuthChallenge, 0, args);
  ASSERT_TRUE(challenge_ack && challenge_ack->code == AckCode::kOk);
  EXPECT_EQ(challenge_ack->detail, 2u) << "the record counter the commit is bound to";
  protocol::AuthChallengeFrame challenge;
  for (std::size_t i = mark; i < rig.can.sent.size(); ++i)
    protocol::decode(rig.sent_frame(i), challenge);
  request.node_id = kNode;
  request.unit_id = rig.config.unit_id;
  request.record_counter = challenge_ack->detail;
  std::memcpy(request.challenge, challenge.challenge, sizeof request.challenge);
  EXPECT_EQ(rig.respond(request, kKey, sizeof kKey)->code, AckCode::kNotAuthorised);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  EXPECT_EQ(rig.app->state(), UnitState::kAwaitingCommit);
}

TEST(Application, ATornCommitKeepsTheCalibrationAndTheResult) {
  FirmwareRig rig;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.dwell(3.0);
  rig.follow_guidance();
  ASSERT_TRUE(rig.app->store().has_active());
  const double stored = rig.app->store().active().Ka[0];

  rig.sensor.Ka(0, 0) *= 1.02;
  ASSERT_EQ(rig.command(Opcode::kStartCalibration)->code, AckCode::kOk);
  rig.dwell(3.0);
  rig.follow_guidance();
  ASSERT_EQ(rig.app->state(), UnitState::kAwaitingCommit);
  rig.io.interlock = true;
  rig.storage.tear_at = 60;
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kStorageError);
  EXPECT_EQ(rig.app->state(), UnitState::kAwaitingCommit) << "the result is not lost";
  EXPECT_EQ(rig.app->store().active().Ka[0], stored);
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kOk);  // retry succeeds
  EXPECT_NEAR(rig.app->store().active().Ka[0], rig.sensor.Ka(0, 0), 300.0);
}

// A slow medium (a flash erase) is stepped one bounded piece per poll: the unit says it is
// storing, refuses what would race the write, and acks the commit when the write has ended.
TEST(Application, ASlowCommitIsSteppedAcrossPollsAndAckedWhenItEnds) {
  FirmwareRig rig;
  rig.boot_self_calibrated();
  const double stored = rig.app->store().active().Ka[0];
  rig.sensor.Ka(0, 0) *= 1.02;
  rig.recalibrate_to_pending();

  rig.storage.bytes_per_step = 4;
  rig.io.interlock = true;
  protocol::CommandFrame c;
  c.opcode = Opcode::kCommit;
  c.tag = 0x77;
  const std::size_t mark = rig.can.sent.size();
  const auto acks_since = [&](std::size_t from) {
    std::vector<protocol::AckFrame> acks;
    for (std::size_t i = from; i < rig.can.sent.size(); ++i) {
      protocol::AckFrame ack;
      if (protocol::decode(rig.sent_frame(i), ack) == protocol::DecodeError::kOk) {
        acks.push_back(ack);
      }
    }
    return acks;
  };
  EXPECT_FALSE(rig.raw_command(protocol::encode(c, kNode))) << "no ack before the write ends";
  EXPECT_EQ(rig.app->state(), UnitState::kStoring);
  EXPECT_EQ(rig.app->store().active().Ka[0], stored);
  EXPECT_EQ(rig.command(Opcode::kStartCalibration)->code, AckCode::kBusy);
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kBusy);
  EXPECT_EQ(rig.command(Opcode::kFactoryReset)->code, AckCode::kBusy);
  int polls = 3;
  while (rig.app->state() == UnitState::kStoring && polls < 1000) {
    rig.idle_ms(1);
    ++polls;
  }
  rig.io.interlock = false;
  EXPECT_GT(polls, static_cast<int>(kRecordSize / 4) / 2)
      << "a few bytes a poll, at most two steps";
  const auto acks = acks_since(mark);
  std::size_t commit_acks = 0;
  for (const auto& ack : acks) {
    if (ack.opcode != Opcode::kCommit || ack.tag != 0x77) continue;
    ++commit_acks;
    EXPECT_EQ(ack.code, AckCode::kOk);
  }
  EXPECT_EQ(commit_acks, 1u) << "the commit is answered once, when stored";
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_NEAR(rig.app->store().active().Ka[0], rig.sensor.Ka(0, 0), 300.0);
  EXPECT_EQ(rig.app->store().previous().Ka[0], stored);

  // A slow revert torn midway is answered with the storage error; a calibration is kept.
  rig.io.interlock = true;
  rig.storage.tear_at = 60;
  c.opcode = Opcode::kRevert;
  c.tag = 0x78;
  const std::size_t mark2 = rig.can.sent.size();
  EXPECT_FALSE(rig.raw_command(protocol::encode(c, kNode)));
  rig.idle_ms(100);
  rig.io.interlock = false;
  bool answered = false;
  for (const auto& ack : acks_since(mark2)) {
    if (ack.opcode == Opcode::kRevert && ack.tag == 0x78) {
      answered = true;
      EXPECT_EQ(ack.code, AckCode::kStorageError);
    }
  }
  EXPECT_TRUE(answered);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
  EXPECT_TRUE(rig.app->calibrated());
  EXPECT_TRUE(rig.app->store().has_active());
  EXPECT_EQ(rig.app->counters().storage_failures, 1u);
}

// Rollback path 2: the storage cannot be read at boot, so the unit self-calibrates; its
// auto-commit must land above the records the medium holds, not over the active one.
TEST(Application, AReadErrorAtBootThenAnAutoCommittedSelfCalibrationDoesNotRollBack) {
  FirmwareRig rig;
  {
    CalibrationStore seed(rig.storage);
    ASSERT_EQ(seed.load(), Status::kOk);
    for (int i = 0; i < 5; ++i) {  // counters 1..5; 5 (active) in slot 0, 4 in slot 1
      CalibrationRecord r;
      const double ka[6] = {5.6e5 * (1.0 + 0.001 * i), 0, 0, 5.6e5, 0, 5.6e5};
      for (int k = 0; k < 6; ++k) r.Ka[k] = ka[k];
      ASSERT_EQ(seed.store(r), Status::kOk);
    }
  }
  rig.storage.fail_reads = true;
  ASSERT_EQ(rig.boot(), Status::kOk);
  EXPECT_EQ(rig.app->last_error(), Status::kStorageFailed);
  EXPECT_EQ(rig.app->state(), UnitState::kCollecting);
  rig.dwell(3.0);
  rig.follow_guidance();
  EXPECT_EQ(rig.app->state(), UnitState::kAwaitingCommit) << "the unreadable store refuses";
  EXPECT_EQ(rig.app->counters().storage_failures, 1u);
  ASSERT_EQ(rig.boot(), Status::kOk);  // unreadable again at boot...
  rig.storage.fail_reads = false;      // ...but readable by the time the result commits
  rig.dwell(3.0);
  rig.follow_guidance();
  EXPECT_EQ(rig.app->state(), UnitState::kIdle) << to_string(rig.app->last_error());

  CalibrationStore after_reboot(rig.storage);
  ASSERT_EQ(after_reboot.load(), Status::kOk);
  ASSERT_TRUE(after_reboot.has_active());
  EXPECT_EQ(after_reboot.active().write_counter, 6u);
  expect_calibration_of(after_reboot.active(), rig.sensor);
  ASSERT_TRUE(after_reboot.has_previous());
  EXPECT_EQ(after_reboot.previous().write_counter, 5u) << "the record active before is kept";
}

TEST(Application, ARecordOutsideTheNominalSensorIsNeitherStoredNorApplied) {
  FirmwareRig rig;
  {
    CalibrationStore seed(rig.storage);
    ASSERT_EQ(seed.load(), Status::kOk);
    CalibrationRecord r;  // valid bytes, but a sensor twice as sensitive as configured
    const double ka[6] = {1.12e6, 0, 0, 1.12e6, 0, 1.12e6};
    for (int k = 0; k < 6; ++k) r.Ka[k] = ka[k];
    ASSERT_EQ(seed.store(r), Status::kOk);
  }
  ASSERT_EQ(rig.boot(), Status::kOk);
  EXPECT_FALSE(rig.app->calibrated());
  EXPECT_EQ(rig.app->state(), UnitState::kCollecting) << "it self-calibrates instead";
  rig.dwell(3.0);
  rig.follow_guidance();
  EXPECT_TRUE(rig.app->calibrated());
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);

  rig.config.nominal.scale.setConstant(2.8e5);  // now the real sensor is out of bounds
  ASSERT_EQ(rig.boot(), Status::kOk);
  EXPECT_FALSE(rig.app->calibrated());
}

TEST(Application, LostPulseFramesAreCountedAsGaps) {
  FirmwareRig rig;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.dwell(1.0);
  rig.sequence = static_cast<std::uint16_t>(rig.sequence + 5);  // five frames lost
  rig.dwell(1.0);
  EXPECT_EQ(rig.app->counters().pulse_gaps, 1u);
}

// The pulse-source path (a counter on the board itself, no CAN front-end), through the script
// double: samples, gaps in its sequence and overruns.
void use_pulse_source(FirmwareRig& rig) {
  rig.config.pulse_input = PulseInput::kPulseSource;
  rig.source_fitted = &rig.source;
}

TEST(ApplicationPulseSource, APowerUpSelfCalibrationRunsOnTheSourceAlone) {
  FirmwareRig rig;
  use_pulse_source(rig);
  rig.boot_self_calibrated();
  expect_calibration_of(rig.app->store().active(), rig.sensor);
  EXPECT_EQ(rig.source.pending(), 0u) << "every sample was read";
  EXPECT_EQ(rig.app->counters().pulse_overruns, 0u);
}

TEST(ApplicationPulseSource, EverySampleReachesTheDetectorAndCanPulseFramesAreIgnored) {
  FirmwareRig rig;
  use_pulse_source(rig);
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.dwell(3.0);
  EXPECT_EQ(rig.app->counters().samples, 300u);
  EXPECT_GE(rig.app->counters().poses, 1u) << "three still seconds are a pose";
  const std::uint32_t ignored = rig.app->counters().frames_ignored;
  rig.deliver(protocol::encode(protocol::PulseFrame{}, kNode));
  rig.idle_ms(1);
  EXPECT_EQ(rig.app->counters().frames_ignored, ignored + 1) << "the source is the input";
  EXPECT_EQ(rig.app->counters().samples, 300u);
}

TEST(ApplicationPulseSource, GapsInTheSequenceEndStaticIntervals) {
  std::uint32_t poses[2] = {0, 0};
  for (int gapped = 0; gapped < 2; ++gapped) {
    FirmwareRig rig;
    use_pulse_source(rig);
    ASSERT_EQ(rig.boot(), Status::kOk);
    for (int chunk = 0; chunk < 8; ++chunk) {
      rig.dwell(0.5);
      if (gapped) rig.source.skip(3);  // three samples lost every half second
    }
    EXPECT_EQ(rig.app->counters().samples, 400u);
    poses[gapped] = rig.app->counters().poses;
  }
  EXPECT_GE(poses[0], 1u) << "four still seconds are a pose";
  EXPECT_EQ(poses[1], 0u) << "no half-second piece between gaps is long enough for one";
}

TEST(ApplicationPulseSource, AnOverrunIsCountedAndTheSampleAfterItUsed) {
  FirmwareRig rig;
  use_pulse_source(rig);
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.dwell(1.0);
  const std::int32_t counts[3] = {0, 0, 560000 / 100};
  ASSERT_TRUE(rig.source.push_after_overrun(counts, 4));
  rig.idle_ms(1);
  EXPECT_EQ(rig.app->counters().pulse_overruns, 1u);
  EXPECT_EQ(rig.app->counters().samples, 101u);
  EXPECT_EQ(rig.source.pending(), 0u);
}

TEST(ApplicationPulseSource, OnePollReadsABoundedNumberOfSamples) {
  FirmwareRig rig;
  use_pulse_source(rig);
  ASSERT_EQ(rig.boot(), Status::kOk);
  const std::int32_t counts[3] = {0, 0, 5600};
  for (int k = 0; k < 500; ++k) ASSERT_TRUE(rig.source.push(counts));
  rig.app->poll();
  const std::uint32_t first = rig.app->counters().samples;
  EXPECT_GE(first, 1u);
  EXPECT_LT(first, 500u) << "a backlog is worked off over several polls";
  for (int k = 0; k < 500 && rig.source.pending() > 0; ++k) rig.app->poll();
  EXPECT_EQ(rig.app->counters().samples, 500u);
}

TEST(Application, RefusesABadConfiguration) {
  FirmwareRig rig;
  rig.config.node_id = 16;
  EXPECT_EQ(rig.boot(), Status::kInvalidArgument);
  EXPECT_EQ(rig.app->state(), UnitState::kFault);
  rig.config.node_id = 1;
  rig.config.pulse_input = PulseInput::kPulseSource;  // but no source in the platform
  EXPECT_EQ(rig.boot(), Status::kInvalidArgument);
  rig.config.pulse_input = PulseInput::kCanFrames;
  rig.config.calibrator.swarm.c1 = 2.0;
  rig.config.calibrator.swarm.c2 = 2.0;
  EXPECT_EQ(rig.boot(), Status::kUnstableCoefficients);
}

}  // namespace
}  // namespace psocal::firmware

namespace psocal::firmware {
namespace {

// In-use mode: static poses seen by chance during normal operation build a candidate; it
// replaces the active calibration only when it does better on poses it was not fitted to.
TEST(Application, InUseModeCommitsACandidateThatWinsOnHeldOutPoses) {
  FirmwareRig rig;
  ASSERT_EQ(rig.boot(), Status::kOk);
  rig.dwell(3.0);
  rig.follow_guidance();
  ASSERT_TRUE(rig.app->store().has_active());

  rig.config.in_use = true;
  rig.config.in_use_auto_commit = true;
  rig.config.in_use_holdout = 3;
  rig.sensor.Ka(1, 1) *= 1.01;  // the sensor drifted: the stored calibration is 1 % off on y
  ASSERT_EQ(rig.boot(), Status::kOk);
  ASSERT_EQ(rig.app->state(), UnitState::kIdle);
  rig.offer_schedule_until_candidate();
  ASSERT_TRUE(rig.app->flags() & protocol::kFlagCandidateReady);
  EXPECT_EQ(rig.app->store().active().write_counter, 1u) << "not committed before judged";
  rig.offer_held_out_poses();  // away from the schedule's
  // Counts from the bus could be forged: the winner waits for an authorised commit.
  EXPECT_EQ(rig.app->store().active().write_counter, 1u);
  ASSERT_TRUE(rig.app->flags() & protocol::kFlagCandidateReady);
  EXPECT_EQ(rig.command(Opcode::kCommit)->code, AckCode::kNotAuthorised);
  const auto ack = rig.authorised(Opcode::kCommit);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->code, AckCode::kOk);
  EXPECT_EQ(rig.app->store().active().write_counter, 2u);
  EXPECT_NEAR(rig.app->store().active().Ka[ka_index(1, 1)], rig.sensor.Ka(1, 1), 300.0);
  EXPECT_EQ(rig.app->state(), UnitState::kIdle);
}

}  // namespace
}  // namespace psocal::firmware
