// The psocal CAN protocol as plain data: one struct per frame type. The byte layout is in
// docs/can-protocol.md and dbc/psocal.dbc; codec.hpp converts between these and frames.
#pragma once

#include <cstddef>
#include <cstdint>

namespace psocal::protocol {

/// Highest node id; ids are 4 bits so one bus carries up to 16 units.
constexpr std::uint8_t kMaxNodeId = 15;

/// Frame functions; the 11-bit identifier is (function << 4) | node_id.
enum class Function : std::uint8_t {
  kPulse = 0x10,          ///< Front-end to unit: counts of one gate interval.
  kCommand = 0x20,        ///< Host to unit.
  kAck = 0x21,            ///< Unit to host: the answer to one command.
  kAuthChallenge = 0x22,  ///< Unit to host: a fresh challenge for one bound command.
  kAuthResponse = 0x23,   ///< Host to unit: the MAC that authorises (and runs) that command.
  kStatus = 0x30,         ///< Unit to host: periodic during a calibration.
  kHeartbeat = 0x31,      ///< Unit to host: periodic when idle.
  kResult = 0x40,         ///< Unit to host: one parameter of a result. The first of eleven
                          ///< functions: item i travels as function 0x40 + i (see ResultItem).
  kForce = 0x50,          ///< Unit to host: calibrated specific force (optional output).
  kTemperature = 0x60,    ///< Unit to host: the sensor's temperature and the calibration's
                          ///< temperature range, 1 Hz when the unit has a sensor.
  kThermalModel = 0x61,   ///< Unit to host: what a write changed in the stored thermal model,
                          ///< once, when the write ends.
};

// Names of the enumerations, one table each, for every log and tool that prints them:
// lower-case words joined by '_' (as in the JSON tools emit); "unknown" for an undefined value.

/// "pulse", "command", "ack", ...; "result" for the first result function only.
constexpr const char* to_string(Function function) {
  switch (function) {
    case Function::kPulse: return "pulse";
    case Function::kCommand: return "command";
    case Function::kAck: return "ack";
    case Function::kAuthChallenge: return "auth_challenge";
    case Function::kAuthResponse: return "auth_response";
    case Function::kStatus: return "status";
    case Function::kHeartbeat: return "heartbeat";
    case Function::kResult: return "result";
    case Function::kForce: return "force";
    case Function::kTemperature: return "temperature";
    case Function::kThermalModel: return "thermal_model";
  }
  return "unknown";
}

/// Counts of one gate interval, as the front-end sends them.
struct PulseFrame {
  std::int32_t counts[3] = {0, 0, 0};  ///< x, y, z; 18-bit signed on the wire.
  std::uint16_t sequence = 0;          ///< 10 bits on the wire; wraps at 1024.
};

enum class Opcode : std::uint8_t {
  kStartCalibration = 1,  ///< arg[0]: StartFlags. Auto-commit, or discarding a pending
                          ///< result, needs authorisation.
  kAbort = 2,             ///< Discarding a pending result or the power-up self-calibration
                          ///< needs authorisation.
  kStatusRequest = 3,
  kReadParameters = 4,  ///< The unit answers with the active calibration's result frames.
  kCommit = 5,          ///< Store the pending result (or the in-use candidate). Needs
                        ///< authorisation.
  kRevert = 6,          ///< Make the previous stored calibration active. Needs authorisation.
  kFactoryReset = 7,    ///< Erase stored calibrations. Needs authorisation.
  kAuthChallenge = 8,   ///< arg[0]: the opcode to authorise, arg[1..5]: its arg[0..4]. The
                        ///< unit answers with an AuthChallengeFrame, then the ack, whose
                        ///< detail is the record counter the command is bound to.
};

/// "start_calibration", "abort", ..., "auth_challenge".
constexpr const char* to_string(Opcode opcode) {
  switch (opcode) {
    case Opcode::kStartCalibration: return "start_calibration";
    case Opcode::kAbort: return "abort";
    case Opcode::kStatusRequest: return "status_request";
    case Opcode::kReadParameters: return "read_parameters";
    case Opcode::kCommit: return "commit";
    case Opcode::kRevert: return "revert";
    case Opcode::kFactoryReset: return "factory_reset";
    case Opcode::kAuthChallenge: return "auth_challenge";
  }
  return "unknown";
}

/// Flags of kStartCalibration.
enum StartFlags : std::uint8_t {
  kStartAutoCommit = 1u << 0,  ///< Commit a passing result without a kCommit.
};

struct CommandFrame {
  Opcode opcode = Opcode::kStatusRequest;
  std::uint8_t tag = 0;      ///< Echoed in the ack, to pair answers with requests.
  std::uint8_t arg[6] = {};  ///< Opcode-specific.
};

/// The answer to a command.
enum class AckCode : std::uint8_t {
  kOk = 0,
  kBusy = 1,                 ///< Another operation is running.
  kBadState = 2,             ///< Not allowed in the current state.
  kBadArgument = 3,          ///< An argument out of range.
  kNotAuthorised = 4,        ///< Needs the service interlock or a challenge-response first.
  kUnknownCommand = 5,       ///< Opcode not known.
  kBadLength = 6,            ///< Frame of the wrong length.
  kRateLimited = 7,          ///< Too many failed authorisations; wait.
  kStorageError = 8,         ///< The record could not be written or read back.
  kNoCalibration = 9,        ///< Nothing stored or pending to act on.
  kEntropyUnavailable = 10,  ///< No challenge: the entropy source is missing or failed.
  kStale = 11,               ///< What the response was bound to (result, records) changed since.
};

/// "ok", "busy", ..., "stale".
constexpr const char* to_string(AckCode code) {
  switch (code) {
    case AckCode::kOk: return "ok";
    case AckCode::kBusy: return "busy";
    case AckCode::kBadState: return "bad_state";
    case AckCode::kBadArgument: return "bad_argument";
    case AckCode::kNotAuthorised: return "not_authorised";
    case AckCode::kUnknownCommand: return "unknown_command";
    case AckCode::kBadLength: return "bad_length";
    case AckCode::kRateLimited: return "rate_limited";
    case AckCode::kStorageError: return "storage_error";
    case AckCode::kNoCalibration: return "no_calibration";
    case AckCode::kEntropyUnavailable: return "entropy_unavailable";
    case AckCode::kStale: return "stale";
  }
  return "unknown";
}

struct AckFrame {
  Opcode opcode = Opcode::kStatusRequest;  ///< The command answered (raw value if unknown; any
                                           ///< value decodes, for kUnknownCommand's sake).
  std::uint8_t tag = 0;
  AckCode code = AckCode::kOk;
  std::uint32_t detail = 0;  ///< kAuthChallenge: the challenge; otherwise a psocal::Status.
};

constexpr std::size_t kChallengeBytes = 7;  ///< Challenge bits: all that fit beside the tag.
constexpr std::size_t kResponseBytes = 7;   ///< HMAC-SHA-256 truncated to what fits.

/// A challenge for the command named in the kAuthChallenge that `tag` answers.
struct AuthChallengeFrame {
  std::uint8_t tag = 0;                          ///< The kAuthChallenge command's tag.
  std::uint8_t challenge[kChallengeBytes] = {};  ///< Fresh bytes from the entropy source.
};

/// The answer to a challenge: runs the command it was bound to; the ack carries that opcode.
struct AuthResponseFrame {
  std::uint8_t tag = 0;                   ///< Echoed in the ack.
  std::uint8_t mac[kResponseBytes] = {};  ///< First bytes of the MAC of the auth message.
};

/// Application state, as reported on the bus.
enum class UnitState : std::uint8_t {
  kBoot = 0,
  kIdle = 1,
  kCollecting = 2,
  kSolving = 3,
  kAwaitingCommit = 4,
  kStoring = 5,
  kFault = 6,
};

/// "boot", "idle", "collecting", "solving", "awaiting_commit", "storing", "fault".
constexpr const char* to_string(UnitState state) {
  switch (state) {
    case UnitState::kBoot: return "boot";
    case UnitState::kIdle: return "idle";
    case UnitState::kCollecting: return "collecting";
    case UnitState::kSolving: return "solving";
    case UnitState::kAwaitingCommit: return "awaiting_commit";
    case UnitState::kStoring: return "storing";
    case UnitState::kFault: return "fault";
  }
  return "unknown";
}

enum StatusFlags : std::uint8_t {
  kFlagCalibrationValid = 1u << 0,  ///< A stored calibration is active.
  kFlagSuspect = 1u << 1,           ///< The power-up self-check found | |f| - g | too large.
  kFlagUnlocked = 1u << 2,          ///< The service interlock is asserted: commands that
                                    ///< change the calibration run without a response.
  kFlagCandidateReady = 1u << 3,    ///< In-use mode has a candidate calibration.
  kFlagResultPending = 1u << 4,     ///< A validated result awaits kCommit.
};

/// Name of one StatusFlags bit ("calibration_valid", ..., "result_pending"); nullptr for a
/// bit the protocol does not define.
constexpr const char* to_string(StatusFlags flag) {
  switch (flag) {
    case kFlagCalibrationValid: return "calibration_valid";
    case kFlagSuspect: return "suspect";
    case kFlagUnlocked: return "unlocked";
    case kFlagCandidateReady: return "candidate_ready";
    case kFlagResultPending: return "result_pending";
  }
  return nullptr;
}

struct StatusFrame {
  UnitState state = UnitState::kBoot;
  std::uint8_t poses_seen = 0;      ///< Static intervals found this calibration.
  std::uint8_t poses_accepted = 0;  ///< Distinct poses held.
  std::uint8_t next_pose = 0xFF;    ///< Schedule pose asked for next; 0xFF for none.
  std::uint8_t progress = 0;        ///< 0..100 %; encoding clamps to 100, decoding refuses more.
  std::uint8_t last_error = 0;      ///< psocal::Status of the last failure, 0 for none.
  std::uint8_t flags = 0;           ///< StatusFlags.
  std::uint8_t counter = 0;         ///< Increments per status frame.
};

struct HeartbeatFrame {
  UnitState state = UnitState::kIdle;
  std::uint8_t flags = 0;  ///< StatusFlags.
  std::uint32_t uptime_s = 0;
  std::uint16_t record_counter = 0;  ///< Write counter of the active stored record (low 16 bits).
};

/// What one result frame carries. Each item has its own identifier, function kResult + item
/// (0x40..0x4A), and repeats the item in byte 0; there is no DBC multiplexing, so every CAN
/// tool decodes each frame without multiplexer support.
enum class ResultItem : std::uint8_t {
  kKa11 = 0,
  kKa12 = 1,
  kKa13 = 2,
  kKa22 = 3,
  kKa23 = 4,
  kKa33 = 5,  ///< Canonical Ka.
  kDax = 6,
  kDay = 7,
  kDaz = 8,           ///< Bias.
  kQuality = 9,       ///< Residual and verdict.
  kCertificate = 10,  ///< The certificate of global optimality and the robust fit's rejections.
};
constexpr std::uint8_t kResultItems = 11;

/// "Ka11", ..., "Daz", "quality", "certificate" (the DBC's spelling).
constexpr const char* to_string(ResultItem item) {
  switch (item) {
    case ResultItem::kKa11: return "Ka11";
    case ResultItem::kKa12: return "Ka12";
    case ResultItem::kKa13: return "Ka13";
    case ResultItem::kKa22: return "Ka22";
    case ResultItem::kKa23: return "Ka23";
    case ResultItem::kKa33: return "Ka33";
    case ResultItem::kDax: return "Dax";
    case ResultItem::kDay: return "Day";
    case ResultItem::kDaz: return "Daz";
    case ResultItem::kQuality: return "quality";
    case ResultItem::kCertificate: return "certificate";
  }
  return "unknown";
}

/// Bits of ResultFrame::certificate_flags (kCertificate only).
enum CertificateFlags : std::uint8_t {
  kCertified = 1u << 0,         ///< Every better calibration lies within certify_sigma.
  kSwarmRan = 1u << 1,          ///< The swarm searched (fallback, robust fit or paper's method).
  kRobustFit = 1u << 2,         ///< The outlier-robust fit produced the result.
  kRejectedBeyond16 = 1u << 3,  ///< A pose past the 16th was rejected (not in the mask).
  kAmbiguous = 1u << 4,         ///< Another set of poses left out explains them as well.
  kCertificateKnown = 1u << 7,  ///< The fields hold a certificate (a stored record has none).
};

struct ResultFrame {
  ResultItem item = ResultItem::kKa11;
  double value = 0;  ///< Ka: counts (per second) per g; Da: counts; kQuality: residual micro-g.
                     ///< On the wire: diagonal Ka 0.01, off-diagonal Ka 0.001, Da 0.01,
                     ///< residual 0.01 per step, int32.
  double sigma = 0;  ///< 1-sigma of value, >= 0; 0.001 per step, uint24 (not for kQuality).
  std::uint8_t verdict = 0;  ///< kQuality only: QualityFailure bits.
  std::uint8_t poses = 0;    ///< kQuality only: poses used.
  /// kCertificate only: half-width of the region every better calibration lies in, in 1-sigma;
  /// 0.01 per step, uint16, saturating.
  double region_sigma = 0;
  /// kCertificate only: (cost - lower bound) / cost; 1e-6 per step, uint16, saturating.
  double relative_gap = 0;
  std::uint8_t certificate_flags = 0;  ///< kCertificate only: CertificateFlags.
  std::uint16_t rejected_poses = 0;    ///< kCertificate only: bit j, pose j (0-15) rejected.
};

struct ForceFrame {
  double f[3] = {0, 0, 0};     ///< Specific force, g; 0.0005 g resolution, +-16 g.
  std::uint16_t sequence = 0;  ///< Sequence of the pulse frame it came from.
};

/// What the unit's temperature reading is: the HAL's TemperatureStatus on the bus, value for
/// value (the firmware checks the two agree at compile time).
enum class TemperatureState : std::uint8_t {
  kOk = 0,           ///< temperature_c holds the reading.
  kUnavailable = 1,  ///< The sensor is not there.
  kIoError = 2,      ///< The sensor failed the read.
  kOutOfRange = 3,   ///< The sensor read an implausible value.
};

/// "ok", "unavailable", "io_error", "out_of_range" (the DBC's value labels); "unknown" else.
constexpr const char* to_string(TemperatureState s) {
  switch (s) {
    case TemperatureState::kOk: return "ok";
    case TemperatureState::kUnavailable: return "unavailable";
    case TemperatureState::kIoError: return "io_error";
    case TemperatureState::kOutOfRange: return "out_of_range";
  }
  return "unknown";
}

/// Bits of TemperatureFrame::flags.
enum TemperatureFlags : std::uint8_t {
  kTemperatureRangeKnown = 1u << 0,    ///< range_min_c / range_max_c hold the active
                                       ///< calibration's temperature range.
  kTemperatureOutsideRange = 1u << 1,  ///< The reading lies outside that range.
  kTemperatureModelApplied = 1u << 2,  ///< The thermal model is applied (the range is its
                                       ///< Tmin/Tmax).
  kTemperatureModelAside = 1u << 3,    ///< A thermal model is stored but set aside: the active
                                       ///< record is none of its points and applies as it is.
};

struct TemperatureFrame {
  double temperature_c = 0;  ///< Degrees Celsius; 0.01 C per step, int16 (+-327.67 C).
  double range_min_c = 0;    ///< Lowest temperature of the active calibration; as above.
  double range_max_c = 0;    ///< Highest temperature of the active calibration; as above.
  TemperatureState state = TemperatureState::kOk;
  std::uint8_t flags = 0;  ///< TemperatureFlags; bits 4-7 reserved.
};

/// What a write did to the stored thermal model.
enum class ModelChange : std::uint8_t {
  kRefitted = 0,  ///< A calibration inside its range replaced or joined a point; refitted.
  kExtended = 1,  ///< A calibration beyond its range joined it: the range grew.
  kErased = 2,    ///< Erased (a factory reset, or a revert taking out its only point): no
                  ///< model; range, points and orders are 0.
  kCreated = 3,   ///< Written first: a commit with no model stored made one of the
                  ///< calibration it stored (and of the record it replaced).
  kReverted = 4,  ///< A revert took the reverted calibration out of it (and put the record
                  ///< made active again in); refitted.
};

/// "refitted", "extended", "erased", "created", "reverted" (the DBC's value labels);
/// "unknown" else.
constexpr const char* to_string(ModelChange c) {
  switch (c) {
    case ModelChange::kRefitted: return "refitted";
    case ModelChange::kExtended: return "extended";
    case ModelChange::kErased: return "erased";
    case ModelChange::kCreated: return "created";
    case ModelChange::kReverted: return "reverted";
  }
  return "unknown";
}

/// The stored thermal model after a write: its range, points and the order of each of the
/// nine parameters (Ka 11 12 13 22 23 33, Da x y z).
struct ThermalModelFrame {
  double min_c = 0;         ///< Lowest calibration temperature; 0.01 C per step, int16.
  double max_c = 0;         ///< Highest; as above.
  std::uint8_t points = 0;  ///< Calibrations fitted, 0..15 (4 bits).
  ModelChange change = ModelChange::kRefitted;
  std::uint8_t order[9] = {};  ///< 0..3 each (2 bits).
  bool record_kept = false;    ///< The calibration went into the model only (the factory record
                               ///< stays): a power-up self-calibration beyond the range.
};

}  // namespace psocal::protocol
