// The stored thermal model and its byte layout (little-endian, fixed size, CRC-32): the
// fitted model (what the unit applies) and the calibrations it was fitted to (so that a new
// calibration extends it by a refit), beside the calibration record.
#pragma once

#include "psocal/status.hpp"
#include "psocal/thermal_model.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal::firmware {

struct CalibrationRecord;

constexpr std::uint32_t kThermalMagic = 0x4D545350u;  // "PSTM" in memory order
constexpr std::uint16_t kThermalVersion = 1;
/// Calibrations a stored model keeps (the fit takes up to kMaxThermalPoints; a unit keeps
/// fewer so that the record stays small in RAM and flash).
constexpr std::size_t kThermalRecordPoints = 8;
/// Bytes of the layout: header 24, model 312, points 8 x 112, CRC 4.
constexpr std::size_t kThermalRecordSize = 1236;

/// One calibration the model was fitted to, as stored.
struct ThermalRecordPoint {
  float temperature_c = 0;                ///< Mid-point of its record's temperature range.
  double value[kThermalParameters] = {};  ///< Ka 11 12 13 22 23 33, Da x y z.
  float sigma[kThermalParameters] = {};   ///< Their 1-sigma, > 0.
};

/// The thermal model as stored.
struct ThermalRecord {
  std::uint32_t write_counter = 0;  ///< Increments with every write; the newest wins.
  ThermalModel<double> model{};     ///< What the unit applies; model.points == count.
  std::uint8_t count = 0;           ///< Points held, 1..kThermalRecordPoints.
  ThermalRecordPoint points[kThermalRecordPoints]{};  ///< The first `count` are used.
};

/// Why a thermal model's contents are refused (each a named check; kNone: it passes).
enum class ThermalFault : std::uint8_t {
  kNone = 0,
  kPointCount,   ///< count outside 1..kThermalRecordPoints, or model.points != count.
  kNonFinite,    ///< A NaN or infinite reference, range, coefficient, value or sigma.
  kOrder,        ///< An order above kMaxThermalOrder.
  kAboveOrder,   ///< A coefficient above its parameter's order is not zero.
  kTemperature,  ///< A temperature or the reference outside -80..200 C.
  kRange,        ///< min_c/max_c are not the lowest and highest point temperatures.
  kSigma,        ///< A sigma <= 0.
  kScale,        ///< A scale diagonal (Ka 11, 22, 33) of the model at Tref or of a point <= 0.
};

/// Name of a fault ("none", "point_count", ...); never null.
const char* to_string(ThermalFault fault);

/// The checks every thermal record passes before it is stored and after it is read.
ThermalFault check(const ThermalRecord& record);

/// Writes `record` as kThermalRecordSize bytes (magic, version, length, fields, CRC); points
/// past `count` are written as zeros.
void serialise(const ThermalRecord& record, std::uint8_t (&out)[kThermalRecordSize]);

/// Reads a record. kUnsupportedRecordVersion for the magic with a later version;
/// kCorruptRecord when magic, version, length or CRC do not match; kInvalidThermalModel when
/// the contents fail check() (`fault`, when given, names the check). `out` is untouched on
/// error; on success its points past `count` are zero.
Status deserialise(const std::uint8_t (&in)[kThermalRecordSize], ThermalRecord& out,
                   ThermalFault* fault = nullptr);

/// The model fitted to `record`'s points (Tref as `reference_c`, orders up to `max_order`),
/// with `record.model` set to it on success; the fit's status (kOk, or fit_thermal_model's
/// errors), `record` untouched on error.
Status refit(ThermalRecord& record, double reference_c, OrderCriterion criterion,
             int max_order = kMaxThermalOrder);

/// The refit every stored model gets (single_point_model, extend, without): held-out PRESS
/// from four points up; two and three points by BIC with orders up to 1 (held-out's
/// small-sample penalty needs order + 3 points). kInvalidThermalModel when the result would
/// fail check(); `record` untouched on error.
Status refit_stored(ThermalRecord& record, double reference_c);

/// Temperatures closer than this are one calibration temperature: a new calibration replaces
/// the point it is this close to rather than adding one.
constexpr float kThermalSameTemperatureC = 1.0f;

/// A model of one calibration: order 0 (its values at every temperature), Tref
/// `reference_c`, [Tmin, Tmax] its one temperature; extend() adds others. The fit's status
/// (kInvalidThermalModel when the result would fail check()); `out` untouched on error.
Status single_point_model(const ThermalRecordPoint& point, double reference_c, ThermalRecord& out);

/// Adds `point` to `record` and refits (Tref kept): it replaces the point within
/// kThermalSameTemperatureC of it, or is appended, or, with every slot used, replaces the
/// point nearest in temperature. The orders: held-out PRESS from four points up; with two,
/// where leaving one out cannot judge a slope, BIC. The refit's status; `record` untouched
/// on error, and kInvalidThermalModel when the result would fail check().
Status extend(ThermalRecord& record, const ThermalRecordPoint& point);

