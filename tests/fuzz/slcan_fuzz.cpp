// The MCU link's SLCAN parser (hal::SlcanLink) on a serial port double with bounded rings:
// any sequence of raw bytes (garbage, partial lines, commands), well-formed frame lines the
// target builds itself (any identifier, length, data, hex case, optional timestamp, \r or
// \r\n), receive() calls, sends, flushes and changes of the room the port's transmit side has.
// After every call:
// - the counters (SlcanCounters, CanErrors) never decrease;
// - one receive() reads at most kMaxBytesPerCall bytes from the port (no hang, bounded work);
// - every line ended by \r has exactly one outcome: a frame delivered, a command answered,
//   or a refusal (frames + commands + refused == lines), and exactly one reply on the wire
//   unless counted lost (replies_lost);
// - a well-formed frame line received while open decodes to the frame it encodes, stamped
//   with the clock; garbage before it, once ended by \r, does not lose it;
// - what the unit sends comes out in order as the line that encodes it; a send the link
//   cannot take is dropped and counted (the transmit ring full, or the channel closed), and
//   frames still queued at a flush while closed are dropped and counted.
#include "fuzz_support.hpp"

#include "psocal/hal/doubles/clock_stub.hpp"
#include "psocal/hal/slcan/slcan_link.hpp"

#include <cstring>

namespace {

using psocal::hal::CanErrors;
using psocal::hal::CanFrame;
using psocal::hal::CanSend;
using psocal::hal::SerialErrors;
using psocal::hal::SerialPort;
using psocal::hal::SlcanCounters;
using psocal::hal::SlcanLink;

constexpr std::size_t kPortRing = 512;  // receive ring of the port double, bytes
constexpr std::size_t kWire = 4096;     // transmit side seen since the last check, bytes

// A UART driver's view: a bounded receive ring (full: the byte is lost, counted in overruns)
// and a transmit side with a room the fuzz input sets.
class SerialPortDouble final : public SerialPort {
 public:
  std::size_t read(std::uint8_t* data, std::size_t capacity) override {
    std::size_t n = 0;
    while (n < capacity && count_ > 0) {
      data[n++] = ring_[head_];
      head_ = (head_ + 1) % kPortRing;
      --count_;
    }
    bytes_read += n;
    return n;
  }
  std::size_t writable() const override {
    return room < kWire - wire_length ? room : kWire - wire_length;
  }
  std::size_t write(const std::uint8_t* data, std::size_t length) override {
    const std::size_t n = length < writable() ? length : writable();
    std::memcpy(wire + wire_length, data, n);
    wire_length += n;
    room -= n;
    return n;
  }
  const SerialErrors& errors() const override { return errors_; }

  /// Bytes arriving on the line; false when the ring was full and some were lost.
  bool feed(const char* text, std::size_t length) {
    bool all = true;
    for (std::size_t i = 0; i < length; ++i) {
      if (count_ == kPortRing) {
        ++errors_.overruns;
        all = false;
        continue;
      }
      ring_[(head_ + count_) % kPortRing] = static_cast<std::uint8_t>(text[i]);
      ++count_;
    }
    return all;
  }
  std::size_t pending() const { return count_; }

  std::size_t room = 4096;        ///< Bytes the transmit side takes before it is full.
  std::size_t bytes_read = 0;     ///< Bytes read by the link so far.
  std::uint8_t wire[kWire] = {};  ///< What the link wrote since the harness last looked.
  std::size_t wire_length = 0;

