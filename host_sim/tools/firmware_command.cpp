// psocal-sim firmware: the composition root of the host simulation. The firmware application
// (Application<double>) runs on the simulated backends: a shared clock, an in-process CAN bus
// with the unit, a pulse front-end, a pose fixture and a host on it, simulated lines and
// two-slot storage, and the mbedTLS HMAC backend with a demo device key. The run boots the
// unit on blank storage (power-up self-calibration, committed by itself), then the host
// drives a CAN-triggered recalibration with challenge-response authorisation, power-cycles
// the unit and checks that the new calibration is the one in use.
#include "commands.hpp"
#include "json_models.hpp"

#include "psocal/firmware/application.hpp"
#include "psocal/gauge.hpp"
#include "psocal/hal/doubles/entropy_stub.hpp"
#include "psocal/hal/mbedtls/hmac_authenticator.hpp"
#include "psocal/protocol/any_frame.hpp"
#include "psocal/protocol/hal_frames.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/backends/candump.hpp"
#include "psocal/sim/backends/front_end.hpp"
#include "psocal/sim/backends/host_node.hpp"
#include "psocal/sim/backends/pose_fixture.hpp"
#include "psocal/sim/backends/sim_can_bus.hpp"
#include "psocal/sim/backends/sim_clock.hpp"
#include "psocal/sim/backends/sim_digital_io.hpp"
#include "psocal/sim/backends/sim_storage.hpp"
#include "psocal/sim/table2.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace psocal::sim::tool {
namespace {

using protocol::AckCode;
using protocol::Opcode;
using protocol::UnitState;

// The simulated unit's device key. A DEMO KEY: it is public in this source, so it protects
// nothing. A real unit's key is provisioned per device and never leaves it; the service tool
// that answers challenges holds its own copy.
constexpr char kDemoDeviceKey[] = "psocal-sim demo key, not secret";

constexpr std::uint64_t kStepUs = 1000;  // the unit polls at 1 kHz

std::string text(const char* pattern, double value) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, pattern, value);
  return buffer;
}

// ---------------------------------------------------------------------------------------
// Bus monitor: candump lines on the screen (repetitive frames summarised), candump -l log.

class TrafficMonitor {
 public:
  TrafficMonitor(std::ostream* screen, std::ofstream* log, bool all_frames, bool quiet_pulses,
                 std::uint64_t epoch_us)
      : screen_(screen), log_(log), all_frames_(all_frames), quiet_pulses_(quiet_pulses),
        epoch_us_(epoch_us) {}

  void on_frame(const hal::CanFrame& frame) {
    ++total_;
    const std::uint8_t function = protocol::function_of(frame.id);
    ++by_function_[function];
    if (log_) *log_ << candump_log_line(frame, frame.timestamp_us - epoch_us_) << '\n';
    if (!screen_) return;
    if (!all_frames_ && suppressed(frame)) return;
    flush_summary();
    *screen_ << candump_line(frame) << "   # " << seconds(frame.timestamp_us) << ' '
             << describe_frame(frame) << '\n';
  }

  /// A comment line of the narrative.
  void note(const std::string& line) {
    if (!screen_) return;
    flush_summary();
    *screen_ << "# " << line << '\n';
  }

  void finish() { flush_summary(); }

  /// Shows the next status and heartbeat whatever they say (after a power cycle).
  void forget_periodic() {
    last_status_.fill(0xFF);
    last_heartbeat_ = {{0xFFFFFFFFu, 0, 0}};
  }

  std::uint64_t total() const { return total_; }
  std::uint64_t count(protocol::Function f) const {
    return by_function_[static_cast<std::uint8_t>(f)];
  }
  std::uint64_t results() const {
    std::uint64_t n = 0;
    for (std::uint8_t i = 0; i < protocol::kResultItems; ++i) {
      n += by_function_[static_cast<std::uint8_t>(protocol::Function::kResult) + i];
    }
    return n;
  }

