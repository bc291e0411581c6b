// Status codes returned by every fallible psocal operation.
//
// psocal never throws and never aborts on bad input: each failure is a named value the caller
// sees. Codes are stable (they travel in CAN acknowledgements), so new ones are only appended.
#pragma once

#include <cstdint>

namespace psocal {

enum class Status : std::uint8_t {
  kOk = 0,                    ///< Success.
  kTooFewPoses = 1,           ///< Fewer static poses than the parameters being solved for.
  kDegeneratePoses = 2,       ///< Poses too alike (or coplanar) to observe every parameter.
  kNonFiniteInput = 3,        ///< A count, scale or configuration value is NaN or infinite.
  kZeroNorm = 4,              ///< A pose, gravity or scale of zero magnitude.
  kUnstableCoefficients = 5,  ///< PSO coefficients break 0 < w < 1 and c1 + c2 < 2w + 2.
  kInvalidArgument = 6,       ///< A configuration value out of its documented range.
  kSingularModel = 7,         ///< A scale matrix that cannot be inverted.
  kNotConverged = 8,          ///< Iteration budget spent before the stop criterion was met.
  kDiverged = 9,              ///< The iteration left the finite numbers or ran away.
  kSingularJacobian = 10,     ///< The linear system of a Newton step has no usable solution.
  kBusy = 11,                 ///< An operation is already running.
  kBadState = 12,             ///< The operation is not allowed in the current state.
  kCapacityExceeded = 13,     ///< A fixed-capacity container is full.
  kTimeout = 14,              ///< A deadline passed (a pose or a calibration took too long).
  kQualityFailed = 15,        ///< A calibration was solved but failed its quality checks.
  kStorageFailed = 16,        ///< A record could not be written or did not read back intact.
  kCorruptRecord = 17,        ///< Stored bytes failed their magic, version, length or CRC check.
  // Closed form of the modulus cost (core/include/psocal/closed_form.hpp).
  kPNotPositiveDefinite = 18,    ///< The algebraic fit's P = K^T K / d is not positive definite.
  kScaleNotPositive = 19,        ///< The algebraic fit's s = 1 + q^T P^-1 q is not positive.
  kTooFewIndependentPoses = 20,  ///< Fewer than nine independent poses in the algebraic fit.
  // Temperature work (issue 15); the number is provisional until merged.
  kUnsupportedRecordVersion = 21,  ///< A stored record of a layout version this build cannot
                                   ///< read (written by newer firmware); left as it is.
  // Thermal model storage (issue 15, thermfw); the number is provisional until merged.
  kInvalidThermalModel = 22,  ///< A thermal model whose contents fail their checks (a count,
                              ///< an order, a range or a value out of bounds); see
                              ///< firmware/thermal_record.hpp for the named fault.
};

/// Name of a status code ("ok", "too_few_poses", ...); never null.
constexpr const char* to_string(Status status) {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kTooFewPoses: return "too_few_poses";
    case Status::kDegeneratePoses: return "degenerate_poses";
    case Status::kNonFiniteInput: return "non_finite_input";
    case Status::kZeroNorm: return "zero_norm";
    case Status::kUnstableCoefficients: return "unstable_coefficients";
    case Status::kInvalidArgument: return "invalid_argument";
    case Status::kSingularModel: return "singular_model";
    case Status::kNotConverged: return "not_converged";
    case Status::kDiverged: return "diverged";
    case Status::kSingularJacobian: return "singular_jacobian";
    case Status::kBusy: return "busy";
    case Status::kBadState: return "bad_state";
    case Status::kCapacityExceeded: return "capacity_exceeded";
    case Status::kTimeout: return "timeout";
    case Status::kQualityFailed: return "quality_failed";
    case Status::kStorageFailed: return "storage_failed";
    case Status::kCorruptRecord: return "corrupt_record";
    case Status::kPNotPositiveDefinite: return "p_not_positive_definite";
    case Status::kScaleNotPositive: return "s_not_positive";
    case Status::kTooFewIndependentPoses: return "too_few_independent_poses";
    case Status::kUnsupportedRecordVersion: return "unsupported_record_version";
    case Status::kInvalidThermalModel: return "invalid_thermal_model";
  }
  return "unknown";
}

}  // namespace psocal