 private:
  std::uint8_t ring_[kPortRing] = {};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  SerialErrors errors_{};
};

bool grew(const SlcanCounters& a, const SlcanCounters& b) {  // b is later
  return b.lines >= a.lines && b.frames >= a.frames && b.commands >= a.commands &&
         b.refused >= a.refused && b.bad_syntax >= a.bad_syntax && b.unknown >= a.unknown &&
         b.overlong >= a.overlong && b.while_closed >= a.while_closed &&
         b.unsupported >= a.unsupported && b.rx_full >= a.rx_full && b.opened >= a.opened &&
         b.replies_lost >= a.replies_lost;
}
bool grew(const CanErrors& a, const CanErrors& b) {
  return b.bus_off >= a.bus_off && b.controller >= a.controller && b.restarted >= a.restarted &&
         b.retried >= a.retried && b.dropped >= a.dropped && b.malformed >= a.malformed;
}

bool same_frame(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.length == b.length && std::memcmp(a.data, b.data, sizeof a.data) == 0;
}

// The SLCAN line of a frame as the link writes it (upper-case hex, no timestamp).
std::size_t frame_line(const CanFrame& f, char* out) {
  static const char kHex[] = "0123456789ABCDEF";
  std::size_t n = 0;
  out[n++] = 't';
  out[n++] = kHex[(f.id >> 8) & 0xF];
  out[n++] = kHex[(f.id >> 4) & 0xF];
  out[n++] = kHex[f.id & 0xF];
  out[n++] = kHex[f.length];
  for (std::size_t i = 0; i < f.length; ++i) {
    out[n++] = kHex[f.data[i] >> 4];
    out[n++] = kHex[f.data[i] & 0xF];
  }
  out[n++] = '\r';
  return n;
}

class Harness {
 public:
  explicit Harness(psocal::fuzz::ByteReader& in) : in_(in) {}

  void run() {
    for (int step = 0; step < 200 && !in_.empty(); ++step) action(in_.u8());
    drain();
    check_wire();
  }

 private:
  void action(std::uint8_t code) {
    switch (code % 8) {
      case 0: {  // raw bytes: anything, often near SLCAN's alphabet
        const std::size_t n = in_.u8() % 48u;
        char text[48];
        for (std::size_t i = 0; i < n; ++i) {
          static const char kAlphabet[] = "tTrRlOCSsMmVvNFZz0123456789abcdefABCDEF\r\n\a";
          const std::uint8_t b = in_.u8();
          text[i] =
              (b & 0x80u) ? static_cast<char>(b & 0x7Fu) : kAlphabet[b % (sizeof kAlphabet - 1)];
        }
        port_.feed(text, n);
        break;
      }
      case 1: {  // a command line the host would send
        static const char* const kCommands[] = {"O",         "L",   "C", "S6", "S9", "s0314",
                                                "M00000000", "m12", "V", "v",  "N",  "F",
                                                "Z0",        "Z1",  "X", ""};
        const char* c = kCommands[in_.u8() % 16u];
        port_.feed(c, std::strlen(c));
        port_.feed("\r", 1);
        break;
      }
      case 2: checked_frame_line(); break;
      case 3: {  // receive() a few times
        const int n = 1 + in_.u8() % 20;
        for (int i = 0; i < n; ++i) receive_once();
        break;
      }
      case 4: send(); break;
      case 5:
        port_.room = in_.u8() % 2u ? 4096u : static_cast<std::size_t>(in_.u8() % 64u);
        flush();
        break;
      case 6: flush(); break;
      case 7: clock_.advance_ms(in_.u8()); break;
    }
    check_wire();
  }