 private:
  std::string seconds(std::uint64_t timestamp_us) const {
    return text("%.3f", static_cast<double>(timestamp_us - epoch_us_) * 1e-6);
  }

  // Pulse frames (100 a second) are summarised; status and heartbeat frames are shown when
  // what they say changes (state, poses, next pose, flags, error, record), not every period.
  bool suppressed(const hal::CanFrame& frame) {
    protocol::AnyFrame any;
    if (protocol::decode_any(protocol::to_protocol(frame), any) != protocol::DecodeError::kOk) {
      return false;
    }
    if (any.function == protocol::Function::kPulse) {
      if (pulses_ == 0) first_sequence_ = any.pulse.sequence;
      last_sequence_ = any.pulse.sequence;
      ++pulses_;
      return true;
    }
    if (any.function == protocol::Function::kStatus) {
      const protocol::StatusFrame& status = any.status;
      const std::array<std::uint8_t, 5> key{static_cast<std::uint8_t>(status.state),
                                            status.poses_accepted, status.next_pose,
                                            status.flags, status.last_error};
      if (key == last_status_) return ++periodic_, true;
      last_status_ = key;
      return false;
    }
    if (any.function == protocol::Function::kHeartbeat) {
      const protocol::HeartbeatFrame& heartbeat = any.heartbeat;
      const std::array<std::uint32_t, 3> key{static_cast<std::uint32_t>(heartbeat.state),
                                             heartbeat.flags, heartbeat.record_counter};
      if (key == last_heartbeat_) return ++periodic_, true;
      last_heartbeat_ = key;
      return false;
    }
    return false;
  }

  void flush_summary() {
    std::string line;
    if (pulses_ > 0 && !quiet_pulses_) {
      line = std::to_string(pulses_) + " pulse frames (seq " + std::to_string(first_sequence_) +
             ".." + std::to_string(last_sequence_) + ")";
    }
    if (periodic_ > 0) {
      if (!line.empty()) line += ", ";
      line += std::to_string(periodic_) + " unchanged status/heartbeat frames";
    }
    if (!line.empty()) *screen_ << "  # ... not shown: " << line << '\n';
    pulses_ = 0;
    periodic_ = 0;
  }

  std::ostream* screen_;
  std::ofstream* log_;
  bool all_frames_;
  bool quiet_pulses_;
  std::uint64_t epoch_us_;
  std::uint64_t total_ = 0;
  std::array<std::uint64_t, 128> by_function_{};
  std::uint64_t pulses_ = 0;
  unsigned first_sequence_ = 0;
  unsigned last_sequence_ = 0;
  std::uint64_t periodic_ = 0;
  std::array<std::uint8_t, 5> last_status_{{0xFF, 0xFF, 0xFF, 0xFF, 0xFF}};
  std::array<std::uint32_t, 3> last_heartbeat_{{0xFFFFFFFFu, 0, 0}};
};

// ---------------------------------------------------------------------------------------
// Work of one poll(), by what the unit was doing.

enum Phase : std::size_t { kCollecting, kSolving, kStoring, kOther, kPhases };
constexpr const char* kPhaseNames[kPhases] = {"collecting", "solving", "storing", "other"};

struct PollTimes {
  std::array<std::vector<double>, kPhases> us;

  Json to_json() const {
    Json out = Json::object();
    double worst = 0;
    std::size_t calls = 0;
    Json phases = Json::object();
    for (std::size_t p = 0; p < kPhases; ++p) {
      std::vector<double> sorted = us[p];
      std::sort(sorted.begin(), sorted.end());
      calls += sorted.size();
      Json phase = Json::object();
      phase["calls"] = sorted.size();
      if (!sorted.empty()) {
        const std::size_t at = static_cast<std::size_t>(
            std::ceil(0.999 * static_cast<double>(sorted.size()))) - 1;
        phase["max_us"] = sorted.back();
        phase["p999_us"] = sorted[std::min(at, sorted.size() - 1)];
        worst = std::max(worst, sorted.back());
      }
      phases[kPhaseNames[p]] = phase;
    }
    out["calls"] = calls;
    out["max_us"] = worst;
    out["clock"] = "std::chrono::steady_clock around each poll()";
    out["phases"] = phases;
    return out;
  }
};

