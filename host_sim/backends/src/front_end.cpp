#include "psocal/sim/backends/front_end.hpp"

#include "psocal/protocol/codec.hpp"
#include "psocal/protocol/hal_frames.hpp"

#include <cmath>
#include <stdexcept>

namespace psocal::sim {

SimFrontEnd::SimFrontEnd(hal::CanLink& link, const hal::Clock& clock, const FrontEndConfig& config)
    : link_(link), clock_(clock), config_(config) {
  if (config.node_id > protocol::kMaxNodeId) throw std::invalid_argument("node id above 15");
  if (config.gate_us == 0) throw std::invalid_argument("gate interval must be > 0");
  config_.sensor.gate_seconds = static_cast<double>(config.gate_us) * 1e-6;
  config_.sensor.quantise = true;
  sensor_ = std::make_unique<SimulatedAccelerometer>(config_.sensor, config.seed);
  next_gate_end_us_ = clock.now_us() + config.gate_us;
}

void SimFrontEnd::set_up(const Vec3<double>& up) { up_ = up.normalized(); }

void SimFrontEnd::set_truth(const ForwardModel<double>& truth) {
  config_.sensor.truth = truth;
  // A fresh counter: its sub-pulse phase is drawn anew, as after a power cycle of the sensor.
  sensor_ = std::make_unique<SimulatedAccelerometer>(config_.sensor, config_.seed + 1);
}

void SimFrontEnd::tick() {
  // The front-end only talks: what it hears is discarded (a real one filters it out), so its
  // receive queue never overruns.
  hal::CanFrame heard;
  while (link_.receive(heard)) {
  }
  const std::uint64_t now = clock_.now_us();
  while (next_gate_end_us_ <= now) {
    next_gate_end_us_ += config_.gate_us;
    if (!running_) continue;
    if (config_.temperature != nullptr) {
      // The truth of the gate's middle: drift within one gate is far below its noise.
      const double mid_s = (static_cast<double>(next_gate_end_us_ - config_.power_on_us) -
                            1.5 * static_cast<double>(config_.gate_us)) *
                           1e-6;
      sensor_->drift_to(
          truth_at(config_.sensor.truth, config_.thermal, config_.temperature->sensor_c(mid_s)));
    }
    const std::optional<Vec3<double>> rate = sensor_->read_gate(up_);
    protocol::PulseFrame pulse;
    pulse.sequence = static_cast<std::uint16_t>(sequence_ & 0x3FFu);
    sequence_ = static_cast<std::uint16_t>((sequence_ + 1u) & 0x3FFu);
    if (!rate) {
      ++gates_dropped_;
      continue;
    }
    // The model reports whole pulses divided by the gate; multiply back to the count.
    for (int a = 0; a < 3; ++a) {
      pulse.counts[a] =
          static_cast<std::int32_t>(std::llround((*rate)(a)*config_.sensor.gate_seconds));
    }
    link_.send(protocol::to_hal(protocol::encode(pulse, config_.node_id)));
    ++frames_sent_;
  }
}

}  // namespace psocal::sim