  // A well-formed frame line; after it is read, the link holds the frame it encodes (while
  // open). The leading \r ends whatever partial line came before.
  void checked_frame_line() {
    drain();  // the line's outcome must be its own, not the queue's
    CanFrame f;
    f.id = in_.u16() & 0x7FFu;
    f.length = static_cast<std::uint8_t>(in_.u8() % 9u);
    in_.bytes(f.data, f.length);
    const std::uint8_t style = in_.u8();
    char text[40];
    std::size_t n = 0;
    text[n++] = '\r';
    const std::size_t line = n;
    n += frame_line(f, text + n) - 1;  // without its \r
    if (style & 1) {                   // lower-case hex digits
      for (std::size_t i = line + 1; i < n; ++i) {
        if (text[i] >= 'A' && text[i] <= 'F') text[i] = static_cast<char>(text[i] - 'A' + 'a');
      }
    }
    if (style & 2) {  // a timestamp, as an adapter with Z1 sends it
      const std::uint16_t stamp = in_.u16();
      static const char kHex[] = "0123456789ABCDEF";
      for (int s = 12; s >= 0; s -= 4) text[n++] = kHex[(stamp >> s) & 0xF];
    }
    text[n++] = '\r';
    if (style & 4) text[n++] = '\n';
    if (!port_.feed(text, n)) return;  // the port's ring lost some of it (counted there)
    const SlcanCounters before = link_.counters();
    const bool open = link_.open();
    CanFrame got;
    bool received = false;
    // Until the port is empty and the queue too: a garbage frame line ended by our leading
    // \r is delivered first, ours after it.
    for (int i = 0; i < 64; ++i) {
      if (receive_once(&got)) {
        received = true;
      } else if (port_.pending() == 0) {
        break;
      }
    }
    PSOCAL_FUZZ_CHECK(port_.pending() == 0, "a well-formed line was not read");
    const SlcanCounters& after = link_.counters();
    if (!open || !link_.open()) return;  // a command ended by our \r may have closed it
    PSOCAL_FUZZ_CHECK(received && after.frames > before.frames,
                      "a well-formed frame line received while open was not delivered");
    PSOCAL_FUZZ_CHECK(same_frame(got, f), "a frame line decoded to another frame");
    PSOCAL_FUZZ_CHECK(got.timestamp_us == clock_.now_us(), "a received frame is not stamped");
  }

  // One receive(); the last frame delivered goes to `last`.
  bool receive_once(CanFrame* last = nullptr) {
    const std::size_t read_before = port_.bytes_read;
    CanFrame f;
    const bool got = link_.receive(f);
    PSOCAL_FUZZ_CHECK(port_.bytes_read - read_before <= SlcanLink::kMaxBytesPerCall,
                      "one receive() read more bytes than its bound");
    if (got) {
      PSOCAL_FUZZ_CHECK(f.id <= 0x7FFu && f.length <= 8u, "delivered a frame CAN cannot carry");
      for (std::size_t i = f.length; i < 8; ++i) {
        PSOCAL_FUZZ_CHECK(f.data[i] == 0, "payload bytes past the length are not zero");
      }
      if (last != nullptr) *last = f;
    }
    check_counters();
    return got;
  }

  void send() {
    CanFrame f;
    const std::uint8_t kind = in_.u8();
    f.id = (kind & 1) ? in_.u16() & 0x7FFu : in_.u16();  // sometimes beyond 11 bits
    f.length = static_cast<std::uint8_t>((kind & 2) ? in_.u8() % 9u : in_.u8() % 16u);
    in_.bytes(f.data, f.length > 8 ? 8 : f.length);
    const CanErrors before = link_.errors();
    const CanSend r = link_.send(f);
    const CanErrors& after = link_.errors();
    const bool representable = f.id <= 0x7FFu && f.length <= 8u;
    if (!link_.open() || !representable) {
      PSOCAL_FUZZ_CHECK(r == CanSend::kDropped,
                        "sent a frame while closed, or one CAN cannot carry");
    }
    if (r == CanSend::kDropped) {
      PSOCAL_FUZZ_CHECK(after.dropped == before.dropped + 1, "a dropped frame is not counted");
    } else {
      PSOCAL_FUZZ_CHECK(after.dropped == before.dropped, "a frame taken is counted dropped");
      if (expected_count_ < kExpected) expected_[expected_count_++] = f;
      else overflow_ = true;  // more than the harness tracks: stop comparing order
    }
    if (r == CanSend::kQueued) {
      PSOCAL_FUZZ_CHECK(after.retried == before.retried + 1, "a queued frame is not counted");
    }
    check_counters();
  }