// ---------------------------------------------------------------------------------------
// The simulated world: every node on one bus, one clock.

struct Calibration {
  ResultSet results;
  ForwardModel<double> truth;
  std::uint16_t record_counter = 0;
};

class World {
 public:
  World(const FirmwareOptions& options, TrafficMonitor& monitor)
      : options_(options),
        monitor_(monitor),
        bus_(clock_),
        unit_link_(bus_.attach("unit")),
        front_link_(bus_.attach("front-end")),
        fixture_link_(bus_.attach("fixture")),
        host_link_(bus_.attach("host")),
        io_(clock_),
        device_key_(key_bytes(), sizeof kDemoDeviceKey - 1),
        entropy_(options.seed ^ 0x5EC5EC5EC5EC5EC5ull),
        front_end_(front_link_, clock_, front_end_config(options)),
        fixture_(fixture_link_, clock_, front_end_, fixture_config(options)),
        host_(host_link_, static_cast<std::uint8_t>(options.node)) {
    bus_.observe([this](const hal::CanFrame& frame, const SimCanEndpoint&) {
      monitor_.on_frame(frame);
    });
    config_.node_id = static_cast<std::uint8_t>(options.node);
    config_.nominal = table2_nominal();
    config_.detector.max_dwell_s = 2.5;  // a pose held still is reported without a move
    config_.seed = static_cast<std::uint32_t>(options.seed);
  }

  std::uint64_t now_us() const { return clock_.now_us(); }
  HostNode& host() { return host_; }
  SimFrontEnd& front_end() { return front_end_; }
  const SimStorage& storage() const { return storage_; }
  const SimDigitalIo& io() const { return io_; }
  const PollTimes& poll_times() const { return times_; }
  firmware::Application<double>& app() { return *app_; }
  std::uint8_t node() const { return config_.node_id; }

  /// Powers the unit up (or again): a new Application on the same storage and lines.
  void power_up() {
    monitor_.forget_periodic();
    app_.reset();
    unit_link_.reset();
    app_ = std::make_unique<firmware::Application<double>>(
        firmware::Platform{clock_, unit_link_, io_, storage_, nullptr, &device_key_, &entropy_});
    const Status started = app_->start(config_);
    if (started != Status::kOk) {
      throw std::runtime_error(std::string("the unit refused to start: ") + to_string(started));
    }
  }

  /// One millisecond of the world: front-end, fixture, one poll() of the unit, host.
  void step() {
    clock_.advance_us(kStepUs);
    front_end_.tick();
    fixture_.tick();
    const UnitState before = app_->state();
    const std::uint32_t writes = storage_.writes();
    const auto t0 = std::chrono::steady_clock::now();
    app_->poll();
    const auto t1 = std::chrono::steady_clock::now();
    Phase phase = kOther;
    if (storage_.writes() != writes) {
      phase = kStoring;
    } else if (before == UnitState::kCollecting) {
      phase = kCollecting;
    } else if (before == UnitState::kSolving) {
      phase = kSolving;
    }
    times_.us[phase].push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    host_.tick();
    // The host follows the guidance as an operator would read it.
    const auto& status = host_.status();
    if (status && status->state == UnitState::kCollecting && status->next_pose != asked_) {
      asked_ = status->next_pose;
      if (asked_ < kSchedulePoses) {
        monitor_.note(text("%.3f s ", seconds()) + "unit asks for pose " +
                      std::to_string(asked_) + ": " + schedule_pose_name(asked_));
      }
    }
    if (!status || status->state != UnitState::kCollecting) asked_ = 0xFF;
  }

