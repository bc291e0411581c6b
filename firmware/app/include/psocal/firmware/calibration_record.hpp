// The stored calibration record and its byte layout (little-endian, fixed size, CRC-32).
#pragma once

#include "psocal/status.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>

namespace psocal::firmware {

constexpr std::uint32_t kRecordMagic = 0x31435350u;  // "PSC1" in memory order
/// The layout written: version 2 adds the temperature range over the poses. Version 1
/// records (140 bytes, no temperatures) still load, with the temperatures unknown.
constexpr std::uint16_t kRecordVersion = 2;
constexpr std::size_t kRecordSize = 148;  ///< Bytes of the layout written (and read).
constexpr std::size_t kRecordSizeVersion1 = 140;

/// Entries of Ka's upper triangle in CalibrationRecord::Ka (a thermal point's first values).
constexpr int kRecordKaEntries = 6;

/// The index in CalibrationRecord::Ka of Ka(i, j), 0 <= i <= j < 3: the upper triangle row by
/// row, so the diagonal (the scales) is at 0, 3 and 5 and the cross-axis terms at 1, 2 and 4.
constexpr int ka_index(int i, int j) { return i * (5 - i) / 2 + j; }

/// The row of the Ka entry at record index `k`, 0 <= k < kRecordKaEntries.
constexpr int ka_row(int k) { return k < 3 ? 0 : (k < 5 ? 1 : 2); }

/// The column of the Ka entry at record index `k`, 0 <= k < kRecordKaEntries.
constexpr int ka_column(int k) { return k - ka_index(ka_row(k), 0); }

/// One calibration as stored: the canonical forward model, its uncertainty and quality.
struct CalibrationRecord {
  std::uint32_t write_counter = 0;   ///< Increments with every write; the newest wins.
  double Ka[kRecordKaEntries] = {};  ///< Canonical Ka upper triangle (ka_index()), counts per g.
  double Da[3] = {};                 ///< Bias, counts.
  float sigma_Ka[kRecordKaEntries] = {};  ///< 1-sigma of Ka, same order.
  float sigma_Da[3] = {};                 ///< 1-sigma of Da.
  float residual_rms_ug = 0;              ///< Residual RMS of the calibration, micro-g.
  float condition = 0;                    ///< Information condition number of its pose set.
  std::uint8_t verdict = 0;               ///< QualityFailure bits when stored (0: passed).
  std::uint8_t poses = 0;                 ///< Poses used.
  /// Lowest and highest sensor temperature over the poses, degrees Celsius; both NaN when
  /// unknown (no sensor, or a version-1 record).
  float temperature_min_c = std::numeric_limits<float>::quiet_NaN();
  float temperature_max_c = std::numeric_limits<float>::quiet_NaN();
};

/// True when `record` carries its temperature range.
inline bool has_temperature(const CalibrationRecord& record) {
  return record.temperature_min_c == record.temperature_min_c;  // not NaN; validate() pairs them
}

/// CRC-32 (IEEE 802.3, reflected, init and final xor 0xFFFFFFFF) of `length` bytes.
std::uint32_t crc32(const std::uint8_t* data, std::size_t length);

/// Writes `record` as kRecordSize bytes (magic, version, length, fields, CRC).
void serialise(const CalibrationRecord& record, std::uint8_t (&out)[kRecordSize]);

/// The checks every record passes before it is stored or after it is read: every field finite,
/// every sigma, the residual RMS and the condition number >= 0, the scale diagonal (Ka 11, 22,
/// 33) > 0, and the temperatures either both NaN or both within -80..200 C with min <= max.
/// kOk or kCorruptRecord.
Status validate(const CalibrationRecord& record);

/// Reads a record of version 2, or of version 1 (its temperatures NaN). kUnsupportedRecordVersion
/// for the magic with a later version; kCorruptRecord when magic, version, length or CRC do not
/// match, or the record fails validate(); `out` is untouched on error.
Status deserialise(const std::uint8_t (&in)[kRecordSize], CalibrationRecord& out);

}  // namespace psocal::firmware
