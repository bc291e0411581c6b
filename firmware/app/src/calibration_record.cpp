#include "psocal/firmware/calibration_record.hpp"

#include "byte_layout.hpp"

#include <cmath>
#include <cstring>

namespace psocal::firmware {
namespace {

using namespace layout;

// Field offsets of the layout; the static_assert below keeps them and kRecordSize in step.
constexpr std::size_t kF64 = 8, kF32 = 4;  // bytes of a double, of a float
constexpr std::size_t kKaAt = 16, kDaAt = kKaAt + 6 * kF64, kSigmaKaAt = kDaAt + 3 * kF64;
constexpr std::size_t kSigmaDaAt = kSigmaKaAt + 6 * kF32, kResidualAt = kSigmaDaAt + 3 * kF32;
constexpr std::size_t kConditionAt = kResidualAt + 4, kVerdictAt = kConditionAt + 4;
constexpr std::size_t kPosesAt = kVerdictAt + 1;
// Version 1 ends with its CRC here; version 2 puts the temperatures there and its CRC after.
constexpr std::size_t kCrcVersion1At = kPosesAt + 3;
constexpr std::size_t kTemperatureMinAt = kCrcVersion1At, kTemperatureMaxAt = kTemperatureMinAt + 4;
constexpr std::size_t kCrcAt = kTemperatureMaxAt + 4;
static_assert(kCrcAt + 4 == kRecordSize, "record layout and size disagree");
static_assert(kCrcVersion1At + 4 == kRecordSizeVersion1, "version 1 layout and size disagree");
constexpr std::uint16_t kVersion1 = 1;
// Plausible temperatures of a record, C: the HAL's plausible range.
constexpr float kMinRecordTemperatureC = -80.0f, kMaxRecordTemperatureC = 200.0f;

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t length) {
  // Nibble table: 64 bytes of flash instead of 1 KiB, two lookups per byte.
  static constexpr std::uint32_t kTable[16] = {0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu,
                                               0x76DC4190u, 0x6B6B51F4u, 0x4DB26158u, 0x5005713Cu,
                                               0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
                                               0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu};
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < length; ++i) {
    crc ^= data[i];
    crc = (crc >> 4) ^ kTable[crc & 0x0Fu];
    crc = (crc >> 4) ^ kTable[crc & 0x0Fu];
  }
  return crc ^ 0xFFFFFFFFu;
}

void serialise(const CalibrationRecord& r, std::uint8_t (&out)[kRecordSize]) {
  std::memset(out, 0, kRecordSize);
  put_header(out, kRecordMagic, kRecordVersion, static_cast<std::uint16_t>(kRecordSize),
             r.write_counter);
  for (std::size_t i = 0; i < 6; ++i) {
    put_f64(out + kKaAt + 8 * i, r.Ka[i]);
    put_f32(out + kSigmaKaAt + 4 * i, r.sigma_Ka[i]);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    put_f64(out + kDaAt + 8 * i, r.Da[i]);
    put_f32(out + kSigmaDaAt + 4 * i, r.sigma_Da[i]);
  }
  put_f32(out + kResidualAt, r.residual_rms_ug);
  put_f32(out + kConditionAt, r.condition);
  out[kVerdictAt] = r.verdict;
  out[kPosesAt] = r.poses;
  put_f32(out + kTemperatureMinAt, r.temperature_min_c);
  put_f32(out + kTemperatureMaxAt, r.temperature_max_c);
  put_u32(out + kCrcAt, crc32(out, kCrcAt));
}

Status validate(const CalibrationRecord& r) {
  // A residual RMS and a condition number are >= 0 by construction.
  bool sane = std::isfinite(r.residual_rms_ug) && std::isfinite(r.condition) &&
              r.residual_rms_ug >= 0 && r.condition >= 0;
  for (int i = 0; i < 6; ++i) {
    sane = sane && std::isfinite(r.Ka[i]) && std::isfinite(r.sigma_Ka[i]) && r.sigma_Ka[i] >= 0;
  }
  for (int i = 0; i < 3; ++i) {
    sane = sane && std::isfinite(r.Da[i]) && std::isfinite(r.sigma_Da[i]) && r.sigma_Da[i] >= 0;
  }
  // A record with NaN parameters or a sign-flipped scale was written by a broken writer.
  for (int a = 0; a < 3; ++a) sane = sane && r.Ka[ka_index(a, a)] > 0;
  const bool no_temperature = std::isnan(r.temperature_min_c) && std::isnan(r.temperature_max_c);
  const bool temperature_range = r.temperature_min_c >= kMinRecordTemperatureC &&
                                 r.temperature_min_c <= r.temperature_max_c &&
                                 r.temperature_max_c <= kMaxRecordTemperatureC;
  sane = sane && (no_temperature || temperature_range);
  return sane ? Status::kOk : Status::kCorruptRecord;
}

Status deserialise(const std::uint8_t (&in)[kRecordSize], CalibrationRecord& out) {
  if (get_u32(in + kMagicAt) != kRecordMagic) return Status::kCorruptRecord;
  const std::uint16_t version = get_u16(in + kVersionAt);
  const std::uint16_t length = get_u16(in + kLengthAt);
  const bool current = version == kRecordVersion && length == kRecordSize &&
                       get_u32(in + kCrcAt) == crc32(in, kCrcAt);
  const bool version1 = version == kVersion1 && length == kRecordSizeVersion1 &&
                        get_u32(in + kCrcVersion1At) == crc32(in, kCrcVersion1At);
  // A later layout keeps the magic and version fields where they are; its CRC is not ours
  // to check, so this is all that can be said of it.
  if (version > kRecordVersion) return Status::kUnsupportedRecordVersion;
  if (!current && !version1) return Status::kCorruptRecord;
  CalibrationRecord r;
  r.write_counter = get_u32(in + kCounterAt);
  for (std::size_t i = 0; i < 6; ++i) {
    r.Ka[i] = get_f64(in + kKaAt + 8 * i);
    r.sigma_Ka[i] = get_f32(in + kSigmaKaAt + 4 * i);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    r.Da[i] = get_f64(in + kDaAt + 8 * i);
    r.sigma_Da[i] = get_f32(in + kSigmaDaAt + 4 * i);
  }
  r.residual_rms_ug = get_f32(in + kResidualAt);
  r.condition = get_f32(in + kConditionAt);
  r.verdict = in[kVerdictAt];
  r.poses = in[kPosesAt];
  if (current) {
    r.temperature_min_c = get_f32(in + kTemperatureMinAt);
    r.temperature_max_c = get_f32(in + kTemperatureMaxAt);
  }
  if (validate(r) != Status::kOk) return Status::kCorruptRecord;
  out = r;
  return Status::kOk;
}

}  // namespace psocal::firmware
