#include "in_use_unit.hpp"

#include "psocal/firmware/record_model.hpp"
#include "psocal/sim/chamber.hpp"

#include <Eigen/Geometry>

#include <random>

namespace psocal::sim::tool::firmware_run {
namespace {

InverseModel<double> inverse_of(const firmware::CalibrationRecord& r) {
  InverseModel<double> inverse;
  if (firmware::inverse_of(r, inverse) != Status::kOk) throw std::runtime_error("singular record");
  return inverse;
}

// Moves the sensor as chance does in service: a pose held for a random dwell, then a turn to
// a random direction at a random rate, sometimes after a spell of handling (jolts of up to
// 15 degrees every 50 ms about where it was).
class ChanceMover {
 public:
  ChanceMover(SimFrontEnd& sensor, const InUseSettings& s, std::uint64_t seed)
      : sensor_(sensor), s_(s), random_(seed) {}

  /// Starts with a dwell where the sensor points now.
  void start(double now_s) { dwell(now_s); }

  void tick(double now_s) {
    switch (phase_) {
      case Phase::kDwell:
        if (now_s < until_s_) return;
        if (uniform(0, 1) < s_.handling_chance) {
          phase_ = Phase::kHandling;
          base_ = sensor_.up();
          until_s_ = now_s + uniform(1.0, s_.handling_max_s);
          next_jolt_s_ = now_s;
        } else {
          turn(now_s);
        }
        return;
      case Phase::kHandling:
        if (now_s >= until_s_) return turn(now_s);
        if (now_s >= next_jolt_s_) {
          const Eigen::AngleAxisd jolt(uniform(0, 15) * kPi / 180.0, direction());
          sensor_.set_up(jolt * base_);
          next_jolt_s_ = now_s + 0.05;
        }
        return;
      case Phase::kTurn: {
        const double t = std::min(1.0, (now_s - start_s_) / duration_s_);
        sensor_.set_up(Eigen::Quaterniond::Identity().slerp(t, rotation_) * from_);
        if (t >= 1.0) dwell(now_s);
        return;
      }
    }
  }

 private:
  enum class Phase { kDwell, kHandling, kTurn };
  static constexpr double kPi = 3.14159265358979323846;

  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(random_);
  }
  Vec3<double> direction() {
    std::normal_distribution<double> n;
    Vec3<double> v(n(random_), n(random_), n(random_));
    return v.norm() > 1e-9 ? Vec3<double>(v.normalized()) : Vec3<double>(0, 0, 1);
  }
  void dwell(double now_s) {
    phase_ = Phase::kDwell;
    until_s_ = now_s + uniform(s_.dwell_min_s, s_.dwell_max_s);
  }
  void turn(double now_s) {
    from_ = sensor_.up();
    const Vec3<double> to = direction();
    rotation_ = Eigen::Quaterniond::FromTwoVectors(from_, to);
    const double angle_deg = std::acos(std::clamp(from_.dot(to), -1.0, 1.0)) * 180.0 / kPi;
    duration_s_ = std::max(0.2, angle_deg / uniform(s_.turn_min_deg_s, s_.turn_max_deg_s));
    start_s_ = now_s;
    phase_ = Phase::kTurn;
  }

  SimFrontEnd& sensor_;
  InUseSettings s_;
  std::mt19937_64 random_;
  Phase phase_ = Phase::kDwell;
  double until_s_ = 0, next_jolt_s_ = 0, start_s_ = 0, duration_s_ = 1;
  Vec3<double> base_ = Vec3<double>(0, 0, 1), from_ = Vec3<double>(0, 0, 1);
  Eigen::Quaterniond rotation_ = Eigen::Quaterniond::Identity();
};

}  // namespace

