// The psocal frame codec. Every payload is treated as one 64-bit little-endian word, so a
// signal at DBC start bit b (Intel byte order) is simply bits b.. of that word; this keeps
// the code identical to the layout tables of docs/can-protocol.md and dbc/psocal.dbc.
#include "psocal/protocol/codec.hpp"

#include <cmath>
#include <cstdint>

namespace psocal::protocol {
namespace {

constexpr std::uint8_t kFrameLength = 8;  // Every psocal frame is a full classic frame.
constexpr std::uint32_t kMaxStandardId = 0x7FF;

// Field widths and ranges that more than one frame uses.
constexpr unsigned kCountBits = 18;
constexpr std::int64_t kCountMax = (std::int64_t{1} << (kCountBits - 1)) - 1;
constexpr std::int64_t kCountMin = -(std::int64_t{1} << (kCountBits - 1));
constexpr unsigned kPulseSequenceBits = 10;
constexpr std::int64_t kInt32Min = -2147483648LL;
constexpr std::int64_t kInt32Max = 2147483647LL;
constexpr std::int64_t kUint24Max = (std::int64_t{1} << 24) - 1;
constexpr std::uint8_t kProgressMax = 100;

// Scalings, as steps per physical unit (the inverse of the DBC factor). Multiplying by an
// exact integer and dividing by it on the way back keeps both directions correctly rounded.
constexpr double kSigmaStepsPerUnit = 1000.0;  // factor 0.001
constexpr double kForceStepsPerG = 2000.0;     // factor 0.0005 g
constexpr double kCentidegreesPerC = 100.0;    // factor 0.01 C
constexpr double kResultStepsPerUnit[kResultItems] = {
    100.0,   // Ka11, counts per g, factor 0.01
    1000.0,  // Ka12, factor 0.001
    1000.0,  // Ka13, factor 0.001
    100.0,   // Ka22, factor 0.01
    1000.0,  // Ka23, factor 0.001
    100.0,   // Ka33, factor 0.01
    100.0,   // Dax, counts, factor 0.01
    100.0,   // Day, factor 0.01
    100.0,   // Daz, factor 0.01
    100.0,   // quality: residual, micro-g, factor 0.01
    100.0,   // certificate: region, sigma, factor 0.01
};
constexpr double kGapStepsPerUnit = 1e6;  // certificate: relative gap, factor 1e-6

constexpr std::uint8_t kOpcodeFirst = static_cast<std::uint8_t>(Opcode::kStartCalibration);
constexpr std::uint8_t kOpcodeLast = static_cast<std::uint8_t>(Opcode::kAuthChallenge);
constexpr std::uint8_t kAckCodeLast = static_cast<std::uint8_t>(AckCode::kStale);
constexpr std::uint8_t kStateLast = static_cast<std::uint8_t>(UnitState::kFault);
constexpr std::uint8_t kTemperatureStateLast =
    static_cast<std::uint8_t>(TemperatureState::kOutOfRange);
constexpr std::uint8_t kTemperatureFlagsDefined = kTemperatureRangeKnown |
                                                  kTemperatureOutsideRange |
                                                  kTemperatureModelApplied | kTemperatureModelAside;
constexpr std::uint8_t kResultFunctionFirst = static_cast<std::uint8_t>(Function::kResult);
constexpr std::uint8_t kResultFunctionLast =
    static_cast<std::uint8_t>(kResultFunctionFirst + kResultItems - 1);

/// The payload as one little-endian 64-bit word (byte 0 in bits 0-7).
std::uint64_t load_word(const std::uint8_t (&data)[8]) {
  std::uint64_t word = 0;
  for (unsigned i = 0; i < 8; ++i) word |= static_cast<std::uint64_t>(data[i]) << (8 * i);
  return word;
}

/// Writes `word` into the payload, byte 0 from bits 0-7.
void store_word(std::uint64_t word, std::uint8_t (&data)[8]) {
  for (unsigned i = 0; i < 8; ++i) data[i] = static_cast<std::uint8_t>(word >> (8 * i));
}

/// The `length`-bit unsigned field at bit `start` (length < 64).
std::uint64_t get_field(std::uint64_t word, unsigned start, unsigned length) {
  return (word >> start) & ((std::uint64_t{1} << length) - 1);
}

/// Sets the `length`-bit field at bit `start` to the low bits of `value` (length < 64).
void put_field(std::uint64_t& word, unsigned start, unsigned length, std::uint64_t value) {
  const std::uint64_t mask = ((std::uint64_t{1} << length) - 1) << start;
  word = (word & ~mask) | ((value << start) & mask);
}

/// The two's-complement value of a `length`-bit field.
std::int64_t sign_extend(std::uint64_t raw, unsigned length) {
  const std::uint64_t sign = std::uint64_t{1} << (length - 1);
  return static_cast<std::int64_t>(raw ^ sign) - static_cast<std::int64_t>(sign);
}

/// `value` limited to [lo, hi].
std::int64_t clamp(std::int64_t value, std::int64_t lo, std::int64_t hi) {
  return value < lo ? lo : (value > hi ? hi : value);
}

/// `value` in steps of 1/steps_per_unit, rounded to nearest (halves away from zero) and
/// limited to [lo, hi]; NaN gives `nan_steps`.
std::int64_t to_steps(double value, double steps_per_unit, std::int64_t lo, std::int64_t hi,
                      std::int64_t nan_steps) {
  if (std::isnan(value)) return nan_steps;
  const double scaled = value * steps_per_unit;
  // Clamp before converting: out-of-range (or infinite) doubles must not reach llround.
  if (scaled <= static_cast<double>(lo)) return lo;
  if (scaled >= static_cast<double>(hi)) return hi;
  return clamp(static_cast<std::int64_t>(std::llround(scaled)), lo, hi);
}

/// A frame of `function` for `node`, full length, all data zero.
Frame empty_frame(std::uint8_t function, std::uint8_t node) {
  Frame f;
  f.id = (static_cast<std::uint32_t>(function) << 4) | (node & 0x0Fu);
  f.length = kFrameLength;
  return f;
}

/// Whether `id` is an 11-bit identifier with a function in [first, last].
bool function_in(std::uint32_t id, std::uint8_t first, std::uint8_t last) {
  if (id > kMaxStandardId) return false;
  const std::uint8_t function = function_of(id);
  return function >= first && function <= last;
}

/// The identifier and length checks every decoder starts with.
DecodeError check_frame(const Frame& f, std::uint8_t first_function, std::uint8_t last_function) {
  if (!function_in(f.id, first_function, last_function)) return DecodeError::kWrongFunction;
  if (f.length != kFrameLength) return DecodeError::kBadLength;
  return DecodeError::kOk;
}

DecodeError check_frame(const Frame& f, Function function) {
  const auto value = static_cast<std::uint8_t>(function);
  return check_frame(f, value, value);
}

}  // namespace

// --- Pulse: x, y, z int18 at bits 0, 18, 36; sequence uint10 at bit 54. ---

Frame encode(const PulseFrame& m, std::uint8_t node) {
  Frame f = empty_frame(static_cast<std::uint8_t>(Function::kPulse), node);
  std::uint64_t word = 0;
  for (unsigned axis = 0; axis < 3; ++axis) {
    const std::int64_t count = clamp(m.counts[axis], kCountMin, kCountMax);
    put_field(word, axis * kCountBits, kCountBits, static_cast<std::uint64_t>(count));
  }
  // The sequence is a wrapping counter: keep its low ten bits rather than clamping.
  put_field(word, 3 * kCountBits, kPulseSequenceBits, m.sequence);
  store_word(word, f.data);
  return f;
}

DecodeError decode(const Frame& f, PulseFrame& out) {
  const DecodeError error = check_frame(f, Function::kPulse);
  if (error != DecodeError::kOk) return error;
  const std::uint64_t word = load_word(f.data);
  for (unsigned axis = 0; axis < 3; ++axis) {
    out.counts[axis] = static_cast<std::int32_t>(
        sign_extend(get_field(word, axis * kCountBits, kCountBits), kCountBits));
  }
  out.sequence = static_cast<std::uint16_t>(get_field(word, 3 * kCountBits, kPulseSequenceBits));
  return DecodeError::kOk;
}

// --- Command: opcode, tag, arg[6]. ---

Frame encode(const CommandFrame& m, std::uint8_t node) {
  Frame f = empty_frame(static_cast<std::uint8_t>(Function::kCommand), node);
  f.data[0] = static_cast<std::uint8_t>(m.opcode);
  f.data[1] = m.tag;
  for (unsigned i = 0; i < 6; ++i) f.data[2 + i] = m.arg[i];
  return f;
}

DecodeError decode(const Frame& f, CommandFrame& out) {
  const DecodeError error = check_frame(f, Function::kCommand);
  if (error != DecodeError::kOk) return error;
  if (f.data[0] < kOpcodeFirst || f.data[0] > kOpcodeLast) return DecodeError::kOutOfRange;
  out.opcode = static_cast<Opcode>(f.data[0]);
  out.tag = f.data[1];
  for (unsigned i = 0; i < 6; ++i) out.arg[i] = f.data[2 + i];
  return DecodeError::kOk;
}

// --- Ack: opcode, tag, code, detail u32 (bytes 3-6), byte 7 reserved. ---

Frame encode(const AckFrame& m, std::uint8_t node) {
  Frame f = empty_frame(static_cast<std::uint8_t>(Function::kAck), node);
  std::uint64_t word = 0;
  put_field(word, 0, 8, static_cast<std::uint8_t>(m.opcode));
  put_field(word, 8, 8, m.tag);
  put_field(word, 16, 8, static_cast<std::uint8_t>(m.code));
  put_field(word, 24, 32, m.detail);
  store_word(word, f.data);
  return f;
}

DecodeError decode(const Frame& f, AckFrame& out) {
  const DecodeError error = check_frame(f, Function::kAck);
  if (error != DecodeError::kOk) return error;
  // The opcode is not range-checked: an ack of kUnknownCommand echoes whatever arrived.
  if (f.data[2] > kAckCodeLast) return DecodeError::kOutOfRange;
  const std::uint64_t word = load_word(f.data);
  out.opcode = static_cast<Opcode>(f.data[0]);
  out.tag = f.data[1];
  out.code = static_cast<AckCode>(f.data[2]);
  out.detail = static_cast<std::uint32_t>(get_field(word, 24, 32));
  return DecodeError::kOk;
}

// --- Auth challenge and response: tag (byte 0), seven bytes (1-7) as they are. ---

namespace {

/// The frame of `function` carrying a tag and seven opaque bytes.
Frame encode_tagged(Function function, std::uint8_t node, std::uint8_t tag,
                    const std::uint8_t (&bytes)[7]) {
  Frame f = empty_frame(static_cast<std::uint8_t>(function), node);
  f.data[0] = tag;
  for (unsigned i = 0; i < 7; ++i) f.data[1 + i] = bytes[i];
  return f;
}

DecodeError decode_tagged(const Frame& f, Function function, std::uint8_t& tag,
                          std::uint8_t (&bytes)[7]) {
  const DecodeError error = check_frame(f, function);
  if (error != DecodeError::kOk) return error;
  tag = f.data[0];
  for (unsigned i = 0; i < 7; ++i) bytes[i] = f.data[1 + i];
  return DecodeError::kOk;
}

}  // namespace

static_assert(kChallengeBytes == 7 && kResponseBytes == 7, "auth frames carry seven bytes");

Frame encode(const AuthChallengeFrame& m, std::uint8_t node) {
  return encode_tagged(Function::kAuthChallenge, node, m.tag, m.challenge);
}
Frame encode(const AuthResponseFrame& m, std::uint8_t node) {
  return encode_tagged(Function::kAuthResponse, node, m.tag, m.mac);
}
DecodeError decode(const Frame& f, AuthChallengeFrame& out) {
  return decode_tagged(f, Function::kAuthChallenge, out.tag, out.challenge);
}
DecodeError decode(const Frame& f, AuthResponseFrame& out) {
  return decode_tagged(f, Function::kAuthResponse, out.tag, out.mac);
}

// --- Status: eight bytes, one field each. ---

Frame encode(const StatusFrame& m, std::uint8_t node) {
  Frame f = empty_frame(static_cast<std::uint8_t>(Function::kStatus), node);
  f.data[0] = static_cast<std::uint8_t>(m.state);
  f.data[1] = m.poses_seen;
  f.data[2] = m.poses_accepted;
  f.data[3] = m.next_pose;
  f.data[4] = m.progress > kProgressMax ? kProgressMax : m.progress;
  f.data[5] = m.last_error;
  f.data[6] = m.flags;
  f.data[7] = m.counter;
  return f;
}

DecodeError decode(const Frame& f, StatusFrame& out) {
  const DecodeError error = check_frame(f, Function::kStatus);
  if (error != DecodeError::kOk) return error;
  if (f.data[0] > kStateLast || f.data[4] > kProgressMax) return DecodeError::kOutOfRange;
  out.state = static_cast<UnitState>(f.data[0]);
  out.poses_seen = f.data[1];
  out.poses_accepted = f.data[2];
  out.next_pose = f.data[3];
  out.progress = f.data[4];
  out.last_error = f.data[5];
  out.flags = f.data[6];
  out.counter = f.data[7];
  return DecodeError::kOk;
}

// --- Heartbeat: state, flags, uptime_s u32 (bytes 2-5), record_counter u16 (bytes 6-7). ---

Frame encode(const HeartbeatFrame& m, std::uint8_t node) {
  Frame f = empty_frame(static_cast<std::uint8_t>(Function::kHeartbeat), node);
  std::uint64_t word = 0;
  put_field(word, 0, 8, static_cast<std::uint8_t>(m.state));
  put_field(word, 8, 8, m.flags);
  put_field(word, 16, 32, m.uptime_s);
  put_field(word, 48, 16, m.record_counter);
  store_word(word, f.data);
  return f;
}

DecodeError decode(const Frame& f, HeartbeatFrame& out) {
  const DecodeError error = check_frame(f, Function::kHeartbeat);
  if (error != DecodeError::kOk) return error;
  if (f.data[0] > kStateLast) return DecodeError::kOutOfRange;
  const std::uint64_t word = load_word(f.data);
  out.state = static_cast<UnitState>(f.data[0]);
  out.flags = f.data[1];
  out.uptime_s = static_cast<std::uint32_t>(get_field(word, 16, 32));
  out.record_counter = static_cast<std::uint16_t>(get_field(word, 48, 16));
  return DecodeError::kOk;
}

// --- Result: function 0x40 + item; byte 0 repeats the item. Items 0-8: value int32
// (bytes 1-4), sigma uint24 (bytes 5-7). Item 9: residual int32 (bytes 1-4), verdict (byte
// 5), poses (byte 6), byte 7 reserved. Item 10: region uint16 (bytes 1-2), gap uint16
// (bytes 3-4), flags (byte 5), rejected poses uint16 (bytes 6-7). ---

Frame encode(const ResultFrame& m, std::uint8_t node) {
  const auto item = static_cast<std::uint8_t>(m.item);
  // An undefined item goes out on the last result identifier with its raw byte 0, which
  // disagrees with the identifier, so decoders refuse it instead of misreading it.
  const std::uint8_t function = item < kResultItems
                                    ? static_cast<std::uint8_t>(kResultFunctionFirst + item)
                                    : kResultFunctionLast;
  Frame f = empty_frame(function, node);
  const std::uint8_t scaling_item =
      item < kResultItems ? item : static_cast<std::uint8_t>(kResultItems - 1);
  std::uint64_t word = 0;
  put_field(word, 0, 8, item);
  if (m.item == ResultItem::kCertificate) {
    // NaN saturates: "at least this far from certified" is the honest reading.
    put_field(word, 8, 16,
              static_cast<std::uint64_t>(
                  to_steps(m.region_sigma, kResultStepsPerUnit[item], 0, 65535, 65535)));
    put_field(
        word, 24, 16,
        static_cast<std::uint64_t>(to_steps(m.relative_gap, kGapStepsPerUnit, 0, 65535, 65535)));
    put_field(word, 40, 8, m.certificate_flags);
    put_field(word, 48, 16, m.rejected_poses);
    store_word(word, f.data);
    return f;
  }
  const std::int64_t value =
      to_steps(m.value, kResultStepsPerUnit[scaling_item], kInt32Min, kInt32Max, 0);
  put_field(word, 8, 32, static_cast<std::uint64_t>(value));
  if (m.item == ResultItem::kQuality) {
    put_field(word, 40, 8, m.verdict);
    put_field(word, 48, 8, m.poses);
  } else {
    // A NaN sigma saturates: "at least this uncertain" is the honest reading.
    const std::int64_t sigma = to_steps(m.sigma, kSigmaStepsPerUnit, 0, kUint24Max, kUint24Max);
    put_field(word, 40, 24, static_cast<std::uint64_t>(sigma));
  }
  store_word(word, f.data);
  return f;
}

DecodeError decode(const Frame& f, ResultFrame& out) {
  const DecodeError error = check_frame(f, kResultFunctionFirst, kResultFunctionLast);
  if (error != DecodeError::kOk) return error;
  const auto item = static_cast<std::uint8_t>(function_of(f.id) - kResultFunctionFirst);
  if (f.data[0] != item) return DecodeError::kOutOfRange;
  const std::uint64_t word = load_word(f.data);
  ResultFrame result;
  result.item = static_cast<ResultItem>(item);
  if (result.item == ResultItem::kCertificate) {
    result.region_sigma = static_cast<double>(get_field(word, 8, 16)) / kResultStepsPerUnit[item];
    result.relative_gap = static_cast<double>(get_field(word, 24, 16)) / kGapStepsPerUnit;
    result.certificate_flags = f.data[5];
    result.rejected_poses = static_cast<std::uint16_t>(get_field(word, 48, 16));
    out = result;
    return DecodeError::kOk;
  }
  result.value =
      static_cast<double>(sign_extend(get_field(word, 8, 32), 32)) / kResultStepsPerUnit[item];
  if (result.item == ResultItem::kQuality) {
    result.verdict = f.data[5];
    result.poses = f.data[6];
  } else {
    result.sigma = static_cast<double>(get_field(word, 40, 24)) / kSigmaStepsPerUnit;
  }
  out = result;
  return DecodeError::kOk;
}

// --- Force: fx, fy, fz int16 (0.0005 g), sequence u16. ---

Frame encode(const ForceFrame& m, std::uint8_t node) {
  Frame f = empty_frame(static_cast<std::uint8_t>(Function::kForce), node);
  std::uint64_t word = 0;
  for (unsigned axis = 0; axis < 3; ++axis) {
    const std::int64_t steps = to_steps(m.f[axis], kForceStepsPerG, -32768, 32767, 0);
    put_field(word, 16 * axis, 16, static_cast<std::uint64_t>(steps));
  }
  put_field(word, 48, 16, m.sequence);
  store_word(word, f.data);
  return f;
}

DecodeError decode(const Frame& f, ForceFrame& out) {
  const DecodeError error = check_frame(f, Function::kForce);
  if (error != DecodeError::kOk) return error;
  const std::uint64_t word = load_word(f.data);
  for (unsigned axis = 0; axis < 3; ++axis) {
    out.f[axis] =
        static_cast<double>(sign_extend(get_field(word, 16 * axis, 16), 16)) / kForceStepsPerG;
  }
  out.sequence = static_cast<std::uint16_t>(get_field(word, 48, 16));
  return DecodeError::kOk;
}

// --- Temperature: temperature, range min, range max int16 (0.01 C) at bits 0, 16, 32; state
// (byte 6), flags (byte 7). ---

Frame encode(const TemperatureFrame& m, std::uint8_t node) {
  Frame f = empty_frame(static_cast<std::uint8_t>(Function::kTemperature), node);
  std::uint64_t word = 0;
  const double values[3] = {m.temperature_c, m.range_min_c, m.range_max_c};
  for (unsigned i = 0; i < 3; ++i) {
    const std::int64_t steps = to_steps(values[i], kCentidegreesPerC, -32768, 32767, 0);
    put_field(word, 16 * i, 16, static_cast<std::uint64_t>(steps));
  }
  put_field(word, 48, 8, static_cast<std::uint8_t>(m.state));
  put_field(word, 56, 8, m.flags & kTemperatureFlagsDefined);
  store_word(word, f.data);
  return f;
}

DecodeError decode(const Frame& f, TemperatureFrame& out) {
  const DecodeError error = check_frame(f, Function::kTemperature);
  if (error != DecodeError::kOk) return error;
  if (f.data[6] > kTemperatureStateLast) return DecodeError::kOutOfRange;
  const std::uint64_t word = load_word(f.data);
  double values[3];
  for (unsigned i = 0; i < 3; ++i) {
    values[i] =
        static_cast<double>(sign_extend(get_field(word, 16 * i, 16), 16)) / kCentidegreesPerC;
  }
  out.temperature_c = values[0];
  out.range_min_c = values[1];
  out.range_max_c = values[2];
  out.state = static_cast<TemperatureState>(f.data[6]);
  out.flags = static_cast<std::uint8_t>(f.data[7] & kTemperatureFlagsDefined);
  return DecodeError::kOk;
}

// --- Thermal model: range min, range max int16 (0.01 C) at bits 0, 16; points (4 bits) at
// 32, change (4 bits) at 36; nine orders of 2 bits from bit 40; record_kept at bit 58; bits
// 59-63 reserved (0). ---

Frame encode(const ThermalModelFrame& m, std::uint8_t node) {
  Frame f = empty_frame(static_cast<std::uint8_t>(Function::kThermalModel), node);
  std::uint64_t word = 0;
  const double values[2] = {m.min_c, m.max_c};
  for (unsigned i = 0; i < 2; ++i) {
    const std::int64_t steps = to_steps(values[i], kCentidegreesPerC, -32768, 32767, 0);
    put_field(word, 16 * i, 16, static_cast<std::uint64_t>(steps));
  }
  put_field(word, 32, 4, m.points > 15 ? 15u : m.points);
  put_field(word, 36, 4, static_cast<std::uint8_t>(m.change));
  for (unsigned p = 0; p < 9; ++p) put_field(word, 40 + 2 * p, 2, m.order[p] > 3 ? 3u : m.order[p]);
  put_field(word, 58, 1, m.record_kept ? 1u : 0u);
  store_word(word, f.data);
  return f;
}

DecodeError decode(const Frame& f, ThermalModelFrame& out) {
  const DecodeError error = check_frame(f, Function::kThermalModel);
  if (error != DecodeError::kOk) return error;
  const std::uint64_t word = load_word(f.data);
  if (get_field(word, 36, 4) > static_cast<std::uint8_t>(ModelChange::kReverted)) {
    return DecodeError::kOutOfRange;
  }
  ThermalModelFrame m;
  m.min_c = static_cast<double>(sign_extend(get_field(word, 0, 16), 16)) / kCentidegreesPerC;
  m.max_c = static_cast<double>(sign_extend(get_field(word, 16, 16), 16)) / kCentidegreesPerC;
  m.points = static_cast<std::uint8_t>(get_field(word, 32, 4));
  m.change = static_cast<ModelChange>(get_field(word, 36, 4));
  for (unsigned p = 0; p < 9; ++p)
    m.order[p] = static_cast<std::uint8_t>(get_field(word, 40 + 2 * p, 2));
  m.record_kept = get_field(word, 58, 1) != 0;
  out = m;
  return DecodeError::kOk;
}

}  // namespace psocal::protocol