  /// Steps until `done` holds; throws after `timeout_s` of simulated time.
  void run_until(const std::function<bool()>& done, double timeout_s, const std::string& what) {
    const std::uint64_t deadline = clock_.now_us() + static_cast<std::uint64_t>(timeout_s * 1e6);
    while (!done()) {
      if (clock_.now_us() >= deadline) throw std::runtime_error("timed out waiting for " + what);
      step();
    }
  }

  /// Sends a command and waits for its ack; throws unless the ack is ok.
  protocol::AckFrame command(Opcode opcode, const std::array<std::uint8_t, 6>& args = {}) {
    const std::uint8_t tag = host_.send(opcode, args);
    run_until([&] { return host_.ack(tag).has_value(); }, 1.0, "an ack");
    const protocol::AckFrame ack = *host_.ack(tag);
    if (ack.code != AckCode::kOk) {
      throw std::runtime_error("command refused: " + describe_ack(ack));
    }
    return ack;
  }

  /// Asks for a challenge bound to `opcode` and answers it with the service key, so the unit
  /// runs that command; throws unless it is acknowledged ok. A commit is bound to the result
  /// frames the host received last (read_parameters 1 first).
  protocol::AckFrame authorised(Opcode opcode, std::uint8_t arg0 = 0) {
    protocol::AuthRequest request;
    request.opcode = opcode;
    request.args[0] = arg0;
    if (opcode == Opcode::kCommit && !host_.results().subject(request.subject)) {
      throw std::runtime_error("no complete result to bind the commit to");
    }
    const std::uint8_t tag = host_.send(Opcode::kAuthChallenge,
                                        {static_cast<std::uint8_t>(opcode), arg0, 0, 0, 0, 0});
    run_until([&] { return host_.ack(tag).has_value(); }, 1.0, "the challenge's ack");
    const protocol::AckFrame ack = *host_.ack(tag);
    if (ack.code != AckCode::kOk) throw std::runtime_error("challenge refused: " + describe_ack(ack));
    const auto challenge = host_.challenge(tag);
    if (!challenge) throw std::runtime_error("no single challenge answered the request");
    request.node_id = config_.node_id;
    request.unit_id = config_.unit_id;
    request.record_counter = ack.detail;
    std::copy(challenge->challenge, challenge->challenge + protocol::kChallengeBytes,
              request.challenge);
    hal::HmacAuthenticator service_key(key_bytes(), sizeof kDemoDeviceKey - 1);
    const auto response_tag = host_.respond(request, service_key);
    if (!response_tag) throw std::runtime_error("the service key cannot compute a response");
    run_until([&] { return host_.ack(*response_tag).has_value(); }, 1.0, "the response's ack");
    const protocol::AckFrame done = *host_.ack(*response_tag);
    if (done.code != AckCode::kOk) throw std::runtime_error("refused: " + describe_ack(done));
    return done;
  }

  double seconds() const { return static_cast<double>(clock_.now_us() - epoch_us()) * 1e-6; }
  static std::uint64_t epoch_us() { return SimClock().now_us(); }

  /// Frames every endpoint had to drop or lost to overruns.
  std::uint32_t frames_lost() const {
    std::uint32_t n = 0;
    for (const SimCanEndpoint* e : {&unit_link_, &front_link_, &fixture_link_, &host_link_}) {
      n += e->errors().dropped + e->errors().controller;
    }
    return n;
  }

 private:
  static const std::uint8_t* key_bytes() {
    return reinterpret_cast<const std::uint8_t*>(kDemoDeviceKey);
  }
  static FrontEndConfig front_end_config(const FirmwareOptions& options) {
    FrontEndConfig c;
    c.node_id = static_cast<std::uint8_t>(options.node);
    c.gate_us = 10000;
    c.sensor.truth = table2_truth();
    // Noise given in micro-g per gate reading, the model wants counts per second.
    c.sensor.noise = options.noise_ug * 1e-6 * table2_nominal().scale(0);
    c.seed = options.seed;
    return c;
  }
  static FixtureConfig fixture_config(const FirmwareOptions& options) {
    FixtureConfig c;
    c.node_id = static_cast<std::uint8_t>(options.node);
    return c;
  }
  static std::string describe_ack(const protocol::AckFrame& ack) {
    return describe_frame(protocol::to_hal(protocol::encode(ack, 0)));
  }

