// Test vectors for the DBC check: encodes a fixed, varied set of frames of every type with
// the codec and prints one JSON line per frame, with the physical value every DBC signal
// must decode to. dbc-check/check.mjs decodes the bytes with an independent DBC decoder
// and compares, so the codec and dbc/psocal.dbc are held to the same layout.
//
// Expected values are the physical inputs (before the codec's rounding), or, where an input
// is clamped, the limit written out; the checker allows half a scaling step.
#include "psocal/protocol/codec.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

namespace {

using namespace psocal::protocol;
using nlohmann::json;

constexpr std::uint8_t kNode = 0;  // The DBC describes node 0.

const char* const kOpcodeNames[] = {
    "",       "start_calibration", "abort",         "status_request", "read_parameters", "commit",
    "revert", "factory_reset",     "auth_challenge"};
const char* const kAckCodeNames[] = {"ok",
                                     "busy",
                                     "bad_state",
                                     "bad_argument",
                                     "not_authorised",
                                     "unknown_command",
                                     "bad_length",
                                     "rate_limited",
                                     "storage_error",
                                     "no_calibration",
                                     "entropy_unavailable",
                                     "stale"};
const char* const kUnitStateNames[] = {
    "boot", "idle", "collecting", "solving", "awaiting_commit", "storing", "fault"};
const char* const kItemNames[] = {"Ka11", "Ka12", "Ka13", "Ka22",    "Ka23",       "Ka33",
                                  "Dax",  "Day",  "Daz",  "quality", "certificate"};
const char* const kFlagNames[] = {"calibration_valid", "suspect", "unlocked", "candidate_ready",
                                  "result_pending"};

/// One vector: the frame and what each signal of its DBC message means.
struct Vector {
  std::string message;
  Frame frame;
  json expect = json::object();  ///< Signal -> physical value.
  json labels = json::object();  ///< Signal -> value-table label, for enumerations.
};

json to_json(const Vector& v) {
  json data = json::array();
  for (unsigned i = 0; i < v.frame.length; ++i) data.push_back(v.frame.data[i]);
  return json{{"message", v.message}, {"id", v.frame.id},   {"dlc", v.frame.length},
              {"data", data},         {"expect", v.expect}, {"labels", v.labels}};
}

void add_flags(Vector& v, std::uint8_t flags) {
  for (unsigned bit = 0; bit < 5; ++bit) {
    v.expect[std::string("flag_") + kFlagNames[bit]] = (flags >> bit) & 1u;
  }
}

Vector pulse(std::int32_t x, std::int32_t y, std::int32_t z, std::uint16_t sequence,
             std::int32_t x_seen, std::int32_t y_seen, std::int32_t z_seen,
             std::uint16_t sequence_seen) {
  PulseFrame m;
  m.counts[0] = x;
  m.counts[1] = y;
  m.counts[2] = z;
  m.sequence = sequence;
  Vector v{"psocal_pulse", encode(m, kNode)};
  v.expect = {{"x_counts", x_seen},
              {"y_counts", y_seen},
              {"z_counts", z_seen},
              {"sequence", sequence_seen}};
  return v;
}

Vector pulse(std::int32_t x, std::int32_t y, std::int32_t z, std::uint16_t sequence) {
  return pulse(x, y, z, sequence, x, y, z, sequence);
}

Vector command(Opcode opcode, std::uint8_t tag, std::vector<std::uint8_t> args) {
  CommandFrame m;
  m.opcode = opcode;
  m.tag = tag;
  for (unsigned i = 0; i < args.size() && i < 6; ++i) m.arg[i] = args[i];
  Vector v{"psocal_command", encode(m, kNode)};
  v.expect = {{"opcode", static_cast<int>(opcode)}, {"tag", tag}};
  for (unsigned i = 0; i < 6; ++i) v.expect["arg" + std::to_string(i)] = m.arg[i];
  v.labels["opcode"] = kOpcodeNames[static_cast<int>(opcode)];
  return v;
}

Vector ack(std::uint8_t opcode, std::uint8_t tag, AckCode code, std::uint32_t detail) {
  AckFrame m;
  m.opcode = static_cast<Opcode>(opcode);
  m.tag = tag;
  m.code = code;
  m.detail = detail;
  Vector v{"psocal_ack", encode(m, kNode)};
  v.expect = {
      {"opcode", opcode}, {"tag", tag}, {"code", static_cast<int>(code)}, {"detail", detail}};
  if (opcode >= 1 && opcode <= 8) v.labels["opcode"] = kOpcodeNames[opcode];
  v.labels["code"] = kAckCodeNames[static_cast<int>(code)];
  return v;
}

/// An auth challenge or response: a tag and seven bytes, split low 4 / high 3 in the DBC.
Vector tagged(bool challenge, std::uint8_t tag, std::vector<std::uint8_t> bytes) {
  std::uint8_t seven[7] = {};
  for (unsigned i = 0; i < bytes.size() && i < 7; ++i) seven[i] = bytes[i];
  Frame f;
  if (challenge) {
    AuthChallengeFrame m;
    m.tag = tag;
    for (unsigned i = 0; i < 7; ++i) m.challenge[i] = seven[i];
    f = encode(m, kNode);
  } else {
    AuthResponseFrame m;
    m.tag = tag;
    for (unsigned i = 0; i < 7; ++i) m.mac[i] = seven[i];
    f = encode(m, kNode);
  }
  Vector v{challenge ? "psocal_auth_challenge" : "psocal_auth_response", f};
  std::uint64_t low = 0, high = 0;
  for (unsigned i = 0; i < 4; ++i) low |= std::uint64_t{seven[i]} << (8 * i);
  for (unsigned i = 0; i < 3; ++i) high |= std::uint64_t{seven[4 + i]} << (8 * i);
  const std::string name = challenge ? "challenge" : "mac";
  v.expect = {{"tag", tag}, {name + "_low", low}, {name + "_high", high}};
  return v;
}

Vector status(UnitState state, std::uint8_t seen, std::uint8_t accepted, std::uint8_t next,
              std::uint8_t progress, std::uint8_t error, std::uint8_t flags, std::uint8_t counter,
              std::uint8_t progress_seen) {
  StatusFrame m;
  m.state = state;
  m.poses_seen = seen;
  m.poses_accepted = accepted;
  m.next_pose = next;
  m.progress = progress;
  m.last_error = error;
  m.flags = flags;
  m.counter = counter;
  Vector v{"psocal_status", encode(m, kNode)};
  v.expect = {{"state", static_cast<int>(state)},
              {"poses_seen", seen},
              {"poses_accepted", accepted},
              {"next_pose", next},
              {"progress", progress_seen},
              {"last_error", error},
              {"counter", counter}};
  add_flags(v, flags);
  v.labels["state"] = kUnitStateNames[static_cast<int>(state)];
  if (next == 0xFF) v.labels["next_pose"] = "none";
  return v;
}

Vector heartbeat(UnitState state, std::uint8_t flags, std::uint32_t uptime,
                 std::uint16_t record_counter) {
  HeartbeatFrame m;
  m.state = state;
  m.flags = flags;
  m.uptime_s = uptime;
  m.record_counter = record_counter;
  Vector v{"psocal_heartbeat", encode(m, kNode)};
  v.expect = {
      {"state", static_cast<int>(state)}, {"uptime", uptime}, {"record_counter", record_counter}};
  add_flags(v, flags);
  v.labels["state"] = kUnitStateNames[static_cast<int>(state)];
  return v;
}

Vector result(ResultItem item, double value, double sigma, double value_seen, double sigma_seen) {
  ResultFrame m;
  m.item = item;
  m.value = value;
  m.sigma = sigma;
  const auto index = static_cast<unsigned>(item);
  const std::string name = kItemNames[index];
  Vector v{"psocal_result_" + name, encode(m, kNode)};
  v.expect = {{"item", index}, {name, value_seen}, {name + "_sigma", sigma_seen}};
  v.labels["item"] = name;
  return v;
}

Vector result(ResultItem item, double value, double sigma) {
  return result(item, value, sigma, value, sigma);
}

Vector quality(double residual_ug, std::uint8_t verdict, std::uint8_t poses) {
  ResultFrame m;
  m.item = ResultItem::kQuality;
  m.value = residual_ug;
  m.verdict = verdict;
  m.poses = poses;
  Vector v{"psocal_result_quality", encode(m, kNode)};
  v.expect = {{"item", 9}, {"residual_rms", residual_ug}, {"verdict", verdict}, {"poses", poses}};
  v.labels["item"] = "quality";
  if (verdict == 0) v.labels["verdict"] = "pass";
  return v;
}

Vector certificate(double region, double gap, std::uint8_t flags, std::uint16_t rejected,
                   double region_seen, double gap_seen) {
  ResultFrame m;
  m.item = ResultItem::kCertificate;
  m.region_sigma = region;
  m.relative_gap = gap;
  m.certificate_flags = flags;
  m.rejected_poses = rejected;
  Vector v{"psocal_result_certificate", encode(m, kNode)};
  v.expect = {{"item", 10},
              {"region_sigma", region_seen},
              {"relative_gap", gap_seen},
              {"certified", flags & 1u},
              {"swarm_ran", (flags >> 1) & 1u},
              {"robust_fit", (flags >> 2) & 1u},
              {"rejected_beyond_16", (flags >> 3) & 1u},
              {"ambiguous", (flags >> 4) & 1u},
              {"certificate_known", (flags >> 7) & 1u},
              {"rejected_poses", rejected}};
  v.labels["item"] = "certificate";
  return v;
}

Vector force(double fx, double fy, double fz, std::uint16_t sequence, double fx_seen,
             double fy_seen, double fz_seen) {
  ForceFrame m;
  m.f[0] = fx;
  m.f[1] = fy;
  m.f[2] = fz;
  m.sequence = sequence;
  Vector v{"psocal_force", encode(m, kNode)};
  v.expect = {{"fx", fx_seen}, {"fy", fy_seen}, {"fz", fz_seen}, {"sequence", sequence}};
  return v;
}

Vector force(double fx, double fy, double fz, std::uint16_t sequence) {
  return force(fx, fy, fz, sequence, fx, fy, fz);
}

/// A temperature frame; `t_seen` and `min_seen` are what clamping leaves of t and range_min.
Vector temperature(double t, double range_min, double range_max, TemperatureState state,
                   std::uint8_t flags, double t_seen, double min_seen) {
  TemperatureFrame m;
  m.temperature_c = t;
  m.range_min_c = range_min;
  m.range_max_c = range_max;
  m.state = state;
  m.flags = flags;
  Vector v{"psocal_temperature", encode(m, kNode)};
  const auto raw_state = static_cast<std::uint8_t>(state);
  v.expect = {{"temperature", t_seen},
              {"range_min", min_seen},
              {"range_max", range_max},
              {"state", raw_state},
              {"range_known", flags & kTemperatureRangeKnown ? 1 : 0},
              {"outside_range", flags & kTemperatureOutsideRange ? 1 : 0},
              {"model_applied", flags & kTemperatureModelApplied ? 1 : 0},
              {"model_aside", flags & kTemperatureModelAside ? 1 : 0}};
  v.labels = {{"state", to_string(state)}};
  return v;
}

Vector temperature(double t, double range_min, double range_max, TemperatureState state,
                   std::uint8_t flags) {
  return temperature(t, range_min, range_max, state, flags, t, range_min);
}

/// A thermal model frame; `min_seen` is what clamping leaves of min_c.
Vector thermal_model(double min_c, double max_c, std::uint8_t points, ModelChange change,
                     const std::uint8_t (&order)[9], bool record_kept, double min_seen) {
  ThermalModelFrame m;
  m.min_c = min_c;
  m.max_c = max_c;
  m.points = points;
  m.change = change;
  for (int p = 0; p < 9; ++p) m.order[p] = order[p];
  m.record_kept = record_kept;
  Vector v{"psocal_thermal_model", encode(m, kNode)};
  v.expect = {{"range_min", min_seen},  {"range_max", max_c},
              {"points", points},       {"change", static_cast<int>(change)},
              {"order_Ka11", order[0]}, {"order_Ka12", order[1]},
              {"order_Ka13", order[2]}, {"order_Ka22", order[3]},
              {"order_Ka23", order[4]}, {"order_Ka33", order[5]},
              {"order_Dax", order[6]},  {"order_Day", order[7]},
              {"order_Daz", order[8]},  {"record_kept", record_kept ? 1 : 0}};
  v.labels = {{"change", to_string(change)}};
  return v;
}

std::vector<Vector> all_vectors() {
  std::vector<Vector> v;
  // Pulse: zero, the 18-bit limits, small signed values, a mixed case, clamping and wrap.
  v.push_back(pulse(0, 0, 0, 0));
  v.push_back(pulse(131071, -131072, -1, 1023));
  v.push_back(pulse(-1, 1, -131072, 1));
  v.push_back(pulse(12345, -54321, 100000, 517));
  v.push_back(pulse(-98765, 65536, -2, 256));
  v.push_back(pulse(200000, -200000, 7, 1030, 131071, -131072, 7, 6));

  // Command: every opcode, varied tags and arguments.
  v.push_back(command(Opcode::kStartCalibration, 0, {kStartAutoCommit}));
  v.push_back(command(Opcode::kStartCalibration, 1, {0}));
  v.push_back(command(Opcode::kAbort, 2, {}));
  v.push_back(command(Opcode::kStatusRequest, 127, {}));
  v.push_back(command(Opcode::kReadParameters, 128, {}));
  v.push_back(command(Opcode::kCommit, 200, {}));
  v.push_back(command(Opcode::kRevert, 254, {}));
  v.push_back(command(Opcode::kFactoryReset, 255, {}));
  v.push_back(command(Opcode::kAuthChallenge, 17, {static_cast<std::uint8_t>(Opcode::kCommit)}));
  v.push_back(command(Opcode::kAuthChallenge, 18, {1, 1, 0xDE, 0x00, 0x7F, 0xFF}));

  // Auth challenge and response: zero, all ones, and mixed bytes on both sides of the split.
  v.push_back(tagged(true, 0, {}));
  v.push_back(tagged(true, 255, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}));
  v.push_back(tagged(true, 17, {0x01, 0x23, 0x45, 0x67, 0x89, 0xAB, 0xCD}));
  v.push_back(tagged(false, 0, {}));
  v.push_back(tagged(false, 255, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}));
  v.push_back(tagged(false, 90, {0xDE, 0xAD, 0x00, 0x7F, 0x80, 0xFF, 0x01}));

  // Ack: every code, detail extremes, an unknown opcode echoed raw.
  v.push_back(ack(1, 0, AckCode::kOk, 0));
  v.push_back(ack(1, 1, AckCode::kBusy, 0));
  v.push_back(ack(5, 2, AckCode::kBadState, 3));
  v.push_back(ack(1, 3, AckCode::kBadArgument, 0x7FFFFFFF));
  v.push_back(ack(7, 4, AckCode::kNotAuthorised, 0));
  v.push_back(ack(0xC3, 5, AckCode::kUnknownCommand, 0));
  v.push_back(ack(9, 6, AckCode::kBadLength, 0x80000000u));
  v.push_back(ack(8, 7, AckCode::kRateLimited, 1));
  v.push_back(ack(5, 8, AckCode::kStorageError, 0xFFFFFFFFu));
  v.push_back(ack(6, 9, AckCode::kNoCalibration, 12));
  v.push_back(ack(8, 10, AckCode::kEntropyUnavailable, 0));
  v.push_back(ack(5, 11, AckCode::kStale, 0));
  v.push_back(ack(8, 250, AckCode::kOk, 0xDEADBEEFu));

  // Status: every state, every flag alone and together, counter and progress extremes.
  v.push_back(status(UnitState::kBoot, 0, 0, 0xFF, 0, 0, 0, 0, 0));
  v.push_back(status(UnitState::kIdle, 0, 0, 0xFF, 0, 0, kFlagCalibrationValid, 1, 0));
  v.push_back(status(UnitState::kCollecting, 7, 5, 5, 41, 0, kFlagSuspect, 2, 41));
  v.push_back(status(UnitState::kSolving, 12, 12, 0xFF, 90, 0, kFlagUnlocked, 127, 90));
  v.push_back(status(UnitState::kAwaitingCommit, 13, 12, 0xFF, 100, 0,
                     kFlagCandidateReady | kFlagResultPending, 128, 100));
  v.push_back(status(UnitState::kStoring, 255, 255, 11, 100, 0, kFlagResultPending, 254, 100));
  v.push_back(status(UnitState::kFault, 3, 2, 0, 150, 200, 0x1F, 255, 100));

  // Heartbeat.
  v.push_back(heartbeat(UnitState::kIdle, 0, 0, 0));
  v.push_back(heartbeat(UnitState::kIdle, kFlagCalibrationValid, 3600, 17));
  v.push_back(heartbeat(UnitState::kBoot, kFlagSuspect | kFlagUnlocked, 1, 65535));
  v.push_back(heartbeat(UnitState::kFault, 0x1F, 0xFFFFFFFFu, 0x8000));
  v.push_back(heartbeat(UnitState::kAwaitingCommit, kFlagResultPending, 86400u * 365u, 4242));

  // Result: every item with a realistic value (the seed paper's Table 2 sensor), a
  // negative one, and the extremes of each scaling, including clamping.
  v.push_back(result(ResultItem::kKa11, 563920.0, 12.345));
  v.push_back(result(ResultItem::kKa11, 21474836.47, 16777.215));
  v.push_back(result(ResultItem::kKa11, 3e7, 2e4, 21474836.47, 16777.215));
  v.push_back(result(ResultItem::kKa12, -235.75, 0.5));
  v.push_back(result(ResultItem::kKa12, -2147483.648, 0.0));
  v.push_back(result(ResultItem::kKa13, -692.853, 1.234));
  v.push_back(result(ResultItem::kKa13, 2147483.647, 0.001));
  v.push_back(result(ResultItem::kKa22, 566980.12, 9.876));
  v.push_back(result(ResultItem::kKa22, -21474836.48, 0.0));
  v.push_back(result(ResultItem::kKa23, -267.72, 0.789));
  v.push_back(result(ResultItem::kKa23, -1e9, -1.0, -2147483.648, 0.0));
  v.push_back(result(ResultItem::kKa33, 567790.0, 11.1));
  v.push_back(result(ResultItem::kDax, -3083.2, 4.321));
  v.push_back(result(ResultItem::kDay, 11723.0, 3.9));
  v.push_back(result(ResultItem::kDaz, 6015.5, 4.05));
  v.push_back(result(ResultItem::kDaz, -0.01, 8388.608));
  v.push_back(quality(123.45, 0, 12));
  v.push_back(quality(2500.0, 0x01, 24));
  v.push_back(quality(0.0, 0x0F, 9));
  v.push_back(quality(21474836.47, 0x04, 255));
  v.push_back(quality(-1.23, 0x02, 32));
  // Certificate: certified, uncertified after the swarm, robust with rejections, saturation.
  v.push_back(certificate(0.42, 4e-6, kCertified | kCertificateKnown, 0, 0.42, 4e-6));
  v.push_back(certificate(3.5, 0.0123, kSwarmRan | kCertificateKnown, 0, 3.5, 0.0123));
  v.push_back(certificate(0.07, 1.2e-5, kCertified | kSwarmRan | kRobustFit | kCertificateKnown,
                          0x0104, 0.07, 1.2e-5));
  v.push_back(certificate(1e9, 2.0, kRobustFit | kRejectedBeyond16 | kCertificateKnown, 0x8000,
                          655.35, 0.065535));
  v.push_back(certificate(0.0, 0.0, 0, 0, 0.0, 0.0));
  v.push_back(certificate(0.3, 2e-6,
                          kCertified | kSwarmRan | kRobustFit | kAmbiguous | kCertificateKnown,
                          0x0040, 0.3, 2e-6));

  // Force: 1 g on each axis, both signs, the steps, the limits and clamping.
  v.push_back(force(0.0, 0.0, 1.0, 0));
  v.push_back(force(1.0, -1.0, 0.0, 1));
  v.push_back(force(0.7071, -0.5, -0.7071, 32768));
  v.push_back(force(0.0005, -0.0005, 0.001, 65535));
  v.push_back(force(16.3835, -16.384, 9.80665, 4660));
  v.push_back(force(20.0, -20.0, 0.25, 7, 16.3835, -16.384, 0.25));

  // Temperature: each state, both flags, negative values, the limits and clamping.
  v.push_back(temperature(25.0, -20.0, 60.0, TemperatureState::kOk, kTemperatureRangeKnown));
  v.push_back(temperature(-30.5, -20.0, 60.0, TemperatureState::kOk,
                          kTemperatureRangeKnown | kTemperatureOutsideRange));
  v.push_back(temperature(12.5, -20.0, 60.0, TemperatureState::kOk,
                          kTemperatureRangeKnown | kTemperatureModelApplied));
  v.push_back(
      temperature(-25.0, -20.0, 60.0, TemperatureState::kOk,
                  kTemperatureRangeKnown | kTemperatureOutsideRange | kTemperatureModelApplied));
  v.push_back(
      temperature(0.0, 20.0, 20.5, TemperatureState::kOk,
                  kTemperatureRangeKnown | kTemperatureOutsideRange | kTemperatureModelAside));
  v.push_back(temperature(0.0, 0.0, 0.0, TemperatureState::kUnavailable, 0));
  v.push_back(temperature(0.01, -0.01, 12.34, TemperatureState::kIoError, 0));
  v.push_back(temperature(327.67, -327.68, 0.0, TemperatureState::kOutOfRange, 0));
  v.push_back(temperature(500.0, -500.0, 100.0, TemperatureState::kOk, kTemperatureRangeKnown,
                          327.67, -327.68));
  v.push_back(
      thermal_model(0.0, 40.0, 4, ModelChange::kExtended, {1, 0, 0, 1, 0, 1, 0, 0, 0}, true, 0.0));
  v.push_back(thermal_model(-20.0, 60.0, 8, ModelChange::kRefitted, {3, 2, 1, 0, 3, 2, 1, 0, 3},
                            false, -20.0));
  v.push_back(
      thermal_model(0.0, 0.0, 0, ModelChange::kErased, {0, 0, 0, 0, 0, 0, 0, 0, 0}, false, 0.0));
  v.push_back(thermal_model(24.5, 24.5, 1, ModelChange::kCreated, {0, 0, 0, 0, 0, 0, 0, 0, 0},
                            false, 24.5));
  v.push_back(thermal_model(-5.25, 25.0, 2, ModelChange::kReverted, {1, 0, 0, 1, 0, 1, 1, 0, 0},
                            false, -5.25));
  v.push_back(thermal_model(-400.0, 327.67, 15, ModelChange::kRefitted, {3, 3, 3, 3, 3, 3, 3, 3, 3},
                            false, -327.68));
  return v;
}

}  // namespace

/// Prints every vector as one JSON line on stdout, addressed to node argv[1] (default 0: the
/// payloads do not depend on the node, only the identifiers' low four bits do).
int main(int argc, char** argv) {
  const unsigned long node = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 0;
  if (node > kMaxNodeId) {
    std::cerr << "usage: psocal-dbc-vectors [NODE 0-15]\n";
    return 2;
  }
  for (Vector v : all_vectors()) {
    v.frame.id = (v.frame.id & ~0x0Fu) | static_cast<std::uint32_t>(node);
    std::cout << to_json(v).dump() << '\n';
  }
  return 0;
}