/// True when `record` holds a point equal to `point` in every field (bit for bit as stored:
/// the point a calibration record gives is found again after a reboot).
bool holds(const ThermalRecord& record, const ThermalRecordPoint& point);

/// `record` as a point of a thermal model: the middle of its temperature range, its
/// parameters, its sigmas floored at 1e-3 (a noise-free fit can report 0; the weights need
/// them > 0). False, `out` untouched, when it carries no temperature range.
bool point_of(const CalibrationRecord& record, ThermalRecordPoint& out);

/// A CRC-32 of `point` as stored (bit for bit): equal points have equal digests, so a store
/// that keeps only digests can tell whether a calibration is one of its points.
std::uint32_t point_digest(const ThermalRecordPoint& point);

/// True when `record` is one of the model's points: point_of() gives a point it holds.
bool holds(const ThermalRecord& model, const CalibrationRecord& record);

/// Takes the point equal to `point` out of `record` and refits as extend() does. kBadState
/// when `record` does not hold it; kTooFewPoses when it is the only point (no model is left:
/// the caller erases); the refit's status otherwise. `record` untouched on error.
Status without(ThermalRecord& record, const ThermalRecordPoint& point);

// The same changes with the fit apart, for a refit in steps (ThermalStore::begin_refit):
// what extend() and without() do to the points, and the fit refit_stored() runs on them.

/// extend()'s change to the points, without the refit (the model is then stale).
/// kInvalidThermalModel for a record without points or with too many; `record` untouched
/// on error.
Status place(ThermalRecord& record, const ThermalRecordPoint& point);

/// without()'s change to the points, without the refit; its kBadState and kTooFewPoses.
/// `record` untouched on error.
Status remove(ThermalRecord& record, const ThermalRecordPoint& point);

/// refit_stored()'s fit of `count` points: the criterion and orders it picks by the count.
ThermalFitConfig<double> stored_fit_config(std::size_t count, double reference_c);

/// A stored point as the fit takes it (refit()'s conversion).
ThermalPoint<double> fit_point(const ThermalRecordPoint& point);

/// Point `i` of a record's bytes (serialise()'s layout); no check of the bytes.
ThermalRecordPoint point_in(const std::uint8_t (&bytes)[kThermalRecordSize], std::size_t i);
/// The temperature of point `i` of a record's bytes, as fit_point() gives it.
double temperature_in(const std::uint8_t (&bytes)[kThermalRecordSize], std::size_t i);
/// Writes one parameter's order and coefficients into a record's bytes (the CRC goes stale).
void put_parameter(std::uint8_t (&bytes)[kThermalRecordSize], int parameter, int order,
                   const double (&coefficient)[kMaxThermalOrder + 1]);
/// Writes the model's reference, range and point count into a record's bytes (the CRC goes
/// stale).
void put_range(std::uint8_t (&bytes)[kThermalRecordSize], double reference_c, double min_c,
               double max_c, std::uint8_t points);
/// serialise() without the CRC (bytes composed in RAM for a fit; seal() adds it).
void serialise_fields(const ThermalRecord& record, std::uint8_t (&out)[kThermalRecordSize]);
/// The point count of a record's bytes.
std::uint8_t count_in(const std::uint8_t (&bytes)[kThermalRecordSize]);
/// The model's reference temperature in a record's bytes.
double reference_in(const std::uint8_t (&bytes)[kThermalRecordSize]);
/// The write counter of a record's bytes.
std::uint32_t counter_in(const std::uint8_t (&bytes)[kThermalRecordSize]);
/// Points of a record's bytes equal to `point` in every field (holds()'s comparison).
std::size_t matches_in(const std::uint8_t (&bytes)[kThermalRecordSize],
                       const ThermalRecordPoint& point);
/// place() on a record's bytes (the model goes stale, the CRC too); its statuses.
Status place_in(std::uint8_t (&bytes)[kThermalRecordSize], const ThermalRecordPoint& point);
/// remove() on a record's bytes (the model goes stale, the CRC too); its statuses.
Status remove_in(std::uint8_t (&bytes)[kThermalRecordSize], const ThermalRecordPoint& point);
/// Sets the write counter of a record's bytes and their CRC.
void seal(std::uint8_t (&bytes)[kThermalRecordSize], std::uint32_t write_counter);
/// The fields of a record's bytes with no header or CRC check (bytes composed in RAM, not
/// read from a medium), checked by check(): kInvalidThermalModel when they fail it. `out`
/// untouched on error.
Status decode_fields(const std::uint8_t (&bytes)[kThermalRecordSize], ThermalRecord& out);

}  // namespace psocal::firmware