  void flush() {
    const CanErrors before = link_.errors();
    const bool open = link_.open();
    link_.flush();
    check_counters();
    check_wire();
    if (!open) {  // what waited is gone, each counted
      PSOCAL_FUZZ_CHECK(link_.errors().dropped - before.dropped == expected_count_ || overflow_,
                        "frames lost at a flush while closed are not counted");
      expected_count_ = 0;
      overflow_ = false;
    } else if (port_.room >= 1024 && !overflow_) {
      PSOCAL_FUZZ_CHECK(expected_count_ == 0, "a flush with room left frames queued");
    }
  }

  // Reads what the link wrote: replies (one per line, unless counted lost) and frame lines
  // (the frames taken by send(), in order).
  void check_wire() {
    std::size_t replies = 0;
    std::size_t start = 0;
    for (std::size_t i = 0; i < port_.wire_length; ++i) {
      const char c = static_cast<char>(port_.wire[i]);
      if (c == '\a') {
        ++replies;
        start = i + 1;
      } else if (c == '\r') {
        if (port_.wire[start] == 't') {
          PSOCAL_FUZZ_CHECK(overflow_ || expected_count_ > 0, "a frame on the wire nobody sent");
          if (!overflow_) {
            char want[32];
            const std::size_t n = frame_line(expected_[0], want);
            PSOCAL_FUZZ_CHECK(n == i + 1 - start && std::memcmp(want, port_.wire + start, n) == 0,
                              "the wire carries another frame than the next one sent");
            std::memmove(expected_, expected_ + 1, (expected_count_ - 1) * sizeof(CanFrame));
            --expected_count_;
          }
        } else {
          ++replies;
        }
        start = i + 1;
      }
    }
    PSOCAL_FUZZ_CHECK(start == port_.wire_length, "the link wrote part of a line");
    const SlcanCounters& c = link_.counters();
    PSOCAL_FUZZ_CHECK(replies == (c.lines - seen_.lines) - (c.replies_lost - seen_.replies_lost),
                      "a line without exactly one reply");
    seen_ = c;
    port_.wire_length = 0;
  }

  void check_counters() {
    const SlcanCounters& c = link_.counters();
    PSOCAL_FUZZ_CHECK(grew(counters_, c), "an SLCAN counter decreased");
    PSOCAL_FUZZ_CHECK(grew(errors_, link_.errors()), "a link error counter decreased");
    PSOCAL_FUZZ_CHECK(c.frames + c.commands + c.refused == c.lines,
                      "a line with no outcome, or with two");
    PSOCAL_FUZZ_CHECK(c.refused == c.bad_syntax + c.unknown + c.overlong + c.while_closed +
                                       c.unsupported + c.rx_full,
                      "a refusal without its cause counted");
    counters_ = c;
    errors_ = link_.errors();
  }

  // Reads everything the port holds; bounded (each call reads a chunk or frees a frame).
  void drain() {
    for (int i = 0; i < 256 && (port_.pending() > 0); ++i) receive_once();
    for (int i = 0; i < 32; ++i) {
      if (!receive_once()) break;
    }
    PSOCAL_FUZZ_CHECK(port_.pending() == 0, "bytes left unread: the link hangs");
  }

  static constexpr std::size_t kExpected = 64;
  psocal::fuzz::ByteReader& in_;
  SerialPortDouble port_;
  psocal::hal::ClockStub clock_;
  SlcanLink link_{port_, clock_};
  SlcanCounters counters_{};
  SlcanCounters seen_{};
  CanErrors errors_{};
  CanFrame expected_[kExpected]{};
  std::size_t expected_count_ = 0;
  bool overflow_ = false;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  psocal::fuzz::ByteReader in(data, size);
  Harness harness(in);
  harness.run();
  return 0;
}
