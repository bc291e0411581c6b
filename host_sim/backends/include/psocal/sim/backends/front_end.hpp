// A simulated accelerometer front-end node: the host_sim accelerometer model (true Ka and
// Da, white noise, whole pulses per gate with the unfinished pulse carried to the next gate)
// read every gate interval and sent as protocol PulseFrames for one unit's node id, with the
// 10-bit sequence. A gate the fault model drops is not sent, but its sequence number is used
// up, so the unit sees the gap.
#pragma once

#include "psocal/hal/can_link.hpp"
#include "psocal/hal/clock.hpp"
#include "psocal/sim/accelerometer.hpp"
#include "psocal/sim/thermal.hpp"

#include <cstdint>
#include <memory>

namespace psocal::sim {

struct FrontEndConfig {
  std::uint8_t node_id = 0;       ///< The unit the frames are for, 0..15.
  std::uint32_t gate_us = 10000;  ///< Gate interval, > 0.
  /// The sensor; its gate_seconds is replaced by gate_us and quantise is forced on.
  AccelerometerConfig sensor{};
  std::uint64_t seed = 1;
  /// The sensor's temperature against time since power_on_us; null: the truth never drifts.
  /// Held, not copied: it must outlive the front-end.
  const TemperatureProfile* temperature = nullptr;
  ThermalSensitivity thermal{};   ///< How the truth drifts with that temperature.
  std::uint64_t power_on_us = 0;  ///< Clock time of power-on (the profile's time 0).
};

class SimFrontEnd {
 public:
  /// Throws std::invalid_argument for a node id above 15, a zero gate or a bad sensor.
  SimFrontEnd(hal::CanLink& link, const hal::Clock& clock, const FrontEndConfig& config);

  /// Points the sensor: `up` is the direction of the specific force (1 g) in the sensor
  /// frame; it need not be normalised.
  void set_up(const Vec3<double>& up);
  const Vec3<double>& up() const { return up_; }
  /// Replaces the true sensor (an aged or damaged one), keeping time and sequence.
  void set_truth(const ForwardModel<double>& truth);
  /// The truth at the reference temperature (truth_at() gives it at another).
  const ForwardModel<double>& truth() const { return config_.sensor.truth; }
  /// Sends one frame for every gate that has ended since the last call.
  void tick();
  /// Stops (or restarts) the front-end, as when its cable is pulled.
  void set_running(bool running) { running_ = running; }

  /// Frames handed to the link; only grows.
  std::uint32_t frames_sent() const { return frames_sent_; }
  /// Gates the fault model dropped; only grows.
  std::uint32_t gates_dropped() const { return gates_dropped_; }

 private:
  hal::CanLink& link_;
  const hal::Clock& clock_;
  FrontEndConfig config_;
  std::unique_ptr<SimulatedAccelerometer> sensor_;
  Vec3<double> up_ = Vec3<double>(0, 0, 1);
  std::uint64_t next_gate_end_us_;
  std::uint16_t sequence_ = 0;
  bool running_ = true;
  std::uint32_t frames_sent_ = 0;
  std::uint32_t gates_dropped_ = 0;
};

}  // namespace psocal::sim