InUseReport run_in_use(const FirmwareOptions& options, const InUseSettings& settings) {
  if (!(settings.ramp_s > 0) || !(settings.dwell_max_s >= settings.dwell_min_s) ||
      !(settings.dwell_min_s > 0) || !(settings.sample_period_s > 0) ||
      !(settings.curve_step_c > 0)) {
    throw std::invalid_argument("in-use: bad settings");
  }
  InUseReport report;
  report.settings = settings;
  // The factory: a constant 25 C, the power-up self-calibration on blank storage, guided by
  // the fixture, commits the record and the unit's first model (one point).
  TemperatureProfile profile(settings.factory_c, {});
  WorldTemperature temperature;
  temperature.profile = &profile;
  temperature.thermal =
      linear_sensitivity(settings.bias_ug_per_k, settings.scale_ppm_per_k, settings.factory_c);
  TrafficMonitor monitor(nullptr, nullptr, false, true, World::epoch_us());
  World world(options, monitor, temperature);
  HostClient& host = world.host();
  world.power_up();
  world.run_until(
      [&] {
        const auto& h = host.heartbeat();
        return h && h->state == UnitState::kIdle && (h->flags & protocol::kFlagCalibrationValid) &&
               h->record_counter == 1;
      },
      900, "the factory calibration");
  if (!world.app().thermal_store().has_active()) {
    throw std::runtime_error("the factory calibration wrote no thermal model");
  }
  const firmware::CalibrationRecord factory = world.app().store().active();
  const InverseModel<double> factory_inverse = inverse_of(factory);

  // In service: powered on in the cold, the ambient held, ramped and held again, the sensor
  // heating itself from its power-on; in-use learning with auto-commit on local counts.
  const double on_s = world.seconds();
  profile = TemperatureProfile(settings.factory_c,
                               {{on_s, settings.factory_c},
                                {0.0, settings.cold_c},
                                {settings.cold_hold_s, settings.cold_c},
                                {settings.ramp_s, settings.warm_c},
                                {settings.warm_hold_s, settings.warm_c}},
                               WarmUp{settings.self_heating_c, settings.self_heating_tau_s, on_s});
  firmware::AppConfig<double>& config = world.config();
  config.in_use = true;
  config.in_use_auto_commit = true;
  config.in_use_holdout = settings.holdout;
  config.pulse_input = firmware::PulseInput::kPulseSource;
  config.detector.max_dwell_s = 0;  // a chance pose ends when the unit moves again
  world.power_up();
  if (world.app().thermal_store().active_record(report.model_start) != Status::kOk) {
    throw std::runtime_error("the unit's thermal model cannot be read");
  }
  const std::uint32_t poses_before = world.app().counters().poses;

  ChanceMover mover(world.front_end(), settings, options.seed ^ 0xC4A7CEull);
  mover.start(0.0);
  report.service_s = settings.cold_hold_s + settings.ramp_s + settings.warm_hold_s;
  report.min_c = report.max_c = profile.sensor_c(on_s);
  std::size_t set_size = 0;
  bool ready = false;
  std::uint32_t record_at_ready = 0;
  double next_sample_s = 0;
  for (;;) {
    const double t_s = world.seconds() - on_s;
    const double sensor_c = profile.sensor_c(world.seconds());
    report.min_c = std::min(report.min_c, sensor_c);
    report.max_c = std::max(report.max_c, sensor_c);
    if (t_s >= next_sample_s) {
      const ForwardModel<double> truth =
          truth_at(world.front_end().truth(), temperature.thermal, sensor_c);
      report.samples.push_back({t_s, sensor_c, norm_error_ug(truth, world.app().active()),
                                norm_error_ug(truth, factory_inverse)});
      next_sample_s += settings.sample_period_s;
    }
    if (t_s >= report.service_s) break;
    mover.tick(t_s);
    world.step();
    // What the unit did, from what it exposes: a pose set emptied in idle is a candidate
    // solve that ended; the candidate_ready flag rises when one passed and falls when it was
    // committed (a new record) or dropped.
    firmware::Application<double>& app = world.app();
    const std::size_t size = app.poses().size();
    if (set_size > 0 && size == 0) ++report.solves;
    set_size = size;
    const bool now_ready = (app.flags() & protocol::kFlagCandidateReady) != 0;
    const std::uint32_t record = app.store().active().write_counter;
    if (now_ready && !ready) {
      InUseCandidate c;
      c.solved_s = t_s;
      c.sensor_c = sensor_c;
      report.candidates.push_back(c);
      record_at_ready = record;
    } else if (!now_ready && ready) {
      InUseCandidate& c = report.candidates.back();
      c.judged_s = t_s;
      c.committed = record != record_at_ready;
      if (c.committed) {
        ++report.committed;
        if (world.last_model_frame()) c.said = *world.last_model_frame();
      } else {
        ++report.lost;
      }
    }
    ready = now_ready;
  }
  report.poses = world.app().counters().poses - poses_before;
  if (world.app().thermal_store().active_record(report.model_end) != Status::kOk) {
    throw std::runtime_error("the unit's thermal model cannot be read");
  }

  const double lo = std::floor(report.min_c / settings.curve_step_c) * settings.curve_step_c;
  const double hi = std::ceil(report.max_c / settings.curve_step_c) * settings.curve_step_c;
  for (double t_c = lo; t_c <= hi + 1e-9; t_c += settings.curve_step_c) {
    const ForwardModel<double> truth =
        truth_at(world.front_end().truth(), temperature.thermal, t_c);
    InUseCurvePoint p;
    p.temperature_c = t_c;
    p.factory_ug = norm_error_ug(truth, factory_inverse);
    p.start_ug = norm_error_ug(truth, model_at(report.model_start.model, t_c));
    p.end_ug = norm_error_ug(truth, model_at(report.model_end.model, t_c));
    report.curve.push_back(p);
  }
  return report;
}

}  // namespace psocal::sim::tool::firmware_run
