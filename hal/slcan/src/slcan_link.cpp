#include "psocal/hal/slcan/slcan_link.hpp"
#include "psocal/hal/hex_digit.hpp"

#include <cstring>

namespace psocal::hal {
namespace {

constexpr char kDone = '\r';
constexpr char kRefused = '\a';

// Parses `count` hex digits at `text` into `value`; false on a non-hex character.
bool parse_hex(const char* text, std::size_t count, std::uint32_t& value) {
  value = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const int digit = hal::hex_digit(text[i]);
    if (digit < 0) return false;
    value = (value << 4) | static_cast<std::uint32_t>(digit);
  }
  return true;
}

char hex_char(std::uint32_t nibble) { return "0123456789ABCDEF"[nibble & 0xFu]; }

}  // namespace

bool SlcanLink::receive(CanFrame& out) {
  take_bytes();
  if (rx_count_ == 0) return false;
  out = rx_[rx_head_];
  rx_head_ = (rx_head_ + 1) % kRxFrames;
  --rx_count_;
  return true;
}

void SlcanLink::take_bytes() {
  // In chunks that cannot overfill the frame queue (a frame line has 6 bytes at least), so
  // bytes wait in the port's ring, not lost here, while the caller is behind.
  constexpr std::size_t kChunk = 32;
  constexpr std::size_t kMostFramesPerChunk = kChunk / 6 + 1;
  std::size_t budget = kMaxBytesPerCall;
  while (budget > 0 && rx_count_ + kMostFramesPerChunk <= kRxFrames) {
    std::uint8_t bytes[kChunk];
    const std::size_t got = port_.read(bytes, budget < kChunk ? budget : kChunk);
    if (got == 0) return;
    budget -= got;
    for (std::size_t i = 0; i < got; ++i) take_byte(static_cast<char>(bytes[i]));
  }
}

void SlcanLink::take_byte(char c) {
  if (c == kDone) {
    end_line();
    return;
  }
  // An overlong line is dropped up to its end; from a \r\n host, the \n after a line is not a
  // line of its own.
  if (discarding_ || (c == '\n' && line_length_ == 0)) return;
  if (line_length_ == kMaxLine) {
    discarding_ = true;
  } else {
    line_[line_length_++] = c;
  }
}

void SlcanLink::end_line() {
  if (discarding_) {
    discarding_ = false;
    line_length_ = 0;
    ++counters_.lines;
    refuse(counters_.overlong);
    return;
  }
  if (line_length_ == 0) return;  // a bare \r: slcand sends them to flush an adapter's line
  line_[line_length_] = '\0';
  ++counters_.lines;
  const char kind = line_[0];
  if (kind == 't' || kind == 'T' || kind == 'r' || kind == 'R') {
    handle_frame_line();
  } else {
    handle_command_line();
  }
  line_length_ = 0;
}

void SlcanLink::handle_frame_line() {
  const char kind = line_[0];
  const bool extended = kind == 'T' || kind == 'R';
  const std::size_t id_digits = extended ? 8u : 3u;
  std::uint32_t id = 0;
  std::uint32_t length = 0;
  if (line_length_ < 1 + id_digits + 1 || !parse_hex(line_ + 1, id_digits, id) ||
      !parse_hex(line_ + 1 + id_digits, 1, length) || length > 8u ||
      id > (extended ? 0x1FFFFFFFu : 0x7FFu)) {
    ++errors_.malformed;
    refuse(counters_.bad_syntax);
    return;
  }
  const bool remote = kind == 'r' || kind == 'R';
  const std::size_t data_digits = remote ? 0u : 2u * length;
  const std::size_t bare = 1 + id_digits + 1 + data_digits;
  // An optional 4-digit timestamp may follow (Z1 on the sending side).
  if (line_length_ != bare && line_length_ != bare + 4) {
    ++errors_.malformed;
    refuse(counters_.bad_syntax);
    return;
  }
  CanFrame frame;
  frame.id = id;
  frame.length = static_cast<std::uint8_t>(length);
  for (std::size_t i = 0; i < data_digits / 2; ++i) {
    std::uint32_t byte = 0;
    if (!parse_hex(line_ + 1 + id_digits + 1 + 2 * i, 2, byte)) {
      ++errors_.malformed;
      refuse(counters_.bad_syntax);
      return;
    }
    frame.data[i] = static_cast<std::uint8_t>(byte);
  }
  std::uint32_t stamp = 0;
  if (line_length_ == bare + 4 && !parse_hex(line_ + bare, 4, stamp)) {
    ++errors_.malformed;
    refuse(counters_.bad_syntax);
    return;
  }
  if (!open_) {
    refuse(counters_.while_closed);
    return;
  }
  if (extended || remote) {
    ++errors_.malformed;  // this link carries 11-bit data frames only
    refuse(counters_.unsupported);
    return;
  }
  if (rx_count_ == kRxFrames) {
    ++errors_.controller;  // a receive overrun, as a controller's FIFO would report it
    refuse(counters_.rx_full);
    return;
  }
  frame.timestamp_us = clock_.now_us();
  rx_[(rx_head_ + rx_count_) % kRxFrames] = frame;
  ++rx_count_;
  ++counters_.frames;
  reply("z\r");
}

