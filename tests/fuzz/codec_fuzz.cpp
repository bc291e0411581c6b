// The CAN codec: any frame (identifier, length, payload). Whatever decodes re-encodes to a
// frame that decodes to the same message, and that frame re-encodes to itself; a decoded
// message is within the protocol's ranges; nothing decodes from a wrong length or function.
#include "fuzz_support.hpp"

#include "psocal/protocol/codec.hpp"

#include <cmath>

namespace psocal::protocol {
namespace {

bool same(const PulseFrame& a, const PulseFrame& b) {
  return a.counts[0] == b.counts[0] && a.counts[1] == b.counts[1] && a.counts[2] == b.counts[2] &&
         a.sequence == b.sequence;
}
bool same(const CommandFrame& a, const CommandFrame& b) {
  return a.opcode == b.opcode && a.tag == b.tag && std::memcmp(a.arg, b.arg, sizeof a.arg) == 0;
}
bool same(const AckFrame& a, const AckFrame& b) {
  return a.opcode == b.opcode && a.tag == b.tag && a.code == b.code && a.detail == b.detail;
}
bool same(const StatusFrame& a, const StatusFrame& b) {
  return a.state == b.state && a.poses_seen == b.poses_seen &&
         a.poses_accepted == b.poses_accepted && a.next_pose == b.next_pose &&
         a.progress == b.progress && a.last_error == b.last_error && a.flags == b.flags &&
         a.counter == b.counter;
}
bool same(const HeartbeatFrame& a, const HeartbeatFrame& b) {
  return a.state == b.state && a.flags == b.flags && a.uptime_s == b.uptime_s &&
         a.record_counter == b.record_counter;
}
bool same(const ResultFrame& a, const ResultFrame& b) {
  return a.item == b.item && a.value == b.value && a.sigma == b.sigma && a.verdict == b.verdict &&
         a.poses == b.poses;
}
bool same(const ForceFrame& a, const ForceFrame& b) {
  return a.f[0] == b.f[0] && a.f[1] == b.f[1] && a.f[2] == b.f[2] && a.sequence == b.sequence;
}
bool same(const Frame& a, const Frame& b) {
  return a.id == b.id && a.length == b.length && std::memcmp(a.data, b.data, 8) == 0;
}

bool in_range(const PulseFrame& m) {
  for (std::int32_t c : m.counts) {
    if (c < -(1 << 17) || c >= (1 << 17)) return false;
  }
  return m.sequence < 1024;
}
bool in_range(const StatusFrame& m) { return m.progress <= 100; }
bool in_range(const ResultFrame& m) { return std::isfinite(m.value) && m.sigma >= 0; }
bool in_range(const ForceFrame& m) {
  return std::abs(m.f[0]) <= 16.4 && std::abs(m.f[1]) <= 16.4 && std::abs(m.f[2]) <= 16.4;
}
template <typename M>
bool in_range(const M&) {
  return true;
}

/// How many message types decoded `f`.
template <typename M>
int check(const Frame& f) {
  M first;
  if (decode(f, first) != DecodeError::kOk) return 0;
  PSOCAL_FUZZ_CHECK(f.length == 8 && f.id <= 0x7FFu, "decoded a frame of a wrong shape");
  PSOCAL_FUZZ_CHECK(in_range(first), "decoded a value out of the protocol's range");
  const Frame again = encode(first, node_of(f.id));
  PSOCAL_FUZZ_CHECK(again.id == f.id, "re-encoding changed the identifier");
  M second;
  PSOCAL_FUZZ_CHECK(decode(again, second) == DecodeError::kOk, "re-encoded frame not decodable");
  PSOCAL_FUZZ_CHECK(same(first, second), "decode, encode, decode changed the message");
  PSOCAL_FUZZ_CHECK(same(encode(second, node_of(f.id)), again), "encoding not stable");
  return 1;
}

}  // namespace
}  // namespace psocal::protocol

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace psocal::protocol;
  psocal::fuzz::ByteReader in(data, size);
  Frame f;
  f.id = in.u16() & 0xFFFu;  // a few identifiers above 11 bits too
  f.length = static_cast<std::uint8_t>(in.u8() % 10u);
  in.bytes(f.data, 8);
  const int decoded = check<PulseFrame>(f) + check<CommandFrame>(f) + check<AckFrame>(f) +
                      check<StatusFrame>(f) + check<HeartbeatFrame>(f) + check<ResultFrame>(f) +
                      check<ForceFrame>(f);
  PSOCAL_FUZZ_CHECK(decoded <= 1, "one frame decoded as two message types");
  return 0;
}
