// psocal-sim bus: sixteen units (or fewer) calibrating at once on one simulated CAN bus. Each
// unit has its own pulse front-end (a random sensor), its own pose fixture following its
// guidance, its own storage and lines; all share the bus and one clock. The units boot on
// blank storage, so each runs its power-up self-calibration and commits it. Checked: every
// unit stores a passing calibration within 200 micro-g of its own truth, and no frame is lost
// (no drops, no overruns, no sequence gaps). Measured: the exact bits of every frame on the
// wire (stuff bits included), so the bus load at 500 kbit/s and 1 Mbit/s, and from it how
// many units one bus carries at each pulse rate.
#include "commands.hpp"
#include "json_models.hpp"

#include "psocal/firmware/application.hpp"
#include "psocal/firmware/record_model.hpp"
#include "psocal/gauge.hpp"
#include "psocal/protocol/codec.hpp"
#include "psocal/sim/backends/bus_model.hpp"
#include "psocal/sim/backends/candump.hpp"
#include "psocal/sim/backends/front_end.hpp"
#include "psocal/sim/backends/pose_fixture.hpp"
#include "psocal/sim/backends/sim_can_bus.hpp"
#include "psocal/sim/backends/sim_clock.hpp"
#include "psocal/sim/backends/sim_digital_io.hpp"
#include "psocal/sim/backends/sim_storage.hpp"
#include "psocal/sim/random_sensor.hpp"
#include "psocal/sim/table2.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace psocal::sim::tool {
namespace {

constexpr double kBitRates[] = {500000.0, 1000000.0};
constexpr std::uint32_t kRateGatesUs[] = {10000, 5000, 2000, 1000, 500};
constexpr double kLoadLimits[] = {1.0, 0.7};
// A result is correct when it passes its own quality check and every parameter is within
// this of the truth, as a fraction of the nominal scale (micro-g of full scale).
constexpr double kMaxErrorUg = 200.0;

struct Unit {
  Unit(SimCanBus& bus, SimClock& clock, std::uint8_t node, const ForwardModel<double>& truth,
       const BusOptions& options)
      : link(bus.attach("unit" + std::to_string(node))),
        front_link(bus.attach("front" + std::to_string(node))),
        fixture_link(bus.attach("fixture" + std::to_string(node))),
        io(clock),
        front_end(front_link, clock, front_end_config(node, truth, options)),
        fixture(fixture_link, clock, front_end, fixture_config(node)),
        truth_model(truth) {
    // The unit's controller takes its own pulse and command frames only, as psocald's
    // CAN_RAW_FILTER does; the fixture its own status frames.
    link.set_filters({{protocol::frame_id(protocol::Function::kPulse, node), 0x7FF},
                      {protocol::frame_id(protocol::Function::kCommand, node), 0x7FF}});
    fixture_link.set_filters({{protocol::frame_id(protocol::Function::kStatus, node), 0x7FF}});
    front_link.set_filters({{0x7FF, 0x7FF}});  // hears nothing it needs
    config.node_id = node;
    config.nominal = table2_nominal();
    config.can_gate_us = options.gate_us;
    config.detector.max_dwell_s = 2.5;
    config.seed = static_cast<std::uint32_t>(options.seed) + node;
    app = std::make_unique<firmware::Application<double>>(
        firmware::Platform{clock, link, io, storage, nullptr, nullptr});
    const Status started = app->start(config);
    if (started != Status::kOk) {
      throw std::runtime_error(std::string("unit refused to start: ") + to_string(started));
    }
  }
  static FrontEndConfig front_end_config(std::uint8_t node, const ForwardModel<double>& truth,
                                         const BusOptions& options) {
    FrontEndConfig c;
    c.node_id = node;
    c.gate_us = options.gate_us;
    c.sensor.truth = truth;
    // Noise per gate reading in micro-g; the model wants counts per second at a 10 ms gate.
    c.sensor.noise = options.noise_ug * 1e-6 * table2_nominal().scale(0);
    c.seed = options.seed * 100 + node;
    return c;
  }
  static FixtureConfig fixture_config(std::uint8_t node) {
    FixtureConfig c;
    c.node_id = node;
    return c;
  }
  bool done() const {
    return app->state() == protocol::UnitState::kIdle && app->store().has_active();
  }

