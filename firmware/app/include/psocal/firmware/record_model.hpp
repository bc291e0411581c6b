// Conversions between a stored CalibrationRecord and the core's models, packed and unpacked
// with calibration_record.hpp's ka_index().
#pragma once

#include "psocal/calibrator.hpp"
#include "psocal/firmware/calibration_record.hpp"
#include "psocal/firmware/temperature_monitor.hpp"
#include "psocal/model.hpp"
#include "psocal/quality.hpp"
#include "psocal/thermal_model.hpp"

namespace psocal::firmware {

static_assert(kThermalParameters == kRecordKaEntries + 3,
              "a thermal point's values are a record's Ka then Da");

/// The record of a calibration: its forward model, the quality report's sigmas, residual,
/// condition, verdict and pose count, and the temperatures its poses were collected over.
/// The write counter is left 0 (the store sets it).
template <typename Scalar>
CalibrationRecord record_of(const CalibrationResult<Scalar>& result,
                            const QualityReport<Scalar>& quality,
                            const TemperatureRange& temperatures);

/// The forward model a record stores (Ka upper triangular, zero below the diagonal).
template <typename Scalar>
ForwardModel<Scalar> forward_of(const CalibrationRecord& record);

/// The forward model of Ka's upper triangle and Da packed as a record packs them
/// (`values`[0..5] Ka, [6..8] Da), as a thermal model's points and evaluations hold them.
template <typename Scalar>
ForwardModel<Scalar> forward_of(const double (&values)[kThermalParameters]);

/// The inverse model (what is applied to counts) of `record`: kOk, or to_inverse()'s
/// kSingularModel or kNonFiniteInput; `out` is untouched on error.
template <typename Scalar>
Status inverse_of(const CalibrationRecord& record, InverseModel<Scalar>& out);

/// True when `record` describes the sensor `nominal` is the data sheet of: every deviation from
/// the data sheet within twice the swarm's search box (scale, cross-axis, bias).
template <typename Scalar>
bool within_nominal(const CalibrationRecord& record, const NominalSensor<Scalar>& nominal);

}  // namespace psocal::firmware
