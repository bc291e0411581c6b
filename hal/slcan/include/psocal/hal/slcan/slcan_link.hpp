// hal::CanLink over a serial line speaking the Lawicel SLCAN ASCII protocol, the device side
// (as a USB-CAN adapter answers Linux's slcan line discipline and slcand):
//
//   tiiildd..\r  a classic frame, 11-bit identifier (3 hex digits), length 0..8, data in hex;
//   O\r L\r C\r  open (L: listen-only), close; S0..S8\r, sxxyy\r bit rate; V\r v\r N\r F\r Z0\r
//                version, serial number, status flags, timestamps off;
//   answered \r (done) or \a (BEL, refused), frames sent on the bus answered z\r.
//
// Received frames reach receive() only while the channel is open; frames the unit sends go
// out while it is open too (closed: counted as dropped). Bad input never blocks and never
// resets: a line that does not parse, an unknown command, a frame while closed, an extended
// or remote frame (this link is 11-bit data frames only) and a line longer than any SLCAN line
// are answered \a, counted, and dropped; the next \r starts a fresh line.
//
// All work happens in the caller's context (receive(), send(), flush()); the port below may
// fill its receive ring from an interrupt. Bounded: receive() parses at most kMaxBytesPerCall
// bytes per call.
#pragma once

#include "psocal/hal/can_link.hpp"
#include "psocal/hal/clock.hpp"
#include "psocal/hal/slcan/serial_port.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal::hal {

/// SLCAN-level counters (beside CanErrors); they only grow.
struct SlcanCounters {
  std::uint32_t lines = 0;         ///< Lines received (each ended by \r).
  std::uint32_t frames = 0;        ///< Frames received and delivered.
  std::uint32_t commands = 0;      ///< Commands answered \r.
  std::uint32_t refused = 0;       ///< Lines answered \a (all the causes below).
  std::uint32_t bad_syntax = 0;    ///< Frames or commands that did not parse.
  std::uint32_t unknown = 0;       ///< Unknown commands.
  std::uint32_t overlong = 0;      ///< Lines longer than kMaxLine, dropped.
  std::uint32_t while_closed = 0;  ///< Frames received while the channel was closed.
  std::uint32_t unsupported = 0;   ///< Extended or remote frames.
  std::uint32_t rx_full = 0;       ///< Frames dropped: the receive queue was full.
  std::uint32_t opened = 0;        ///< Open commands (O, L).
  std::uint32_t replies_lost = 0;  ///< Replies the port had no room for.
};

class SlcanLink final : public CanLink {
 public:
  static constexpr std::size_t kMaxLine = 31;           ///< Longest SLCAN line (T..., timestamp).
  static constexpr std::size_t kRxFrames = 16;          ///< Parsed frames waiting for receive().
  static constexpr std::size_t kTxFrames = 16;          ///< Frames waiting for the port.
  static constexpr std::size_t kMaxBytesPerCall = 128;  ///< Bytes parsed per receive() call.

  /// `clock` stamps received frames; the link starts closed, as an adapter does.
  SlcanLink(SerialPort& port, const Clock& clock) : port_(port), clock_(clock) {}

  CanSend send(const CanFrame& frame) override;
  bool receive(CanFrame& out) override;
  void flush() override;
  BusState state() const override { return BusState::kActive; }
  const CanErrors& errors() const override { return errors_; }

  bool open() const { return open_; }
  const SlcanCounters& counters() const { return counters_; }

 private:
  void take_bytes();
  void take_byte(char c);
  void end_line();
  void handle_frame_line();
  void handle_command_line();
  void reply(const char* text);
  void refuse(std::uint32_t& counter);
  bool push_tx(const CanFrame& frame);
  bool write_frame(const CanFrame& frame);

  SerialPort& port_;
  const Clock& clock_;
  bool open_ = false;
  char line_[kMaxLine + 1] = {};
  std::size_t line_length_ = 0;
  bool discarding_ = false;  // the current line overflowed; drop it up to its \r
  CanFrame rx_[kRxFrames]{};
  std::size_t rx_head_ = 0;
  std::size_t rx_count_ = 0;
  CanFrame tx_[kTxFrames]{};
  std::size_t tx_head_ = 0;
  std::size_t tx_count_ = 0;
  CanErrors errors_{};
  SlcanCounters counters_{};
};

}  // namespace psocal::hal
