// SlcanLink against a serial port double: the Lawicel framing both ways, the answers to
// commands, and bad input refused, counted and dropped without losing the next good line.
#include "psocal/hal/slcan/slcan_link.hpp"
#include "psocal/hal/doubles/clock_stub.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <string>

namespace {

using psocal::hal::CanFrame;
using psocal::hal::CanSend;
using psocal::hal::ClockStub;
using psocal::hal::SerialErrors;
using psocal::hal::SerialPort;
using psocal::hal::SlcanLink;

class SerialPortDouble final : public SerialPort {
 public:
  std::size_t read(std::uint8_t* data, std::size_t capacity) override {
    std::size_t n = 0;
    while (n < capacity && !incoming.empty()) {
      data[n++] = static_cast<std::uint8_t>(incoming.front());
      incoming.pop_front();
    }
    return n;
  }
  std::size_t writable() const override { return room; }
  std::size_t write(const std::uint8_t* data, std::size_t length) override {
    const std::size_t n = std::min(length, room);
    outgoing.append(reinterpret_cast<const char*>(data), n);
    room -= n;
    return n;
  }
  const SerialErrors& errors() const override { return serial_errors; }

  void feed(const std::string& text) { incoming.insert(incoming.end(), text.begin(), text.end()); }
  std::string take() {
    std::string out;
    out.swap(outgoing);
    return out;
  }

  std::deque<char> incoming;
  std::string outgoing;
  std::size_t room = 4096;
  SerialErrors serial_errors;
};

class SlcanLinkTest : public ::testing::Test {
 protected:
  void open() {
    port.feed("C\rS6\rO\r");
    CanFrame frame;
    EXPECT_FALSE(link.receive(frame));
    EXPECT_EQ(port.take(), "\r\r\r");
    EXPECT_TRUE(link.open());
  }
  SerialPortDouble port;
  ClockStub clock;
  SlcanLink link{port, clock};
};

TEST_F(SlcanLinkTest, ReceivesAStandardFrameAndAnswersZ) {
  open();
  port.feed("t1038DAFFCB01A0660100\r");
  CanFrame frame;
  ASSERT_TRUE(link.receive(frame));
  EXPECT_EQ(frame.id, 0x103u);
  EXPECT_EQ(frame.length, 8);
  const std::uint8_t expected[8] = {0xDA, 0xFF, 0xCB, 0x01, 0xA0, 0x66, 0x01, 0x00};
  EXPECT_TRUE(std::equal(expected, expected + 8, frame.data));
  EXPECT_EQ(frame.timestamp_us, clock.now);
  EXPECT_EQ(port.take(), "z\r");
  EXPECT_EQ(link.counters().frames, 1u);
}

TEST_F(SlcanLinkTest, SendsFramesInLawicelFormat) {
  open();
  CanFrame frame;
  frame.id = 0x213;
  frame.length = 3;
  frame.data[0] = 0x01;
  frame.data[1] = 0xAB;
  frame.data[2] = 0x00;
  EXPECT_EQ(link.send(frame), CanSend::kSent);
  EXPECT_EQ(port.take(),
            "t2133"
            "01AB00"
            "\r");
  frame.length = 0;
  EXPECT_EQ(link.send(frame), CanSend::kSent);
  EXPECT_EQ(port.take(), "t2130\r");
}

TEST_F(SlcanLinkTest, ClosedChannelRefusesAndDrops) {
  port.feed("t1230\r");
  CanFrame frame;
  EXPECT_FALSE(link.receive(frame));
  EXPECT_EQ(port.take(), "\a");
  EXPECT_EQ(link.counters().while_closed, 1u);
  frame.id = 0x213;
  EXPECT_EQ(link.send(frame), CanSend::kDropped);
  EXPECT_EQ(link.errors().dropped, 1u);
}

TEST_F(SlcanLinkTest, GarbageIsRefusedCountedAndTheNextLineStillParses) {
  open();
  port.feed(
      "t12\r"
      "Q\r" +
      std::string(50, 'x') +
      "\r"
      "T12345678100\r"
      "r1230\r"
      "t1238GG\r"
      "Z1\r"
      "t1031AA\r");
  CanFrame frame;
  ASSERT_TRUE(link.receive(frame));
  EXPECT_EQ(frame.id, 0x103u);
  EXPECT_EQ(frame.length, 1);
  EXPECT_EQ(frame.data[0], 0xAA);
  EXPECT_EQ(port.take(), "\a\a\a\a\a\a\az\r");
  const auto& c = link.counters();
  EXPECT_EQ(c.bad_syntax, 2u);  // t12, t1238GG
  EXPECT_EQ(c.unknown, 2u);     // Q, Z1
  EXPECT_EQ(c.overlong, 1u);
  EXPECT_EQ(c.unsupported, 2u);  // extended, remote
  EXPECT_EQ(c.refused, 7u);
  EXPECT_EQ(link.errors().malformed, 4u);
}

TEST_F(SlcanLinkTest, AnswersVersionSerialAndStatusFlags) {
  port.feed("V\rv\rN\rF\rZ0\rs0014\rM00000000\r");
  CanFrame frame;
  EXPECT_FALSE(link.receive(frame));
  EXPECT_EQ(port.take(), "V1013\rv1013\rNPSC1\rF00\r\r\r\r");
}

TEST_F(SlcanLinkTest, FullPortQueuesThenFlushesInOrder) {
  open();
  port.room = 0;
  CanFrame frame;
  frame.id = 0x313;
  frame.length = 1;
  for (std::size_t i = 0; i < SlcanLink::kTxFrames; ++i) {
    frame.data[0] = static_cast<std::uint8_t>(i);
    EXPECT_EQ(link.send(frame), CanSend::kQueued);
  }
  EXPECT_EQ(link.send(frame), CanSend::kDropped);
  EXPECT_EQ(link.errors().dropped, 1u);
  EXPECT_EQ(link.errors().retried, SlcanLink::kTxFrames);
  port.room = 4096;
  link.flush();
  const std::string out = port.take();
  EXPECT_EQ(out.substr(0, 16), "t313100\rt313101\r");
  EXPECT_EQ(out.size(), 8u * SlcanLink::kTxFrames);
}

TEST_F(SlcanLinkTest, ManyFramesWaitingAreNeitherLostNorOverfillTheQueue) {
  open();
  for (int i = 0; i < 100; ++i) port.feed("t1031AA\r");
  int received = 0;
  CanFrame frame;
  while (link.receive(frame)) ++received;
  EXPECT_EQ(received, 100);
  EXPECT_EQ(link.counters().rx_full, 0u);
}

}  // namespace