  const FirmwareOptions& options_;
  TrafficMonitor& monitor_;
  SimClock clock_;
  SimCanBus bus_;
  SimCanEndpoint& unit_link_;
  SimCanEndpoint& front_link_;
  SimCanEndpoint& fixture_link_;
  SimCanEndpoint& host_link_;
  SimDigitalIo io_;
  SimStorage storage_;
  hal::HmacAuthenticator device_key_;
  hal::EntropyStub entropy_;  // seeded from --seed: a run is reproducible, never a product source
  SimFrontEnd front_end_;
  PoseFixture fixture_;
  HostNode host_;
  firmware::AppConfig<double> config_{};
  std::unique_ptr<firmware::Application<double>> app_;
  PollTimes times_;
  std::uint8_t asked_ = 0xFF;
};

// ---------------------------------------------------------------------------------------
// Checks and reports.

bool passed(const ResultSet& r) {
  const auto& quality = r.items[static_cast<std::size_t>(protocol::ResultItem::kQuality)];
  return r.complete() && quality && quality->verdict == 0;
}

Json to_json(const Calibration& c) {
  Json out = Json::object();
  Json ka = Json::array(), da = Json::array(), ka_sigma = Json::array(), da_sigma = Json::array();
  ForwardModel<double> truth;
  if (canonicalise(c.truth, truth) != Status::kOk) throw std::runtime_error("singular truth");
  Json truth_ka = Json::array(), truth_da = Json::array();
  double ka_error = 0, da_error = 0;
  for (std::uint8_t i = 0; i < static_cast<std::uint8_t>(protocol::ResultItem::kQuality); ++i) {
    const auto& item = c.results.items[i];
    const double value = item ? item->value : NAN;
    const double sigma = item ? item->sigma : NAN;
    if (i < 6) {
      static constexpr int kRow[6] = {0, 0, 0, 1, 1, 2}, kCol[6] = {0, 1, 2, 1, 2, 2};
      const double t = truth.Ka(kRow[i], kCol[i]);
      ka.push_back(number(value));
      ka_sigma.push_back(number(sigma));
      truth_ka.push_back(t);
      ka_error = std::max(ka_error, std::abs(value - t));
    } else {
      const double t = truth.Da(i - 6);
      da.push_back(number(value));
      da_sigma.push_back(number(sigma));
      truth_da.push_back(t);
      da_error = std::max(da_error, std::abs(value - t));
    }
  }
  const auto& quality = c.results.items[static_cast<std::size_t>(protocol::ResultItem::kQuality)];
  out["Ka"] = ka;  // canonical upper triangle 11 12 13 22 23 33, counts/s per g
  out["Da"] = da;  // counts/s
  out["sigma_Ka"] = ka_sigma;
  out["sigma_Da"] = da_sigma;
  out["residual_rms_ug"] = quality ? number(quality->value) : Json(nullptr);
  out["poses"] = quality ? Json(quality->poses) : Json(nullptr);
  out["verdict"] = quality ? Json(quality->verdict) : Json(nullptr);
  out["passed"] = passed(c.results);
  const auto& certificate =
      c.results.items[static_cast<std::size_t>(protocol::ResultItem::kCertificate)];
  if (certificate && (certificate->certificate_flags & protocol::kCertificateKnown)) {
    out["certified"] = (certificate->certificate_flags & protocol::kCertified) != 0;
    out["region_sigma"] = number(certificate->region_sigma);
    out["relative_gap"] = number(certificate->relative_gap);
    out["rejected_poses"] = certificate->rejected_poses;
  }
  out["record_counter"] = c.record_counter;
  out["truth_Ka"] = truth_ka;
  out["truth_Da"] = truth_da;
  out["max_abs_error_Ka"] = number(ka_error);
  out["max_abs_error_Da"] = number(da_error);
  return out;
}