void SlcanLink::handle_command_line() {
  const char* arguments = line_ + 1;
  const std::size_t argument_length = line_length_ - 1;
  std::uint32_t value = 0;
  switch (line_[0]) {
    case 'O':
    case 'L':
      if (argument_length != 0) break;
      open_ = true;
      ++counters_.opened;
      ++counters_.commands;
      reply("\r");
      return;
    case 'C':
      if (argument_length != 0) break;
      open_ = false;
      ++counters_.commands;
      reply("\r");
      return;
    case 'S':  // S0..S8: 10 k .. 1 M bit/s; the serial line sets no bit rate here
      if (argument_length != 1 || line_[1] < '0' || line_[1] > '8') break;
      ++counters_.commands;
      reply("\r");
      return;
    case 's':  // BTR0 BTR1 of an SJA1000
    case 'M':  // acceptance code and mask: every frame is accepted
    case 'm':
      if (argument_length != (line_[0] == 's' ? 4u : 8u) ||
          !parse_hex(arguments, argument_length, value)) {
        break;
      }
      ++counters_.commands;
      reply("\r");
      return;
    case 'V':
    case 'v':
    case 'N':
    case 'F':
      if (argument_length != 0) break;
      ++counters_.commands;
      reply(line_[0] == 'V'   ? "V1013\r"
            : line_[0] == 'v' ? "v1013\r"
            : line_[0] == 'N' ? "NPSC1\r"
                              : "F00\r");
      return;
    case 'Z':  // timestamps: off only
      if (argument_length != 1 || (line_[1] != '0' && line_[1] != '1')) break;
      if (line_[1] == '1') {
        refuse(counters_.unknown);
        return;
      }
      ++counters_.commands;
      reply("\r");
      return;
    default: refuse(counters_.unknown); return;
  }
  refuse(counters_.bad_syntax);
}

void SlcanLink::reply(const char* text) {
  const std::size_t length = std::strlen(text);
  if (port_.writable() < length) {
    ++counters_.replies_lost;
    return;
  }
  port_.write(reinterpret_cast<const std::uint8_t*>(text), length);
}

void SlcanLink::refuse(std::uint32_t& counter) {
  ++counter;
  ++counters_.refused;
  const char bell[2] = {kRefused, '\0'};
  reply(bell);
}

bool SlcanLink::write_frame(const CanFrame& frame) {
  char text[1 + 3 + 1 + 16 + 1];
  std::size_t n = 0;
  text[n++] = 't';
  text[n++] = hex_char(frame.id >> 8);
  text[n++] = hex_char(frame.id >> 4);
  text[n++] = hex_char(frame.id);
  const std::uint8_t length = frame.length > 8 ? 8 : frame.length;
  text[n++] = hex_char(length);
  for (std::uint8_t i = 0; i < length; ++i) {
    text[n++] = hex_char(static_cast<std::uint32_t>(frame.data[i]) >> 4);
    text[n++] = hex_char(frame.data[i]);
  }
  text[n++] = kDone;
  if (port_.writable() < n) return false;
  return port_.write(reinterpret_cast<const std::uint8_t*>(text), n) == n;
}

bool SlcanLink::push_tx(const CanFrame& frame) {
  if (tx_count_ == kTxFrames) return false;
  tx_[(tx_head_ + tx_count_) % kTxFrames] = frame;
  ++tx_count_;
  return true;
}

CanSend SlcanLink::send(const CanFrame& frame) {
  if (!open_ || frame.id > 0x7FFu || frame.length > 8) {
    ++errors_.dropped;
    return CanSend::kDropped;
  }
  if (tx_count_ == 0 && write_frame(frame)) return CanSend::kSent;
  if (!push_tx(frame)) {
    ++errors_.dropped;
    return CanSend::kDropped;
  }
  ++errors_.retried;
  return CanSend::kQueued;
}

void SlcanLink::flush() {
  while (tx_count_ > 0) {
    if (!open_) {  // closed: what waits is lost, as an adapter's queue is on close
      errors_.dropped += static_cast<std::uint32_t>(tx_count_);
      tx_count_ = 0;
      return;
    }
    if (!write_frame(tx_[tx_head_])) return;
    tx_head_ = (tx_head_ + 1) % kTxFrames;
    --tx_count_;
  }
}

}  // namespace psocal::hal
