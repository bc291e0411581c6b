#include "psocal/sim/backends/sim_can_bus.hpp"

#include <algorithm>

namespace psocal::sim {

SimCanEndpoint::SimCanEndpoint(SimCanBus& bus, std::string name, const SimCanConfig& config)
    : bus_(bus), name_(std::move(name)), config_(config) {}

bool SimCanEndpoint::can_transmit() {
  if (bus_off_ && recover_at_us_ != 0 && bus_.clock().now_us() >= recover_at_us_) recover();
  return !bus_off_ && !transmit_blocked_;
}

hal::CanSend SimCanEndpoint::send(const hal::CanFrame& frame) {
  if (frame.id > 0x7FFu || frame.length > 8) {
    ++errors_.dropped;
    return hal::CanSend::kDropped;
  }
  // Frames already waiting go first, so a send never overtakes the queue.
  if (transmit_queue_.empty() && can_transmit()) {
    bus_.put_on_wire(frame, *this);
    return hal::CanSend::kSent;
  }
  if (transmit_queue_.size() >= config_.transmit_capacity) {
    ++errors_.dropped;
    return hal::CanSend::kDropped;
  }
  transmit_queue_.push_back(frame);
  ++errors_.retried;
  return hal::CanSend::kQueued;
}

bool SimCanEndpoint::receive(hal::CanFrame& out) {
  if (receive_queue_.empty()) return false;
  out = receive_queue_.front();
  receive_queue_.pop_front();
  return true;
}

void SimCanEndpoint::flush() {
  while (!transmit_queue_.empty() && can_transmit()) {
    const hal::CanFrame frame = transmit_queue_.front();
    transmit_queue_.pop_front();
    bus_.put_on_wire(frame, *this);
  }
}

hal::BusState SimCanEndpoint::state() const {
  return bus_off_ ? hal::BusState::kBusOff : error_state_;
}

void SimCanEndpoint::inject_bus_off(std::uint64_t recovery_us) {
  if (!bus_off_) ++errors_.bus_off;
  bus_off_ = true;
  recover_at_us_ = recovery_us == 0 ? 0 : bus_.clock().now_us() + recovery_us;
}

void SimCanEndpoint::recover() {
  if (!bus_off_) return;
  bus_off_ = false;
  recover_at_us_ = 0;
  error_state_ = hal::BusState::kActive;
  ++errors_.restarted;
}

void SimCanEndpoint::set_error_state(hal::BusState state) {
  if (state == hal::BusState::kBusOff) return inject_bus_off(0);
  error_state_ = state;
  if (state == hal::BusState::kPassive) ++errors_.controller;
}

void SimCanEndpoint::reset() {
  receive_queue_.clear();
  transmit_queue_.clear();
}

void SimCanEndpoint::deliver(const hal::CanFrame& frame) {
  if (bus_off_ && recover_at_us_ != 0 && bus_.clock().now_us() >= recover_at_us_) recover();
  if (!on_bus()) return;  // a bus-off controller hears nothing
  if (!filters_.empty() &&
      std::none_of(filters_.begin(), filters_.end(),
                   [&](const SimCanFilter& f) { return (frame.id & f.mask) == (f.id & f.mask); })) {
    return;  // not for this controller
  }
  if (receive_queue_.size() >= config_.receive_capacity) {
    ++errors_.controller;  // receive overrun: the frame is lost to this endpoint only
    return;
  }
  receive_queue_.push_back(frame);
}

SimCanBus::SimCanBus(const hal::Clock& clock, SimCanConfig config)
    : clock_(clock), config_(config) {}

SimCanEndpoint& SimCanBus::attach(std::string name) {
  endpoints_.push_back(
      std::unique_ptr<SimCanEndpoint>(new SimCanEndpoint(*this, std::move(name), config_)));
  return *endpoints_.back();
}

void SimCanBus::put_on_wire(hal::CanFrame frame, const SimCanEndpoint& sender) {
  for (std::uint8_t i = frame.length; i < 8; ++i) frame.data[i] = 0;  // as the HAL promises
  frame.timestamp_us = clock_.now_us();
  ++frames_on_wire_;
  for (const Observer& observer : observers_) observer(frame, sender);
  for (const std::unique_ptr<SimCanEndpoint>& endpoint : endpoints_) {
    if (endpoint.get() != &sender) endpoint->deliver(frame);
  }
}

}  // namespace psocal::sim
