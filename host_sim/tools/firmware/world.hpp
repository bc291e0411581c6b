// psocal-sim firmware's simulated world: every node on one bus, one clock, the unit's
// Application on the simulated backends, and the time each poll() took.
#pragma once

#include "common.hpp"
#include "psocal/sim/backends/traffic_monitor.hpp"

#include <deque>

namespace psocal::sim::tool::firmware_run {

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
        const std::size_t at =
            static_cast<std::size_t>(std::ceil(0.999 * static_cast<double>(sorted.size()))) - 1;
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

/// What a chamber gives the world: the sensor's temperature and how the true sensor drifts
/// with it. No profile: no temperature sensor and no drift.
struct WorldTemperature {
  const TemperatureProfile* profile = nullptr;  ///< Held, not copied: it outlives the world.
  ThermalSensitivity thermal{};
};

constexpr std::uint32_t kGateUs = 10000;  // the front-end's gate: 100 pulse frames a second

/// The unit's own counter (hal::PulseSource, PulseInput::kPulseSource): the front-end's gate
/// readings reach the unit through it rather than through its CAN link, as on a unit that
/// counts its sensor's pulses itself. A gate the front-end dropped is a gap in the sequence.
class LocalCounter final : public hal::PulseSource {
 public:
  void push(const protocol::PulseFrame& frame) {
    hal::PulseSample sample;
    for (int a = 0; a < 3; ++a) sample.counts[a] = frame.counts[a];
    sample.interval_us = kGateUs;
    // Widened from the frame's 10 bits: any step other than +1 stays a gap.
    sequence_ += started_ ? ((frame.sequence - last_) & 0x3FFu) : 0u;
    started_ = true;
    last_ = frame.sequence;
    sample.sequence = sequence_;
    queue_.push_back(sample);
  }
  hal::PulseRead poll(hal::PulseSample& out) override {
    if (queue_.empty()) return hal::PulseRead::kNone;
    out = queue_.front();
    queue_.pop_front();
    return hal::PulseRead::kSample;
  }
  hal::PulseKind kind() const override { return hal::PulseKind::kAccumulated; }

 private:
  std::deque<hal::PulseSample> queue_;
  std::uint32_t sequence_ = 0;
  std::uint16_t last_ = 0;
  bool started_ = false;
};

struct Calibration {
  ResultSet results;
  ForwardModel<double> truth;
  std::uint16_t record_counter = 0;
};

// The world is also how the host waits for an answer: by stepping it.
class World final : public host::AnswerWait {
 public:
  World(const FirmwareOptions& options, TrafficMonitor& monitor, WorldTemperature temperature = {})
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
        front_end_(front_link_, clock_, front_end_config(options, temperature)),
        fixture_(fixture_link_, clock_, front_end_, fixture_config(options)),
        host_(host_link_, static_cast<std::uint8_t>(options.node)) {
    bus_.observe([this](const hal::CanFrame& frame, const SimCanEndpoint&) {
      monitor_.on_frame(frame);
      protocol::ThermalModelFrame model;
      if (protocol::decode(protocol::to_protocol(frame), model) == protocol::DecodeError::kOk) {
        last_model_frame_ = model;
        ++model_frames_;
      }
      protocol::PulseFrame pulse;
      if (config_.pulse_input == firmware::PulseInput::kPulseSource &&
          protocol::decode(protocol::to_protocol(frame), pulse) == protocol::DecodeError::kOk &&
          protocol::node_of(frame.id) == config_.node_id) {
        counter_.push(pulse);
      }
    });
    if (temperature.profile != nullptr) {
      temperature_sensor_ =
          std::make_unique<SimTemperatureSensor>(clock_, *temperature.profile, epoch_us());
    }
    config_.node_id = static_cast<std::uint8_t>(options.node);
    config_.nominal = table2_nominal();
    config_.detector.max_dwell_s = 2.5;  // a pose held still is reported without a move
    config_.seed = static_cast<std::uint32_t>(options.seed);
  }

