// CanLink backend: a non-blocking SocketCAN raw socket bound to one interface.
//
// The kernel filters what reaches the socket (CAN_RAW_FILTER), so a unit only wakes for its
// own frames. Error frames (bus-off, controller problems, restarts) update state() and
// errors() and are never handed to the caller. A write the kernel refuses for lack of buffer
// space (EAGAIN, ENOBUFS) is kept in a bounded queue and retried by flush().
#pragma once

#include "psocal/hal/can_link.hpp"

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

namespace psocal::hal {

/// One acceptance filter: a standard frame is received when (id & mask) == (filter.id & mask).
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0x7FF;
};

struct SocketCanConfig {
  std::string interface = "can0";
  std::vector<CanFilter> filters;   ///< Empty: receive every standard frame.
  std::size_t queue_capacity = 64;  ///< Frames kept for retry when the kernel is busy.
  bool receive_own = false;         ///< Also receive frames this socket sent (for tools).
  bool fd_frames = false;           ///< Accept CAN FD frames of <= 8 bytes when the MTU allows.
  int receive_buffer_bytes = 0;     ///< Socket receive buffer; 0 keeps the kernel's default.
};

/// Counters beyond CanErrors; they only grow.
struct SocketCanCounters {
  std::uint32_t link_down = 0;       ///< Reads or writes refused because the interface was down.
  std::uint32_t error_frames = 0;    ///< Error frames seen (all classes).
  std::uint32_t lost_in_kernel = 0;  ///< Frames the kernel dropped for this socket (SO_RXQ_OVFL).
};

class SocketCanLink final : public CanLink {
 public:
  /// Opens, configures and binds the socket; nullptr with `error` set when that fails.
  static std::unique_ptr<SocketCanLink> open(const SocketCanConfig& config, std::string& error);
  ~SocketCanLink();

  CanSend send(const CanFrame& frame) override;
  /// Next data frame; timestamp_us is the kernel's receive time (CLOCK_REALTIME, SO_TIMESTAMP).
  bool receive(CanFrame& out) override;
  void flush() override;
  BusState state() const override { return state_; }
  const CanErrors& errors() const override { return errors_; }

  /// The socket, for poll(2): readable when a frame may be waiting.
  int fd() const { return fd_; }
  /// Frames waiting in the retry queue (poll for POLLOUT while non-zero).
  std::size_t queued() const { return queue_.size(); }
  const SocketCanCounters& counters() const { return counters_; }
  /// Whether CAN FD frames are accepted (asked for and the interface's MTU allows them).
  bool fd_enabled() const { return fd_enabled_; }

 private:
  SocketCanLink(int fd, std::size_t queue_capacity, bool fd_enabled)
      : fd_(fd), queue_capacity_(queue_capacity), fd_enabled_(fd_enabled) {}
  enum class Write : std::uint8_t { kDone, kBusy, kFailed };
  Write write_frame(const CanFrame& frame);
  void handle_error_frame(std::uint32_t can_id, const std::uint8_t* data);

  int fd_;
  std::size_t queue_capacity_;
  bool fd_enabled_;
  std::deque<CanFrame> queue_;
  BusState state_ = BusState::kActive;
  CanErrors errors_{};
  SocketCanCounters counters_{};
  std::uint32_t last_drop_count_ = 0;
};

}  // namespace psocal::hal
