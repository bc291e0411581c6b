// The stored calibration record and its byte layout (little-endian, fixed size, CRC-32).
#pragma once

#include "psocal/status.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal::firmware {

constexpr std::uint32_t kRecordMagic = 0x31435350u;  // "PSC1" in memory order
constexpr std::uint16_t kRecordVersion = 1;
constexpr std::size_t kRecordSize = 140;

/// One calibration as stored: the canonical forward model, its uncertainty and quality.
struct CalibrationRecord {
  std::uint32_t write_counter = 0;  ///< Increments with every write; the newest wins.
  double Ka[6] = {};      ///< Canonical Ka upper triangle: 11 12 13 22 23 33, counts per g.
  double Da[3] = {};      ///< Bias, counts.
  float sigma_Ka[6] = {}; ///< 1-sigma of Ka, same order.
  float sigma_Da[3] = {}; ///< 1-sigma of Da.
  float residual_rms_ug = 0;  ///< Residual RMS of the calibration, micro-g.
  float condition = 0;        ///< Information condition number of its pose set.
  std::uint8_t verdict = 0;   ///< QualityFailure bits when stored (0: passed).
  std::uint8_t poses = 0;     ///< Poses used.
};

/// CRC-32 (IEEE 802.3, reflected, init and final xor 0xFFFFFFFF) of `length` bytes.
std::uint32_t crc32(const std::uint8_t* data, std::size_t length);

/// Writes `record` as kRecordSize bytes (magic, version, length, fields, CRC).
void serialise(const CalibrationRecord& record, std::uint8_t (&out)[kRecordSize]);

/// The checks every record passes before it is stored or after it is read: every field finite,
/// every sigma, the residual RMS and the condition number >= 0, and the scale diagonal (Ka 11, 22, 33) > 0. kOk or kCorruptRecord.
Status validate(const CalibrationRecord& record);

/// Reads a record. kCorruptRecord when magic, version, length or CRC do not match, or the
/// record fails validate(); `out` is untouched then.
Status deserialise(const std::uint8_t (&in)[kRecordSize], CalibrationRecord& out);

}  // namespace psocal::firmware
