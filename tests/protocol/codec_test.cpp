// Tests of the CAN codec: round trips of every frame type, clamping and rounding, decode
// errors, and frames whose bytes were worked out by hand from docs/can-protocol.md.
#include "psocal/protocol/codec.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace psocal::protocol {
namespace {

using Bytes = std::array<std::uint8_t, 8>;

Bytes bytes_of(const Frame& f) {
  Bytes b{};
  for (unsigned i = 0; i < 8; ++i) b[i] = f.data[i];
  return b;
}

Frame frame_with(std::uint32_t id, const Bytes& data, std::uint8_t length = 8) {
  Frame f;
  f.id = id;
  f.length = length;
  for (unsigned i = 0; i < 8; ++i) f.data[i] = data[i];
  return f;
}

// ---------------------------------------------------------------------------------------
// Identifiers

TEST(ProtocolIds, FunctionAndNodeCompose) {
  EXPECT_EQ(frame_id(Function::kPulse, 0), 0x100u);
  EXPECT_EQ(frame_id(Function::kAck, 5), 0x215u);
  EXPECT_EQ(frame_id(Function::kForce, kMaxNodeId), 0x50Fu);
  EXPECT_EQ(result_frame_id(ResultItem::kKa11, 0), 0x400u);
  EXPECT_EQ(result_frame_id(ResultItem::kQuality, 3), 0x493u);
  EXPECT_EQ(node_of(0x31Au), 0x0Au);
  EXPECT_EQ(function_of(0x31Au), 0x31u);
}

TEST(ProtocolIds, EveryEncodeUsesItsFunctionNodeAndFullLength) {
  const std::uint8_t node = 9;
  const Frame frames[] = {
      encode(PulseFrame{}, node),  encode(CommandFrame{}, node),     encode(AckFrame{}, node),
      encode(StatusFrame{}, node), encode(HeartbeatFrame{}, node),   encode(ResultFrame{}, node),
      encode(ForceFrame{}, node),  encode(TemperatureFrame{}, node),
  };
  const std::uint32_t ids[] = {0x109, 0x209, 0x219, 0x309, 0x319, 0x409, 0x509, 0x609};
  for (unsigned i = 0; i < 8; ++i) {
    EXPECT_EQ(frames[i].id, ids[i]);
    EXPECT_EQ(frames[i].length, 8);
  }
}

// ---------------------------------------------------------------------------------------
// Pulse

TEST(ProtocolPulse, RoundTripsTheFull18BitRange) {
  const std::int32_t cases[][3] = {
      {0, 0, 0}, {131071, -131072, -1}, {-131072, 131071, 1}, {12345, -54321, 100000}};
  for (const auto& counts : cases) {
    PulseFrame m;
    for (unsigned a = 0; a < 3; ++a) m.counts[a] = counts[a];
    m.sequence = 777;
    PulseFrame back;
    ASSERT_EQ(decode(encode(m, 2), back), DecodeError::kOk);
    for (unsigned a = 0; a < 3; ++a) EXPECT_EQ(back.counts[a], counts[a]);
    EXPECT_EQ(back.sequence, 777);
  }
}

TEST(ProtocolPulse, CountsClampToEighteenBits) {
  PulseFrame m;
  m.counts[0] = 200000;
  m.counts[1] = -200000;
  m.counts[2] = std::numeric_limits<std::int32_t>::min();
  PulseFrame back;
  ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
  EXPECT_EQ(back.counts[0], 131071);
  EXPECT_EQ(back.counts[1], -131072);
  EXPECT_EQ(back.counts[2], -131072);
}

TEST(ProtocolPulse, SequenceWrapsAtTenBits) {
  const std::uint16_t sent[] = {1023, 1024, 1025, 65535};
  const std::uint16_t received[] = {1023, 0, 1, 1023};
  for (unsigned i = 0; i < 4; ++i) {
    PulseFrame m;
    m.sequence = sent[i];
    PulseFrame back;
    ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
    EXPECT_EQ(back.sequence, received[i]);
  }
}

TEST(ProtocolPulse, HandComputedBytes) {
  // x = -1 fills bits 0-17; y = 1 sets bit 18; z = -131072 sets only bit 53; seq = 1023
  // fills bits 54-63.
  PulseFrame m;
  m.counts[0] = -1;
  m.counts[1] = 1;
  m.counts[2] = -131072;
  m.sequence = 1023;
  const Frame f = encode(m, 3);
  EXPECT_EQ(f.id, 0x103u);
  EXPECT_EQ(bytes_of(f), (Bytes{0xFF, 0xFF, 0x07, 0x00, 0x00, 0x00, 0xE0, 0xFF}));

  // x = 0x12345: 45 23 and bits 16-17 = 01; y = -2 (0x3FFFE) clears bit 18, sets 19-35;
  // seq = 0x155: bit 54 = 1, bit 55 = 0, byte 7 = 0x155 >> 2.
  m.counts[0] = 0x12345;
  m.counts[1] = -2;
  m.counts[2] = 0;
  m.sequence = 0x155;
  EXPECT_EQ(bytes_of(encode(m, 3)), (Bytes{0x45, 0x23, 0xF9, 0xFF, 0x0F, 0x00, 0x40, 0x55}));
}

TEST(ProtocolPulse, DecodesHandMadeFrameWithNegativeCounts) {
  PulseFrame back;
  ASSERT_EQ(decode(frame_with(0x10F, {0xFF, 0xFF, 0x07, 0x00, 0x00, 0x00, 0xE0, 0xFF}), back),
            DecodeError::kOk);
  EXPECT_EQ(back.counts[0], -1);
  EXPECT_EQ(back.counts[1], 1);
  EXPECT_EQ(back.counts[2], -131072);
  EXPECT_EQ(back.sequence, 1023);
}

// ---------------------------------------------------------------------------------------
// Command and ack

TEST(ProtocolCommand, RoundTripsEveryOpcode) {
  for (std::uint8_t op = 1; op <= 8; ++op) {
    CommandFrame m;
    m.opcode = static_cast<Opcode>(op);
    m.tag = static_cast<std::uint8_t>(0xF0 + op);
    for (unsigned i = 0; i < 6; ++i) m.arg[i] = static_cast<std::uint8_t>(op * 16 + i);
    CommandFrame back;
    ASSERT_EQ(decode(encode(m, 1), back), DecodeError::kOk);
    EXPECT_EQ(back.opcode, m.opcode);
    EXPECT_EQ(back.tag, m.tag);
    for (unsigned i = 0; i < 6; ++i) EXPECT_EQ(back.arg[i], m.arg[i]);
  }
}

TEST(ProtocolCommand, HandComputedBytes) {
  CommandFrame m;
  m.opcode = Opcode::kStartCalibration;
  m.tag = 0x33;
  m.arg[0] = kStartAutoCommit;
  const Frame f = encode(m, 4);
  EXPECT_EQ(f.id, 0x204u);
  EXPECT_EQ(bytes_of(f), (Bytes{0x01, 0x33, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00}));
}

TEST(ProtocolCommand, UnknownOpcodesAreOutOfRange) {
  const std::uint8_t unknown_opcodes[] = {0, 9, 10, 255};  // 9: the retired auth_response
  for (std::uint8_t op : unknown_opcodes) {
    CommandFrame out;
    out.tag = 0x77;
    EXPECT_EQ(decode(frame_with(0x200, {op, 1, 0, 0, 0, 0, 0, 0}), out), DecodeError::kOutOfRange);
    EXPECT_EQ(out.tag, 0x77) << "out must be untouched on error";
  }
}

TEST(ProtocolAck, RoundTripsEveryCodeAndFullDetail) {
  for (std::uint8_t code = 0; code <= 9; ++code) {
    AckFrame m;
    m.opcode = Opcode::kCommit;
    m.tag = code;
    m.code = static_cast<AckCode>(code);
    m.detail = code % 2 ? 0xFFFFFFFFu : 0x80000001u;
    AckFrame back;
    ASSERT_EQ(decode(encode(m, 7), back), DecodeError::kOk);
    EXPECT_EQ(back.opcode, m.opcode);
    EXPECT_EQ(back.tag, m.tag);
    EXPECT_EQ(back.code, m.code);
    EXPECT_EQ(back.detail, m.detail);
  }
}

TEST(ProtocolAck, HandComputedBytes) {
  AckFrame m;
  m.opcode = Opcode::kAuthChallenge;
  m.tag = 0x5A;
  m.code = AckCode::kOk;
  m.detail = 0xDEADBEEF;
  const Frame f = encode(m, 1);
  EXPECT_EQ(f.id, 0x211u);
  EXPECT_EQ(bytes_of(f), (Bytes{0x08, 0x5A, 0x00, 0xEF, 0xBE, 0xAD, 0xDE, 0x00}));
}

TEST(ProtocolAck, EchoesAnUnknownOpcodeRaw) {
  AckFrame m;
  m.opcode = static_cast<Opcode>(0xC3);
  m.code = AckCode::kUnknownCommand;
  AckFrame back;
  ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
  EXPECT_EQ(static_cast<std::uint8_t>(back.opcode), 0xC3);
  EXPECT_EQ(back.code, AckCode::kUnknownCommand);
}

TEST(ProtocolAck, UnknownCodeIsOutOfRangeAndReservedByteIgnored) {
  AckFrame out;
  EXPECT_EQ(decode(frame_with(0x210, {1, 0, 12, 0, 0, 0, 0, 0}), out), DecodeError::kOutOfRange);
  ASSERT_EQ(decode(frame_with(0x210, {1, 0, 11, 0, 0, 0, 0, 0xAA}), out), DecodeError::kOk);
  EXPECT_EQ(out.code, AckCode::kStale);
}

// ---------------------------------------------------------------------------------------
// Auth challenge and response

TEST(ProtocolAuth, ChallengeAndResponseHandComputedBytesAndRoundTrip) {
  AuthChallengeFrame c;
  c.tag = 0x42;
  for (unsigned i = 0; i < kChallengeBytes; ++i)
    c.challenge[i] = static_cast<std::uint8_t>(0xA0 + i);
  const Frame cf = encode(c, 5);
  EXPECT_EQ(cf.id, 0x225u);
  EXPECT_EQ(bytes_of(cf), (Bytes{0x42, 0xA0, 0xA1, 0xA2, 0xA3, 0xA4, 0xA5, 0xA6}));
  AuthChallengeFrame c_back;
  ASSERT_EQ(decode(cf, c_back), DecodeError::kOk);
  EXPECT_EQ(c_back.tag, 0x42);
  EXPECT_EQ(c_back.challenge[6], 0xA6);

  AuthResponseFrame r;
  r.tag = 0x07;
  for (unsigned i = 0; i < kResponseBytes; ++i) r.mac[i] = static_cast<std::uint8_t>(0x10 * i);
  const Frame rf = encode(r, 15);
  EXPECT_EQ(rf.id, 0x23Fu);
  EXPECT_EQ(bytes_of(rf), (Bytes{0x07, 0x00, 0x10, 0x20, 0x30, 0x40, 0x50, 0x60}));
  AuthResponseFrame r_back;
  ASSERT_EQ(decode(rf, r_back), DecodeError::kOk);
  EXPECT_EQ(r_back.mac[6], 0x60);

  EXPECT_EQ(decode(rf, c_back), DecodeError::kWrongFunction);
  EXPECT_EQ(decode(frame_with(0x230, {1, 2, 3, 0, 0, 0, 0, 0}, 3), r_back),
            DecodeError::kBadLength);
}

// ---------------------------------------------------------------------------------------
// Status and heartbeat

TEST(ProtocolStatus, RoundTripsEveryStateAndExtremes) {
  for (std::uint8_t state = 0; state <= 6; ++state) {
    StatusFrame m;
    m.state = static_cast<UnitState>(state);
    m.poses_seen = 255;
    m.poses_accepted = 0;
    m.next_pose = 0xFF;
    m.progress = 100;
    m.last_error = 200;
    m.flags = 0x1F;
    m.counter = static_cast<std::uint8_t>(250 + state);  // Wraps through 0.
    StatusFrame back;
    ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
    EXPECT_EQ(back.state, m.state);
    EXPECT_EQ(back.poses_seen, 255);
    EXPECT_EQ(back.poses_accepted, 0);
    EXPECT_EQ(back.next_pose, 0xFF);
    EXPECT_EQ(back.progress, 100);
    EXPECT_EQ(back.last_error, 200);
    EXPECT_EQ(back.flags, 0x1F);
    EXPECT_EQ(back.counter, m.counter);
  }
}

TEST(ProtocolStatus, ProgressClampsToHundred) {
  StatusFrame m;
  m.progress = 150;
  EXPECT_EQ(encode(m, 0).data[4], 100);
}

TEST(ProtocolStatus, HandComputedBytes) {
  StatusFrame m;
  m.state = UnitState::kCollecting;
  m.poses_seen = 7;
  m.poses_accepted = 5;
  m.next_pose = 0xFF;
  m.progress = 42;
  m.last_error = 0;
  m.flags = kFlagCandidateReady | kFlagResultPending;
  m.counter = 0x81;
  const Frame f = encode(m, 10);
  EXPECT_EQ(f.id, 0x30Au);
  EXPECT_EQ(bytes_of(f), (Bytes{0x02, 0x07, 0x05, 0xFF, 0x2A, 0x00, 0x18, 0x81}));
}

TEST(ProtocolStatus, UnknownStateOrProgressIsOutOfRange) {
  StatusFrame out;
  EXPECT_EQ(decode(frame_with(0x300, {7, 0, 0, 0, 0, 0, 0, 0}), out), DecodeError::kOutOfRange);
  EXPECT_EQ(decode(frame_with(0x300, {1, 0, 0, 0, 101, 0, 0, 0}), out), DecodeError::kOutOfRange);
}

TEST(ProtocolHeartbeat, RoundTripsExtremes) {
  HeartbeatFrame m;
  m.state = UnitState::kFault;
  m.flags = 0xFF;
  m.uptime_s = 0xFFFFFFFFu;
  m.record_counter = 0xFFFF;
  HeartbeatFrame back;
  ASSERT_EQ(decode(encode(m, 15), back), DecodeError::kOk);
  EXPECT_EQ(back.state, UnitState::kFault);
  EXPECT_EQ(back.flags, 0xFF);
  EXPECT_EQ(back.uptime_s, 0xFFFFFFFFu);
  EXPECT_EQ(back.record_counter, 0xFFFF);
}

TEST(ProtocolHeartbeat, HandComputedBytes) {
  HeartbeatFrame m;
  m.state = UnitState::kIdle;
  m.flags = kFlagCalibrationValid | kFlagUnlocked;
  m.uptime_s = 0x01020304;
  m.record_counter = 0xABCD;
  const Frame f = encode(m, 15);
  EXPECT_EQ(f.id, 0x31Fu);
  EXPECT_EQ(bytes_of(f), (Bytes{0x01, 0x05, 0x04, 0x03, 0x02, 0x01, 0xCD, 0xAB}));
}

TEST(ProtocolHeartbeat, UnknownStateIsOutOfRange) {
  HeartbeatFrame out;
  EXPECT_EQ(decode(frame_with(0x310, {0x80, 0, 0, 0, 0, 0, 0, 0}), out), DecodeError::kOutOfRange);
}

// ---------------------------------------------------------------------------------------
// Result

// Steps of each item's value, from the documented scalings.
constexpr double kValueStep[kResultItems - 1] = {0.01, 0.001, 0.001, 0.01, 0.001,
                                                 0.01, 0.01,  0.01,  0.01, 0.01};

TEST(ProtocolResult, RoundTripsEveryItemOnItsOwnIdentifier) {
  for (std::uint8_t item = 0; item + 1 < kResultItems; ++item) {  // the certificate below
    ResultFrame m;
    m.item = static_cast<ResultItem>(item);
    m.value = item % 2 ? -567890.123 : 563921.987;
    m.sigma = 12.3456;
    m.verdict = 0x05;
    m.poses = 24;
    const Frame f = encode(m, 6);
    EXPECT_EQ(f.id, result_frame_id(m.item, 6));
    EXPECT_EQ(f.data[0], item);
    ResultFrame back;
    ASSERT_EQ(decode(f, back), DecodeError::kOk);
    EXPECT_EQ(back.item, m.item);
    EXPECT_NEAR(back.value, m.value, kValueStep[item] / 2 + 1e-9);
    if (m.item == ResultItem::kQuality) {
      EXPECT_EQ(back.sigma, 0.0);
      EXPECT_EQ(back.verdict, 0x05);
      EXPECT_EQ(back.poses, 24);
    } else {
      EXPECT_NEAR(back.sigma, 12.346, 1e-9);
      EXPECT_EQ(back.verdict, 0);
      EXPECT_EQ(back.poses, 0);
    }
  }
}

TEST(ProtocolResult, ValuesRoundToNearestStep) {
  ResultFrame m;
  m.item = ResultItem::kKa11;
  m.value = 1.006;   // 100.6 steps -> 101.
  m.sigma = 0.0004;  // 0.4 steps -> 0.
  ResultFrame back;
  ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
  EXPECT_DOUBLE_EQ(back.value, 1.01);
  EXPECT_DOUBLE_EQ(back.sigma, 0.0);
  m.value = -1.006;
  m.sigma = 0.0006;
  ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
  EXPECT_DOUBLE_EQ(back.value, -1.01);
  EXPECT_DOUBLE_EQ(back.sigma, 0.001);
}

TEST(ProtocolResult, ValuesAndSigmasClamp) {
  ResultFrame m;
  m.item = ResultItem::kKa12;
  m.value = 1e12;
  m.sigma = 1e9;
  ResultFrame back;
  ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
  EXPECT_DOUBLE_EQ(back.value, 2147483.647);
  EXPECT_DOUBLE_EQ(back.sigma, 16777.215);

  m.value = -std::numeric_limits<double>::infinity();
  m.sigma = -3.0;
  ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
  EXPECT_DOUBLE_EQ(back.value, -2147483.648);
  EXPECT_DOUBLE_EQ(back.sigma, 0.0);

  m.item = ResultItem::kDaz;
  m.value = std::nan("");
  m.sigma = std::nan("");
  ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
  EXPECT_DOUBLE_EQ(back.value, 0.0);
  EXPECT_DOUBLE_EQ(back.sigma, 16777.215) << "an unknown sigma must not read as certain";
}

TEST(ProtocolResult, HandComputedBytes) {
  // Ka11 = 563920.00 -> 56392000 = 0x035C7940; sigma 12.345 -> 12345 = 0x003039.
  ResultFrame ka11;
  ka11.item = ResultItem::kKa11;
  ka11.value = 563920.0;
  ka11.sigma = 12.345;
  Frame f = encode(ka11, 0);
  EXPECT_EQ(f.id, 0x400u);
  EXPECT_EQ(bytes_of(f), (Bytes{0x00, 0x40, 0x79, 0x5C, 0x03, 0x39, 0x30, 0x00}));

  // Ka12 = -235.750 -> -235750 = 0xFFFC671A; sigma 0.5 -> 500 = 0x0001F4.
  ResultFrame ka12;
  ka12.item = ResultItem::kKa12;
  ka12.value = -235.75;
  ka12.sigma = 0.5;
  f = encode(ka12, 0);
  EXPECT_EQ(f.id, 0x410u);
  EXPECT_EQ(bytes_of(f), (Bytes{0x01, 0x1A, 0x67, 0xFC, 0xFF, 0xF4, 0x01, 0x00}));

  // Quality: residual 123.45 micro-g -> 12345; verdict 3; 12 poses.
  ResultFrame quality;
  quality.item = ResultItem::kQuality;
  quality.value = 123.45;
  quality.verdict = 0x03;
  quality.poses = 12;
  f = encode(quality, 2);
  EXPECT_EQ(f.id, 0x492u);
  EXPECT_EQ(bytes_of(f), (Bytes{0x09, 0x39, 0x30, 0x00, 0x00, 0x03, 0x0C, 0x00}));
}

TEST(ProtocolResult, CertificateRoundTripsAndSaturates) {
  ResultFrame m;
  m.item = ResultItem::kCertificate;
  m.region_sigma = 0.4249;  // 42.49 steps -> 42
  m.relative_gap = 4.4e-6;  // 4.4 steps -> 4
  m.certificate_flags = kCertified | kRobustFit | kCertificateKnown;
  m.rejected_poses = 0x0204;
  m.value = 99.0;  // not carried by this item
  const Frame f = encode(m, 5);
  EXPECT_EQ(f.id, 0x4A5u);
  // region 42 = 0x002A, gap 4 = 0x0004, flags 0x85, rejected 0x0204.
  EXPECT_EQ(bytes_of(f), (Bytes{0x0A, 0x2A, 0x00, 0x04, 0x00, 0x85, 0x04, 0x02}));
  ResultFrame back;
  ASSERT_EQ(decode(f, back), DecodeError::kOk);
  EXPECT_EQ(back.item, ResultItem::kCertificate);
  EXPECT_DOUBLE_EQ(back.region_sigma, 0.42);
  EXPECT_DOUBLE_EQ(back.relative_gap, 4e-6);
  EXPECT_EQ(back.certificate_flags, m.certificate_flags);
  EXPECT_EQ(back.rejected_poses, 0x0204);
  EXPECT_EQ(back.value, 0.0);
  // Far from certified (or NaN) saturates rather than wrapping to a small region.
  m.region_sigma = NAN;
  m.relative_gap = 5.0;
  ASSERT_EQ(decode(encode(m, 5), back), DecodeError::kOk);
  EXPECT_DOUBLE_EQ(back.region_sigma, 655.35);
  EXPECT_DOUBLE_EQ(back.relative_gap, 0.065535);
  m.region_sigma = -1.0;
  ASSERT_EQ(decode(encode(m, 5), back), DecodeError::kOk);
  EXPECT_EQ(back.region_sigma, 0.0);
}

TEST(ProtocolResult, ItemMustAgreeWithIdentifier) {
  ResultFrame out;
  out.value = 42.0;
  EXPECT_EQ(decode(frame_with(0x430, {2, 0, 0, 0, 0, 0, 0, 0}), out), DecodeError::kOutOfRange);
  EXPECT_EQ(decode(frame_with(0x400, {10, 0, 0, 0, 0, 0, 0, 0}), out), DecodeError::kOutOfRange);
  EXPECT_EQ(out.value, 42.0) << "out must be untouched on error";
}

TEST(ProtocolResult, UndefinedItemEncodesAsARefusedFrame) {
  ResultFrame m;
  m.item = static_cast<ResultItem>(12);
  const Frame f = encode(m, 0);
  EXPECT_EQ(function_of(f.id), 0x4Au) << "must stay within the result identifiers";
  ResultFrame out;
  EXPECT_EQ(decode(f, out), DecodeError::kOutOfRange);
}

TEST(ProtocolResult, IdentifiersBeyondTheElevenItemsAreNotResults) {
  ResultFrame out;
  EXPECT_EQ(decode(frame_with(0x4B0, {11, 0, 0, 0, 0, 0, 0, 0}), out), DecodeError::kWrongFunction);
  EXPECT_EQ(decode(frame_with(0x3F0, {0, 0, 0, 0, 0, 0, 0, 0}), out), DecodeError::kWrongFunction);
}

// ---------------------------------------------------------------------------------------
// Force

TEST(ProtocolForce, RoundTripsRoundsAndClamps) {
  ForceFrame m;
  m.f[0] = 0.0007;   // 1.4 steps -> 0.0005.
  m.f[1] = -0.0008;  // -1.6 steps -> -0.001.
  m.f[2] = 1.0;
  m.sequence = 65535;
  ForceFrame back;
  ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
  EXPECT_DOUBLE_EQ(back.f[0], 0.0005);
  EXPECT_DOUBLE_EQ(back.f[1], -0.001);
  EXPECT_DOUBLE_EQ(back.f[2], 1.0);
  EXPECT_EQ(back.sequence, 65535);

  m.f[0] = 20.0;
  m.f[1] = -20.0;
  m.f[2] = std::nan("");
  ASSERT_EQ(decode(encode(m, 0), back), DecodeError::kOk);
  EXPECT_DOUBLE_EQ(back.f[0], 16.3835);
  EXPECT_DOUBLE_EQ(back.f[1], -16.384);
  EXPECT_DOUBLE_EQ(back.f[2], 0.0);
}

TEST(ProtocolForce, HandComputedBytes) {
  ForceFrame m;
  m.f[0] = 1.0;      // 2000 = 0x07D0
  m.f[1] = -0.5;     // -1000 = 0xFC18
  m.f[2] = 16.3835;  // 32767 = 0x7FFF
  m.sequence = 0x1234;
  const Frame f = encode(m, 0);
  EXPECT_EQ(f.id, 0x500u);
  EXPECT_EQ(bytes_of(f), (Bytes{0xD0, 0x07, 0x18, 0xFC, 0xFF, 0x7F, 0x34, 0x12}));
}

// ---------------------------------------------------------------------------------------
// Temperature

TEST(ProtocolTemperature, RoundTripsRoundsAndClamps) {
  TemperatureFrame m;
  m.temperature_c = 23.456;  // 2345.6 steps -> 23.46
  m.range_min_c = -20.004;   // -2000.4 steps -> -20.00
  m.range_max_c = 60.0;
  m.state = TemperatureState::kOk;
  m.flags = kTemperatureRangeKnown;
  TemperatureFrame back;
  ASSERT_EQ(decode(encode(m, 3), back), DecodeError::kOk);
  EXPECT_DOUBLE_EQ(back.temperature_c, 23.46);
  EXPECT_DOUBLE_EQ(back.range_min_c, -20.0);
  EXPECT_DOUBLE_EQ(back.range_max_c, 60.0);
  EXPECT_EQ(back.state, TemperatureState::kOk);
  EXPECT_EQ(back.flags, kTemperatureRangeKnown);

  m.temperature_c = 400.0;
  m.range_min_c = -400.0;
  m.range_max_c = std::nan("");
  m.state = TemperatureState::kOutOfRange;
  m.flags = 0xFF;  // reserved bits are not sent
  ASSERT_EQ(decode(encode(m, 3), back), DecodeError::kOk);
  EXPECT_DOUBLE_EQ(back.temperature_c, 327.67);
  EXPECT_DOUBLE_EQ(back.range_min_c, -327.68);
  EXPECT_DOUBLE_EQ(back.range_max_c, 0.0);
  EXPECT_EQ(back.state, TemperatureState::kOutOfRange);
  EXPECT_EQ(back.flags, kTemperatureRangeKnown | kTemperatureOutsideRange |
                            kTemperatureModelApplied | kTemperatureModelAside);
}

TEST(ProtocolTemperature, HandComputedBytes) {
  TemperatureFrame m;
  m.temperature_c = 25.0;  // 2500 = 0x09C4
  m.range_min_c = -0.01;   // -1 = 0xFFFF
  m.range_max_c = 327.67;  // 32767 = 0x7FFF
  m.state = TemperatureState::kIoError;
  m.flags = kTemperatureRangeKnown | kTemperatureOutsideRange;
  const Frame f = encode(m, 5);
  EXPECT_EQ(f.id, 0x605u);
  EXPECT_EQ(bytes_of(f), (Bytes{0xC4, 0x09, 0xFF, 0xFF, 0xFF, 0x7F, 0x02, 0x03}));
  m.flags = kTemperatureModelAside;  // bit 59: byte 7, bit 3
  EXPECT_EQ(bytes_of(encode(m, 5)), (Bytes{0xC4, 0x09, 0xFF, 0xFF, 0xFF, 0x7F, 0x02, 0x08}));
  m.flags = kTemperatureRangeKnown | kTemperatureModelApplied;  // bits 56 and 58
  EXPECT_EQ(bytes_of(encode(m, 5)), (Bytes{0xC4, 0x09, 0xFF, 0xFF, 0xFF, 0x7F, 0x02, 0x05}));
}

TEST(ProtocolTemperature, UnknownStateIsOutOfRangeAndReservedFlagsIgnored) {
  Frame f = encode(TemperatureFrame{}, 0);
  f.data[7] = 0xF0;
  TemperatureFrame back;
  back.flags = 0x55;
  ASSERT_EQ(decode(f, back), DecodeError::kOk);
  EXPECT_EQ(back.flags, 0);
  f.data[6] = 4;
  TemperatureFrame untouched;
  untouched.temperature_c = 99.0;
  EXPECT_EQ(decode(f, untouched), DecodeError::kOutOfRange);
  EXPECT_EQ(untouched.temperature_c, 99.0);
  TemperatureFrame t;
  EXPECT_EQ(decode(encode(ForceFrame{}, 0), t), DecodeError::kWrongFunction);
  Frame short_frame = encode(TemperatureFrame{}, 0);
  short_frame.length = 7;
  EXPECT_EQ(decode(short_frame, t), DecodeError::kBadLength);
}

// ---------------------------------------------------------------------------------------
// Errors common to every frame

TEST(ProtocolErrors, WrongFunctionIsRefusedWhateverTheNode) {
  const Frame pulse = encode(PulseFrame{}, 4);
  CommandFrame command;
  AckFrame ack;
  StatusFrame status;
  HeartbeatFrame heartbeat;
  ResultFrame result;
  ForceFrame force;
  EXPECT_EQ(decode(pulse, command), DecodeError::kWrongFunction);
  EXPECT_EQ(decode(pulse, ack), DecodeError::kWrongFunction);
  EXPECT_EQ(decode(pulse, status), DecodeError::kWrongFunction);
  EXPECT_EQ(decode(pulse, heartbeat), DecodeError::kWrongFunction);
  EXPECT_EQ(decode(pulse, result), DecodeError::kWrongFunction);
  EXPECT_EQ(decode(pulse, force), DecodeError::kWrongFunction);
  PulseFrame p;
  EXPECT_EQ(decode(encode(ForceFrame{}, 4), p), DecodeError::kWrongFunction);
  EXPECT_EQ(decode(encode(StatusFrame{}, 4), heartbeat), DecodeError::kWrongFunction);
}

TEST(ProtocolErrors, IdentifiersAboveElevenBitsAreRefused) {
  // 0x1100 has function bits 0x10 in the 11-bit view, but is not a standard identifier.
  PulseFrame p;
  EXPECT_EQ(decode(frame_with(0x1100, {}), p), DecodeError::kWrongFunction);
}

TEST(ProtocolErrors, EveryFrameNeedsEightBytes) {
  const std::uint8_t short_lengths[] = {0, 7};
  for (std::uint8_t length : short_lengths) {
    PulseFrame p;
    CommandFrame c;
    AckFrame a;
    StatusFrame s;
    HeartbeatFrame h;
    ResultFrame r;
    ForceFrame f;
    EXPECT_EQ(decode(frame_with(0x100, {}, length), p), DecodeError::kBadLength);
    EXPECT_EQ(decode(frame_with(0x200, {1}, length), c), DecodeError::kBadLength);
    EXPECT_EQ(decode(frame_with(0x210, {}, length), a), DecodeError::kBadLength);
    EXPECT_EQ(decode(frame_with(0x300, {}, length), s), DecodeError::kBadLength);
    EXPECT_EQ(decode(frame_with(0x310, {}, length), h), DecodeError::kBadLength);
    EXPECT_EQ(decode(frame_with(0x400, {}, length), r), DecodeError::kBadLength);
    EXPECT_EQ(decode(frame_with(0x500, {}, length), f), DecodeError::kBadLength);
  }
}

TEST(ProtocolErrors, FunctionIsCheckedBeforeLengthAndLengthBeforeRange) {
  CommandFrame c;
  EXPECT_EQ(decode(frame_with(0x100, {0}, 3), c), DecodeError::kWrongFunction);
  EXPECT_EQ(decode(frame_with(0x200, {0}, 3), c), DecodeError::kBadLength);
  EXPECT_EQ(decode(frame_with(0x200, {0}, 8), c), DecodeError::kOutOfRange);
}

TEST(ProtocolErrors, OutIsUntouchedOnError) {
  PulseFrame p;
  p.counts[0] = 99;
  p.sequence = 5;
  EXPECT_EQ(decode(frame_with(0x100, {0xFF, 0xFF}, 6), p), DecodeError::kBadLength);
  EXPECT_EQ(p.counts[0], 99);
  EXPECT_EQ(p.sequence, 5);
  StatusFrame s;
  s.counter = 9;
  EXPECT_EQ(decode(frame_with(0x300, {9, 0, 0, 0, 0, 0, 0, 1}), s), DecodeError::kOutOfRange);
  EXPECT_EQ(s.counter, 9);
}

TEST(Codec, ThermalModelFrameRoundTripsAndRefusesAnUndefinedChange) {
  ThermalModelFrame m;
  m.min_c = -12.345;  // -1234.5 steps -> -12.35 (half away from zero) or -12.34
  m.max_c = 61.5;
  m.points = 7;
  m.change = ModelChange::kExtended;
  const std::uint8_t orders[9] = {1, 0, 0, 2, 0, 3, 1, 1, 0};
  for (int p = 0; p < 9; ++p) m.order[p] = orders[p];
  m.record_kept = true;
  const Frame f = encode(m, 4);
  EXPECT_EQ(f.id, 0x614u);
  ThermalModelFrame back;
  ASSERT_EQ(decode(f, back), DecodeError::kOk);
  EXPECT_NEAR(back.min_c, -12.345, 0.006);
  EXPECT_DOUBLE_EQ(back.max_c, 61.5);
  EXPECT_EQ(back.points, 7);
  EXPECT_EQ(back.change, ModelChange::kExtended);
  for (int p = 0; p < 9; ++p) EXPECT_EQ(back.order[p], orders[p]) << p;
  EXPECT_TRUE(back.record_kept);
  // Byte 4: points 7 in the low nibble, change 1 in the high one; byte 5 the first four
  // orders (1, 0, 0, 2 from bit 0 up); bits 59-63 zero.
  EXPECT_EQ(f.data[4], 0x17);
  EXPECT_EQ(f.data[5], 0x81);
  EXPECT_EQ(f.data[7] & 0xF8, 0);
  Frame bad = f;
  bad.data[4] = static_cast<std::uint8_t>((bad.data[4] & 0x0F) | 0x50);  // change 5
  ThermalModelFrame untouched;
  untouched.points = 9;
  EXPECT_EQ(decode(bad, untouched), DecodeError::kOutOfRange);
  EXPECT_EQ(untouched.points, 9);
  bad = f;
  bad.length = 7;
  EXPECT_EQ(decode(bad, untouched), DecodeError::kBadLength);
  EXPECT_STREQ(to_string(ModelChange::kErased), "erased");
  EXPECT_STREQ(to_string(ModelChange::kCreated), "created");
  EXPECT_STREQ(to_string(ModelChange::kReverted), "reverted");
  // The last defined change, 4 (reverted), decodes; byte 4's high nibble carries it.
  Frame reverted = f;
  reverted.data[4] = static_cast<std::uint8_t>((reverted.data[4] & 0x0F) | 0x40);
  ASSERT_EQ(decode(reverted, back), DecodeError::kOk);
  EXPECT_EQ(back.change, ModelChange::kReverted);
  EXPECT_STREQ(to_string(Function::kThermalModel), "thermal_model");
}

}  // namespace
}  // namespace psocal::protocol