  SimCanEndpoint& link;
  SimCanEndpoint& front_link;
  SimCanEndpoint& fixture_link;
  SimDigitalIo io;
  SimStorage storage;
  SimFrontEnd front_end;
  PoseFixture fixture;
  ForwardModel<double> truth_model;
  firmware::AppConfig<double> config{};
  std::unique_ptr<firmware::Application<double>> app;
  std::uint64_t done_at_us = 0;
};

/// Largest error of the stored record against the canonical truth, in its own sigmas
/// (`in_sigmas`) or in micro-g equivalent (relative to the nominal scale, times 1e6).
double worst_error(const Unit& u, bool in_sigmas) {
  ForwardModel<double> truth;
  if (canonicalise(u.truth_model, truth) != Status::kOk) throw std::runtime_error("singular truth");
  const firmware::CalibrationRecord& r = u.app->store().active();
  double worst = 0;
  for (int i = 0; i < firmware::kRecordKaEntries; ++i) {
    const int column = firmware::ka_column(i);
    const double error = std::abs(r.Ka[i] - truth.Ka(firmware::ka_row(i), column));
    worst = std::max(worst, in_sigmas ? error / std::max(static_cast<double>(r.sigma_Ka[i]), 1e-9)
                                      : error / u.config.nominal.scale(column) * 1e6);
  }
  for (int i = 0; i < 3; ++i) {
    const double error = std::abs(r.Da[i] - truth.Da(i));
    worst = std::max(worst, in_sigmas ? error / std::max(static_cast<double>(r.sigma_Da[i]), 1e-9)
                                      : error / u.config.nominal.scale(i) * 1e6);
  }
  return worst;
}

std::string text(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

}  // namespace

int run_bus(const BusOptions& options, std::ostream& out) {
  if (options.units < 1 || options.units > 16) throw std::invalid_argument("--units: 1 to 16");
  SimClock clock;
  SimCanConfig bus_config;
  SimCanBus bus(clock, bus_config);
  BusLoadMeter meter;
  std::uint64_t pulse_frames = 0, pulse_bits = 0;
  bus.observe([&](const hal::CanFrame& frame, const SimCanEndpoint&) {
    meter.add(frame, clock.now_us());
    if (protocol::function_of(frame.id) == static_cast<std::uint8_t>(protocol::Function::kPulse)) {
      ++pulse_frames;
      pulse_bits += frame_bits(frame);
    }
  });
  Rng rng(options.seed);
  std::vector<std::unique_ptr<Unit>> units;
  RandomSensorBounds bounds;
  for (unsigned n = 0; n < options.units; ++n) {
    const RandomSensor sensor = random_sensor(table2_nominal(), bounds, rng);
    units.push_back(
        std::make_unique<Unit>(bus, clock, static_cast<std::uint8_t>(n), sensor.truth, options));
  }
  const std::uint64_t start_us = clock.now_us();
  const std::uint64_t deadline = start_us + static_cast<std::uint64_t>(options.timeout_s * 1e6);
  std::size_t finished = 0;
  while (finished < units.size() && clock.now_us() < deadline) {
    clock.advance_us(1000);  // one millisecond: every node once
    finished = 0;
    for (auto& u : units) {
      u->front_end.tick();
      u->fixture.tick();
      u->app->poll();
      if (u->done()) {
        if (u->done_at_us == 0) u->done_at_us = clock.now_us();
        ++finished;
      }
    }
  }
  const std::uint64_t end_us = clock.now_us();
  const double seconds = static_cast<double>(end_us - start_us) * 1e-6;

  // Every result correct, no frame lost.
  std::uint64_t lost = 0, gaps = 0, sent = 0;
  double worst = 0, worst_ug = 0;
  std::size_t passed = 0;
  Json per_unit = Json::array();
  for (const auto& u : units) {
    for (const SimCanEndpoint* e : {&u->link, &u->front_link, &u->fixture_link}) {
      lost += e->errors().dropped + e->errors().controller;
    }
    gaps += u->app->counters().pulse_gaps;
    sent += u->front_end.frames_sent();
    const bool stored = u->app->store().has_active();
    const double sigmas = stored ? worst_error(*u, true) : NAN;
    const double ug = stored ? worst_error(*u, false) : NAN;
    const bool ok = stored && u->app->store().active().verdict == 0 && ug <= kMaxErrorUg;
    if (ok) ++passed;
    if (stored) {
      worst = std::max(worst, sigmas);
      worst_ug = std::max(worst_ug, ug);
    }
    per_unit.push_back(
        Json{{"node", u->config.node_id},
             {"stored", stored},
             {"verdict", stored ? u->app->store().active().verdict : 255},
             {"worst_error_sigmas", number(sigmas)},
             {"worst_error_ug", number(ug)},
             {"done_s",
              number(u->done_at_us ? static_cast<double>(u->done_at_us - start_us) * 1e-6 : NAN)},
             {"pulse_gaps", u->app->counters().pulse_gaps}});
  }

  // The load, and the capacity of one bus per pulse rate (from the measured frame lengths:
  // the pulse frames' mean, and everything else per unit per second).
  const double pulse_mean_bits =
      pulse_frames ? static_cast<double>(pulse_bits) / static_cast<double>(pulse_frames) : 0;
  const double other_bits_per_unit_s =
      static_cast<double>(meter.bits() - pulse_bits) / seconds / static_cast<double>(units.size());
  Json loads = Json::object();
  for (double rate : kBitRates) {
    loads[text("%.0f", rate)] =
        Json{{"mean", meter.mean_load(rate, end_us)}, {"peak_100ms", meter.peak_load(rate)}};
  }
  Json capacity = Json::array();
  for (std::uint32_t gate : kRateGatesUs) {
    const double pulse_rate = 1e6 / gate;
    Json row = Json{{"pulse_rate_hz", pulse_rate}};
    for (double rate : kBitRates) {
      for (double limit : kLoadLimits) {
        const double unit_bits = pulse_rate * pulse_mean_bits + other_bits_per_unit_s;
        const double worst_case = pulse_rate * worst_case_frame_bits(8) + other_bits_per_unit_s;
        const std::string key =
            text("%.0f", rate / 1000) + "k_at_" + text("%.0f", limit * 100) + "pct";
        row[key] = std::min(16.0, std::floor(limit * rate / unit_bits));
        row[key + "_worst_stuffing"] = std::min(16.0, std::floor(limit * rate / worst_case));
      }
    }
    capacity.push_back(row);
  }
  const bool ok = passed == units.size() && lost == 0 && gaps == 0;
  Json report = Json{{"units", units.size()},
                     {"gate_us", options.gate_us},
                     {"simulated_s", seconds},
                     {"passed", passed},
                     {"worst_error_sigmas", number(worst)},
                     {"worst_error_ug", number(worst_ug)},
                     {"frames_on_wire", meter.frames()},
                     {"pulse_frames_sent", sent},
                     {"frames_lost", lost},
                     {"pulse_gaps", gaps},
                     {"pulse_frame_mean_bits", pulse_mean_bits},
                     {"pulse_frame_worst_bits", worst_case_frame_bits(8)},
                     {"other_bits_per_unit_s", other_bits_per_unit_s},
                     {"bus_load", loads},
                     {"units_per_bus", capacity},
                     {"per_unit", per_unit},
                     {"ok", ok}};
  if (options.json) {
    out << report.dump(2) << '\n';
    return ok ? 0 : 1;
  }
  out << units.size() << " units at " << text("%.0f", 1e6 / options.gate_us)
      << " pulse frames/s each, calibrated at once in " << text("%.1f", seconds)
      << " s of simulated time: " << passed << " passed (worst parameter error "
      << text("%.0f", worst_ug) << " micro-g of full scale, " << text("%.2f", worst)
      << " reported sigma), " << lost << " frames lost, " << gaps << " sequence gaps\n";
  out << "bus: " << meter.frames() << " frames; pulse frame " << text("%.1f", pulse_mean_bits)
      << " bits on average (worst case " << worst_case_frame_bits(8) << "); other traffic "
      << text("%.0f", other_bits_per_unit_s) << " bit/s per unit\n";
  for (double rate : kBitRates) {
    out << "load at " << text("%.0f", rate / 1000) << " kbit/s: mean "
        << text("%.1f", 100 * meter.mean_load(rate, end_us)) << " %, peak (100 ms) "
        << text("%.1f", 100 * meter.peak_load(rate)) << " %\n";
  }
  out << "units one bus carries (at most 16 node ids), load <= 100 % / 70 %, measured "
         "stuffing (worst-case stuffing):\n";
  out << "  pulse rate   500 kbit/s            1 Mbit/s\n";
  for (const Json& row : capacity) {
    out << "  " << text("%6.0f", row["pulse_rate_hz"].get<double>()) << " Hz";
    for (const char* r : {"500k", "1000k"}) {
      const std::string base = std::string(r) + "_at_";
      out << "   " << text("%2.0f", row[base + "100pct"].get<double>()) << " / "
          << text("%2.0f", row[base + "70pct"].get<double>()) << " ("
          << text("%2.0f", row[base + "100pct_worst_stuffing"].get<double>()) << " / "
          << text("%2.0f", row[base + "70pct_worst_stuffing"].get<double>()) << ")";
    }
    out << '\n';
  }
  out << (ok ? "ok\n" : "FAILED\n");
  return ok ? 0 : 1;
}

int run_busload(const std::string& log_path, std::ostream& out) {
  std::ifstream in(log_path);
  if (!in) throw std::runtime_error("cannot read " + log_path);
  BusLoadMeter meter;
  std::uint64_t first_us = 0, last_us = 0;
  std::string line;
  while (std::getline(in, line)) {
    const auto logged = parse_candump_log_line(line);
    if (!logged) continue;
    const std::uint64_t t = logged->seconds * 1000000u + logged->microseconds;
    if (meter.frames() == 0) first_us = t;
    last_us = std::max(last_us, t);
    meter.add(logged->frame, t);
  }
  if (meter.frames() == 0) throw std::runtime_error(log_path + ": no frames");
  const double seconds = static_cast<double>(last_us - first_us) * 1e-6;
  out << meter.frames() << " frames in " << text("%.2f", seconds) << " s, "
      << text("%.1f", static_cast<double>(meter.bits()) / static_cast<double>(meter.frames()))
      << " bits each on average";
  for (double rate : kBitRates) {
    out << "; load at " << text("%.0f", rate / 1000) << " kbit/s: mean "
        << text("%.1f", 100 * meter.mean_load(rate, last_us + 1)) << " %, peak (100 ms) "
        << text("%.1f", 100 * meter.peak_load(rate)) << " %";
  }
  out << '\n';
  return 0;
}

}  // namespace psocal::sim::tool
