// How long psocald's poll(2) may sleep, what it waits for, and whether to poll the application
// again before sleeping: small pieces, so the loop's edge cases (a send queue the kernel will
// not take, timeouts beyond int, the watchdog, a burst of frames) are tested without a bus.
#pragma once

#include "psocal/hal/can_link.hpp"

#include <climits>
#include <cstddef>
#include <cstdint>

#include <poll.h>

namespace psocal::linux_board {

/// Back-off while the kernel refuses queued frames (ENOBUFS): POLLOUT would report the socket
/// writable at once and the loop would spin, so it sleeps this long instead and retries.
constexpr int kSendRetryMs = 5;

/// The events to wait for on the CAN socket: input always, output only while frames are
/// queued and the last flush moved at least one of them.
inline short can_events(std::size_t queued, bool send_stalled) {
  return static_cast<short>(POLLIN | (queued > 0 && !send_stalled ? POLLOUT : 0));
}

/// The poll(2) timeout in milliseconds: 0 while solving, kSendRetryMs while sends are stalled,
/// else the configured sleep, never beyond half the watchdog interval (so the pings keep
/// coming) nor beyond INT_MAX (a larger value would turn into a negative, endless, timeout).
inline int poll_timeout_ms(std::uint32_t configured_ms, bool solving, bool send_stalled,
                           std::uint64_t watchdog_us) {
  if (solving) return 0;
  std::uint64_t ms = configured_ms;
  if (send_stalled && ms > static_cast<std::uint64_t>(kSendRetryMs)) ms = kSendRetryMs;
  if (watchdog_us > 0 && ms > watchdog_us / 2000u) ms = watchdog_us / 2000u;
  if (ms > static_cast<std::uint64_t>(INT_MAX)) ms = static_cast<std::uint64_t>(INT_MAX);
  return static_cast<int>(ms);
}

/// The CAN link as psocald hands it to the application, so that the loop knows whether a
/// poll() left frames waiting: the application reads a bounded number of frames a poll, and
/// one that read frames without finding the link empty may have left more. Everything else
/// goes straight through.
class DrainWatch final : public hal::CanLink {
 public:
  explicit DrainWatch(hal::CanLink& link) : link_(link) {}

  hal::CanSend send(const hal::CanFrame& frame) override { return link_.send(frame); }
  bool receive(hal::CanFrame& out) override {
    const bool got = link_.receive(out);
    if (got) {
      ++received_;
    } else {
      came_up_empty_ = true;
    }
    return got;
  }
  void flush() override { link_.flush(); }
  hal::BusState state() const override { return link_.state(); }
  const hal::CanErrors& errors() const override { return link_.errors(); }

  /// Starts watching one poll().
  void start_poll() {
    received_ = 0;
    came_up_empty_ = false;
  }
  /// Whether frames may still be waiting: the poll read some and never found the link empty.
  bool more_waiting() const { return received_ > 0 && !came_up_empty_; }

 private:
  hal::CanLink& link_;
  std::uint32_t received_ = 0;
  bool came_up_empty_ = false;
};

}  // namespace psocal::linux_board