std::string summary(const char* what, const ResultSet& r) {
  const auto& quality = r.items[static_cast<std::size_t>(protocol::ResultItem::kQuality)];
  std::string s = std::string(what) + ": Ka11 " +
                  text("%.2f", r.value(protocol::ResultItem::kKa11)) + ", Ka22 " +
                  text("%.2f", r.value(protocol::ResultItem::kKa22)) + ", Ka33 " +
                  text("%.2f", r.value(protocol::ResultItem::kKa33)) + " counts/s per g; Da " +
                  text("%.2f", r.value(protocol::ResultItem::kDax)) + " " +
                  text("%.2f", r.value(protocol::ResultItem::kDay)) + " " +
                  text("%.2f", r.value(protocol::ResultItem::kDaz)) + " counts/s";
  if (quality) {
    s += text("; residual %.2f micro-g, verdict ", quality->value) +
         (quality->verdict == 0 ? "pass" : "FAIL");
  }
  return s;
}

bool same_parameters(const ResultSet& a, const ResultSet& b) {
  if (!a.complete() || !b.complete()) return false;
  for (std::size_t i = 0; i < protocol::kResultItems; ++i) {
    if (a.items[i]->value != b.items[i]->value || a.items[i]->sigma != b.items[i]->sigma ||
        a.items[i]->verdict != b.items[i]->verdict) {
      return false;
    }
  }
  return true;
}

// The whole scripted sequence; throws std::runtime_error at the first step that fails.
struct RunReport {
  Calibration self_calibration;
  Calibration recalibration;
  ResultSet after_power_cycle;
  std::uint16_t record_after_power_cycle = 0;
  bool suspect_after_power_cycle = false;
};

void run_sequence(World& world, TrafficMonitor& monitor, RunReport& report) {
  HostNode& host = world.host();
  const auto heartbeat_says = [&](std::uint16_t record) {
    const auto& h = host.heartbeat();
    return h && h->state == UnitState::kIdle && (h->flags & protocol::kFlagCalibrationValid) &&
           h->record_counter == record;
  };

  monitor.note("power-up on blank storage: the unit self-calibrates, guided by its status");
  world.power_up();
  world.run_until([&] { return heartbeat_says(1); }, 600, "the power-up self-calibration");
  report.self_calibration.results = host.results();
  report.self_calibration.truth = world.front_end().truth();
  report.self_calibration.record_counter = 1;
  monitor.note(summary("self-calibration (auto-committed, record 1)", host.results()));
  if (!passed(host.results())) throw std::runtime_error("the self-calibration did not pass");

  ForwardModel<double> aged = world.front_end().truth();
  aged.Ka(0, 0) *= 1.004;
  aged.Da(1) += 250.0;
  world.front_end().set_truth(aged);
  monitor.note("the sensor ages: x scale +0.4 %, y bias +250 counts/s; host recalibrates");

  host.clear_results();
  world.command(Opcode::kStartCalibration);
  world.run_until([&] { return host.status() && host.status()->state == UnitState::kAwaitingCommit; },
                  600, "the recalibration to await its commit");

  host.clear_results();
  world.command(Opcode::kReadParameters, {1, 0, 0, 0, 0, 0});
  world.run_until([&] { return host.results().complete(); }, 1.0, "the pending result frames");
  report.recalibration.results = host.results();
  report.recalibration.truth = aged;
  monitor.note(summary("pending result", host.results()));
  if (!passed(host.results())) throw std::runtime_error("the recalibration did not pass");

  monitor.note("host authorises the commit of the result it read: a challenge for commit, "
               "answered with HMAC-SHA-256 over it, the unit and the result frames");
  world.authorised(Opcode::kCommit);
  world.run_until([&] { return heartbeat_says(2); }, 5.0, "a heartbeat with record 2");
  report.recalibration.record_counter = 2;

  monitor.note("power cycle: a new Application on the same storage");
  world.power_up();
  world.run_until([&] { return heartbeat_says(2); }, 5.0, "the heartbeat after the power cycle");
  // Let the first static interval pass, where the unit checks |f| against 1 g.
  const std::uint64_t settle = world.now_us() + 4000000u;
  world.run_until([&] { return world.now_us() >= settle; }, 5.0, "the self-check");
  host.clear_results();
  world.command(Opcode::kReadParameters, {0, 0, 0, 0, 0, 0});
  world.run_until([&] { return host.results().complete(); }, 1.0, "the active result frames");
  report.after_power_cycle = host.results();
  report.record_after_power_cycle = host.heartbeat()->record_counter;
  report.suspect_after_power_cycle = (world.app().flags() & protocol::kFlagSuspect) != 0;
  if (!same_parameters(report.after_power_cycle, report.recalibration.results)) {
    throw std::runtime_error("the calibration active after the power cycle is not the committed one");
  }
  if (report.suspect_after_power_cycle) throw std::runtime_error("the self-check flagged the unit");
  monitor.note(summary("active after the power cycle (record 2)", report.after_power_cycle));
}

}  // namespace