  std::uint64_t now_us() const { return clock_.now_us(); }
  HostClient& host() { return host_; }
  SimFrontEnd& front_end() { return front_end_; }
  const SimStorage& storage() const { return storage_; }
  /// The unit's thermal model area (a 2048-byte slot each, as the records' discipline).
  const SimStorage& thermal_storage() const { return thermal_storage_; }
  /// The last thermal model frame (0x61) on the bus, if any.
  const std::optional<protocol::ThermalModelFrame>& last_model_frame() const {
    return last_model_frame_;
  }
  /// Thermal model frames (0x61) seen on the bus; only grows.
  std::uint32_t model_frames() const { return model_frames_; }
  /// The unit's configuration, taken at the next power_up(). With PulseInput::kPulseSource
  /// the unit counts through its LocalCounter.
  firmware::AppConfig<double>& config() { return config_; }
  const SimDigitalIo& io() const { return io_; }
  const PollTimes& poll_times() const { return times_; }
  firmware::Application<double>& app() { return *app_; }
  std::uint8_t node() const { return config_.node_id; }

  /// Powers the unit up (or again): a new Application on the same storage and lines.
  void power_up() {
    monitor_.forget_periodic();
    app_.reset();
    unit_link_.reset();
    app_ = std::make_unique<firmware::Application<double>>(firmware::Platform{
        clock_, unit_link_, io_, storage_,
        config_.pulse_input == firmware::PulseInput::kPulseSource ? &counter_ : nullptr,
        &device_key_, &entropy_, temperature_sensor_.get(), &thermal_storage_});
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
        monitor_.note(text("%.3f s ", seconds()) + "unit asks for pose " + std::to_string(asked_) +
                      ": " + schedule_pose_name(asked_));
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

  /// One answer awaited by the host: a second of simulated time, else run_until() throws.
  bool until(const std::function<bool()>& done, const char* what) override {
    run_until(done, 1.0, what);
    return true;
  }

  /// Sends a command and waits for its ack; throws unless the ack is ok.
  protocol::AckFrame command(Opcode opcode, const std::array<std::uint8_t, 6>& args = {}) {
    const protocol::AckFrame ack = *host_.command(*this, opcode, args);
    if (ack.code != AckCode::kOk) {
      throw std::runtime_error("command refused: " + describe_ack(ack));
    }
    return ack;
  }

  /// Asks for a challenge bound to `opcode` and answers it with the service key, so the unit
  /// runs that command; throws unless it is acknowledged ok. A commit is bound to the result
  /// frames the host received last (read_parameters 1 first).
  protocol::AckFrame authorised(Opcode opcode, std::uint8_t arg0 = 0) {
    hal::HmacAuthenticator service_key(key_bytes(), sizeof kDemoDeviceKey - 1);
    const host::AuthOutcome outcome =
        host_.authorise(*this, opcode, arg0, config_.unit_id, service_key);
    switch (outcome.step) {
      case host::AuthStep::kRan: break;
      case host::AuthStep::kNoResultToBind:
        throw std::runtime_error("no complete result to bind the commit to");
      case host::AuthStep::kChallengeRefused:
        throw std::runtime_error("challenge refused: " + describe_ack(outcome.ack));
      case host::AuthStep::kNoChallenge:
      case host::AuthStep::kManyChallenges:
        throw std::runtime_error("no single challenge answered the request");
      case host::AuthStep::kKeyCannotSign:
        throw std::runtime_error("the service key cannot compute a response");
      case host::AuthStep::kChallengeUnanswered:
      case host::AuthStep::kResponseUnanswered:  // until() throws first
        throw std::runtime_error("no answer to the authorisation");
    }
    if (outcome.ack.code != AckCode::kOk) {
      throw std::runtime_error("refused: " + describe_ack(outcome.ack));
    }
    return outcome.ack;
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
  static FrontEndConfig front_end_config(const FirmwareOptions& options,
                                         const WorldTemperature& temperature) {
    FrontEndConfig c;
    c.temperature = temperature.profile;
    c.thermal = temperature.thermal;
    c.power_on_us = epoch_us();
    c.node_id = static_cast<std::uint8_t>(options.node);
    c.gate_us = kGateUs;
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
  SimStorage thermal_storage_{2048};
  hal::HmacAuthenticator device_key_;
  hal::EntropyStub entropy_;  // seeded from --seed: a run is reproducible, never a product source
  std::unique_ptr<SimTemperatureSensor> temperature_sensor_;  // with a chamber's profile only
  std::optional<protocol::ThermalModelFrame> last_model_frame_;
  std::uint32_t model_frames_ = 0;
  LocalCounter counter_;
  SimFrontEnd front_end_;
  PoseFixture fixture_;
  HostClient host_;
  firmware::AppConfig<double> config_{};
  std::unique_ptr<firmware::Application<double>> app_;
  PollTimes times_;
  std::uint8_t asked_ = 0xFF;
};

}  // namespace psocal::sim::tool::firmware_run
