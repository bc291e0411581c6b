// A classic CAN link (11-bit identifiers, up to 8 data bytes).
#pragma once

#include "psocal/hal/interface.hpp"

#include <cstdint>

namespace psocal::hal {

struct CanFrame {
  std::uint32_t id = 0;            ///< 11-bit identifier.
  std::uint8_t length = 0;         ///< Data bytes, 0..8.
  std::uint8_t data[8] = {};       ///< Payload; bytes past `length` are zero.
  std::uint64_t timestamp_us = 0;  ///< Receive time (clock of the link), 0 when unknown.
};

/// The controller's state as error confinement defines it.
enum class BusState : std::uint8_t { kActive, kWarning, kPassive, kBusOff };

/// "error-active", "error-warning", "error-passive", "bus-off": the kernel's CAN state names.
constexpr const char* to_string(BusState state) {
  switch (state) {
    case BusState::kActive: return "error-active";
    case BusState::kWarning: return "error-warning";
    case BusState::kPassive: return "error-passive";
    case BusState::kBusOff: return "bus-off";
  }
  return "unknown";
}

/// What send() did with a frame.
enum class CanSend : std::uint8_t {
  kSent,     ///< Handed to the controller.
  kQueued,   ///< The controller was busy; kept in the link's bounded queue for retry.
  kDropped,  ///< The queue was full too; counted in errors().dropped.
};

/// "sent", "queued", "dropped".
constexpr const char* to_string(CanSend outcome) {
  switch (outcome) {
    case CanSend::kSent: return "sent";
    case CanSend::kQueued: return "queued";
    case CanSend::kDropped: return "dropped";
  }
  return "unknown";
}

/// Counters that only grow.
struct CanErrors {
  std::uint32_t bus_off = 0;     ///< Bus-off events.
  std::uint32_t controller = 0;  ///< Controller problems (overruns, error-passive, ...).
  std::uint32_t restarted = 0;   ///< Recoveries from bus-off.
  std::uint32_t retried = 0;     ///< Sends that had to wait in the queue.
  std::uint32_t dropped = 0;     ///< Frames lost because the queue was full.
  std::uint32_t malformed = 0;   ///< Received frames the link could not represent.
};

class CanLink : public Interface {
 public:
  /// Sends (or queues) a frame; never blocks.
  virtual CanSend send(const CanFrame& frame) = 0;
  /// Non-blocking: true with the next received frame.
  virtual bool receive(CanFrame& out) = 0;
  /// Retries queued frames; call once per poll loop.
  virtual void flush() = 0;
  virtual BusState state() const = 0;
  virtual const CanErrors& errors() const = 0;

 protected:
  ~CanLink() = default;
};

}  // namespace psocal::hal