int run_firmware(const FirmwareOptions& options, std::ostream& out) {
  if (options.node > protocol::kMaxNodeId) throw std::invalid_argument("node id above 15");
  std::ofstream log;
  if (!options.log_path.empty()) {
    log.open(options.log_path, std::ios::trunc);
    if (!log) throw std::runtime_error("cannot write " + options.log_path);
  }
  TrafficMonitor monitor(options.json ? nullptr : &out, log.is_open() ? &log : nullptr,
                         options.all_frames, options.quiet_pulses, World::epoch_us());
  World world(options, monitor);
  RunReport report;
  std::string failure;
  try {
    run_sequence(world, monitor, report);
  } catch (const std::runtime_error& e) {
    failure = e.what();
  }
  monitor.finish();
  const bool ok = failure.empty();
  if (!options.json) {
    if (ok) {
      out << "# OK: self-calibrated, recalibrated over CAN, committed, and in use after a power "
             "cycle ("
          << monitor.total() << " frames, " << text("%.1f", world.seconds())
          << " s simulated; largest poll() " << text("%.1f", world.poll_times().to_json()["max_us"].get<double>())
          << " us)\n";
    } else {
      out << "# FAILED: " << failure << '\n';
    }
    return ok ? 0 : 1;
  }

  Json j = Json::object();
  j["ok"] = ok;
  if (!ok) j["failure"] = failure;
  j["node"] = options.node;
  j["seed"] = options.seed;
  j["noise_ug"] = options.noise_ug;
  j["simulated_s"] = world.seconds();
  j["self_calibration"] = to_json(report.self_calibration);
  j["recalibration"] = to_json(report.recalibration);
  Json after = Json::object();
  after["record_counter"] = report.record_after_power_cycle;
  after["matches_commit"] = ok;
  after["suspect"] = report.suspect_after_power_cycle;
  j["after_power_cycle"] = after;
  Json frames = Json::object();
  frames["total"] = monitor.total();
  frames["pulse"] = monitor.count(protocol::Function::kPulse);
  frames["command"] = monitor.count(protocol::Function::kCommand);
  frames["ack"] = monitor.count(protocol::Function::kAck);
  frames["status"] = monitor.count(protocol::Function::kStatus);
  frames["heartbeat"] = monitor.count(protocol::Function::kHeartbeat);
  frames["result"] = monitor.results();
  frames["lost"] = world.frames_lost();
  j["frames"] = frames;
  j["storage_writes"] = world.storage().writes();
  j["led_transitions"] = world.io().led_history().size();
  j["poll"] = world.poll_times().to_json();
  out << j.dump(2) << '\n';
  return ok ? 0 : 1;
}

}  // namespace psocal::sim::tool
