// An in-process CAN bus. Each attached endpoint is a hal::CanLink; a frame one endpoint sends
// reaches the bounded receive queue of every other endpoint that is on the bus, stamped with
// the bus clock. Fault knobs: an endpoint can be put bus-off (it neither sends nor hears
// until it recovers) or have its transmitter blocked (as by higher-priority traffic), so that
// sends wait in its bounded transmit queue and, when that is full, are dropped.
#pragma once

#include "psocal/hal/can_link.hpp"
#include "psocal/hal/clock.hpp"

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace psocal::sim {

struct SimCanConfig {
  std::size_t receive_capacity = 64;   ///< Frames an endpoint holds unread; more are overruns.
  std::size_t transmit_capacity = 16;  ///< Frames an endpoint holds for retry.
};

class SimCanBus;

/// An acceptance filter: a frame passes when (id & mask) == (filter id & mask).
struct SimCanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
};

class SimCanEndpoint final : public hal::CanLink {
 public:
  /// Puts the frame on the bus now (kSent), or queues it while the endpoint cannot transmit
  /// (kQueued), or drops it when the transmit queue is full or the frame is not a classic
  /// 11-bit frame of at most 8 bytes (kDropped, counted in errors().dropped).
  hal::CanSend send(const hal::CanFrame& frame) override;
  /// The oldest unread frame, if any.
  bool receive(hal::CanFrame& out) override;
  /// Sends queued frames, oldest first, while the endpoint can transmit.
  void flush() override;
  hal::BusState state() const override;
  const hal::CanErrors& errors() const override { return errors_; }

  /// The name given at attach().
  const std::string& name() const { return name_; }
  /// Goes bus-off now (errors().bus_off grows); recovers by itself `recovery_us` later, or
  /// never when 0 (then only recover() brings it back).
  void inject_bus_off(std::uint64_t recovery_us);
  /// Ends a bus-off now (errors().restarted grows); nothing when not bus-off.
  void recover();
  /// While blocked, sends wait in the transmit queue (errors().retried grows per frame).
  void set_transmit_blocked(bool blocked) { transmit_blocked_ = blocked; }
  /// Reports kWarning or kPassive (kActive clears it); bus-off has its own knob.
  void set_error_state(hal::BusState state);
  /// A controller reset, as at power-up: both queues are emptied; the counters keep growing.
  void reset();
  /// Acceptance filters, as a controller's (or SocketCAN's CAN_RAW_FILTER): with any set,
  /// only frames that pass one of them are received; none set receives everything.
  void set_filters(std::vector<SimCanFilter> filters) { filters_ = std::move(filters); }
  /// Frames waiting to be read.
  std::size_t pending_receive() const { return receive_queue_.size(); }
  /// Frames waiting to be sent.
  std::size_t pending_transmit() const { return transmit_queue_.size(); }

 private:
  friend class SimCanBus;
  SimCanEndpoint(SimCanBus& bus, std::string name, const SimCanConfig& config);
  bool can_transmit();
  bool on_bus() const { return !bus_off_; }
  void deliver(const hal::CanFrame& frame);

  SimCanBus& bus_;
  std::string name_;
  SimCanConfig config_;
  std::deque<hal::CanFrame> receive_queue_;
  std::deque<hal::CanFrame> transmit_queue_;
  hal::CanErrors errors_{};
  bool bus_off_ = false;
  std::uint64_t recover_at_us_ = 0;  // 0: no automatic recovery
  bool transmit_blocked_ = false;
  hal::BusState error_state_ = hal::BusState::kActive;
  std::vector<SimCanFilter> filters_;
};

class SimCanBus {
 public:
  /// Called for every frame that reaches the wire, in wire order, with its sender.
  using Observer = std::function<void(const hal::CanFrame& frame, const SimCanEndpoint& sender)>;

  explicit SimCanBus(const hal::Clock& clock, SimCanConfig config = {});
  SimCanBus(const SimCanBus&) = delete;
  SimCanBus& operator=(const SimCanBus&) = delete;

  /// A new endpoint on the bus; the reference stays valid as long as the bus.
  SimCanEndpoint& attach(std::string name);
  /// Adds an observer of the wire (a bus monitor such as candump).
  void observe(Observer observer) { observers_.push_back(std::move(observer)); }
  /// Frames that have reached the wire; only grows.
  std::uint64_t frames_on_wire() const { return frames_on_wire_; }
  /// The bus clock.
  const hal::Clock& clock() const { return clock_; }

 private:
  friend class SimCanEndpoint;
  void put_on_wire(hal::CanFrame frame, const SimCanEndpoint& sender);

  const hal::Clock& clock_;
  SimCanConfig config_;
  std::vector<std::unique_ptr<SimCanEndpoint>> endpoints_;
  std::vector<Observer> observers_;
  std::uint64_t frames_on_wire_ = 0;
};

}  // namespace psocal::sim
