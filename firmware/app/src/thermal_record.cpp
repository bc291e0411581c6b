#include "psocal/firmware/thermal_record.hpp"

#include "psocal/firmware/calibration_record.hpp"

#include "byte_layout.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace psocal::firmware {
namespace {

using namespace layout;

// Field offsets of the layout; the static_assert below keeps them and the size in step.
constexpr std::size_t kCountAt = 12, kModelPointsAt = 13, kOrderAt = 14;
constexpr std::size_t kReferenceAt = 24, kMinAt = 32, kMaxAt = 40, kCoefficientAt = 48;
constexpr std::size_t kParameters = kThermalParameters;
constexpr std::size_t kCoefficients = kParameters * (kMaxThermalOrder + 1);
constexpr std::size_t kPointsAt = kCoefficientAt + 8 * kCoefficients;
// A point: its temperature (4 bytes), its values (8 each), then their sigmas (4 each).
constexpr std::size_t kPointSigmaAt = 4 + 8 * kParameters;
constexpr std::size_t kPointSize = kPointSigmaAt + 4 * kParameters;
constexpr std::size_t kCrcAt = kPointsAt + kPointSize * kThermalRecordPoints;
static_assert(kOrderAt + kThermalParameters <= kReferenceAt, "orders overlap the reference");
static_assert(kCrcAt + 4 == kThermalRecordSize, "thermal layout and size disagree");
// Plausible temperatures, C: the HAL's plausible range, as a calibration record's.
constexpr double kMinTemperatureC = -80.0, kMaxTemperatureC = 200.0;
constexpr int kDiagonal[3] = {ka_index(0, 0), ka_index(1, 1), ka_index(2, 2)};

bool plausible(double t_c) { return t_c >= kMinTemperatureC && t_c <= kMaxTemperatureC; }

}  // namespace

const char* to_string(ThermalFault fault) {
  switch (fault) {
    case ThermalFault::kNone: return "none";
    case ThermalFault::kPointCount: return "point_count";
    case ThermalFault::kNonFinite: return "non_finite";
    case ThermalFault::kOrder: return "order";
    case ThermalFault::kAboveOrder: return "above_order";
    case ThermalFault::kTemperature: return "temperature";
    case ThermalFault::kRange: return "range";
    case ThermalFault::kSigma: return "sigma";
    case ThermalFault::kScale: return "scale";
  }
  return "unknown";
}

ThermalFault check(const ThermalRecord& r) {
  const ThermalModel<double>& m = r.model;
  if (r.count == 0 || r.count > kThermalRecordPoints || m.points != r.count) {
    return ThermalFault::kPointCount;
  }
  bool finite = std::isfinite(m.reference_c) && std::isfinite(m.min_c) && std::isfinite(m.max_c);
  for (int p = 0; p < kThermalParameters; ++p) {
    for (int k = 0; k <= kMaxThermalOrder; ++k)
      finite = finite && std::isfinite(m.coefficient[p][k]);
  }
  for (std::size_t i = 0; i < r.count; ++i) {
    finite = finite && std::isfinite(r.points[i].temperature_c);
    for (int p = 0; p < kThermalParameters; ++p) {
      finite = finite && std::isfinite(r.points[i].value[p]) && std::isfinite(r.points[i].sigma[p]);
    }
  }
  if (!finite) return ThermalFault::kNonFinite;
  for (int p = 0; p < kThermalParameters; ++p) {
    if (m.order[p] > kMaxThermalOrder) return ThermalFault::kOrder;
    for (int k = m.order[p] + 1; k <= kMaxThermalOrder; ++k) {
      if (m.coefficient[p][k] != 0.0) return ThermalFault::kAboveOrder;
    }
  }
  if (!plausible(m.reference_c) || !plausible(m.min_c) || !plausible(m.max_c)) {
    return ThermalFault::kTemperature;
  }
  double lowest = r.points[0].temperature_c, highest = lowest;
  for (std::size_t i = 0; i < r.count; ++i) {
    const double t = r.points[i].temperature_c;
    if (!plausible(t)) return ThermalFault::kTemperature;
    lowest = std::min(lowest, t);
    highest = std::max(highest, t);
    for (int p = 0; p < kThermalParameters; ++p) {
      if (!(r.points[i].sigma[p] > 0.0f)) return ThermalFault::kSigma;
    }
  }
  if (m.min_c != lowest || m.max_c != highest) return ThermalFault::kRange;
  for (int d : kDiagonal) {
    if (!(m.coefficient[d][0] > 0.0)) return ThermalFault::kScale;
    for (std::size_t i = 0; i < r.count; ++i) {
      if (!(r.points[i].value[d] > 0.0)) return ThermalFault::kScale;
    }
  }
  return ThermalFault::kNone;
}

namespace {

// A point as stored: its temperature, then its parameters (double), then their sigmas.
void put_point(std::uint8_t* q, const ThermalRecordPoint& point) {
  put_f32(q, point.temperature_c);
  for (int p = 0; p < kThermalParameters; ++p) {
    put_f64(q + 4 + 8 * static_cast<std::size_t>(p), point.value[p]);
    put_f32(q + kPointSigmaAt + 4 * static_cast<std::size_t>(p), point.sigma[p]);
  }
}

void get_point(const std::uint8_t* q, ThermalRecordPoint& point) {
  point.temperature_c = get_f32(q);
  for (int p = 0; p < kThermalParameters; ++p) {
    point.value[p] = get_f64(q + 4 + 8 * static_cast<std::size_t>(p));
    point.sigma[p] = get_f32(q + kPointSigmaAt + 4 * static_cast<std::size_t>(p));
  }
}

}  // namespace

void serialise(const ThermalRecord& r, std::uint8_t (&out)[kThermalRecordSize]) {
  serialise_fields(r, out);
  put_u32(out + kCrcAt, crc32(out, kCrcAt));
}

void serialise_fields(const ThermalRecord& r, std::uint8_t (&out)[kThermalRecordSize]) {
  std::memset(out, 0, kThermalRecordSize);
  put_header(out, kThermalMagic, kThermalVersion, static_cast<std::uint16_t>(kThermalRecordSize),
             r.write_counter);
  out[kCountAt] = r.count;
  out[kModelPointsAt] = r.model.points;
  for (int p = 0; p < kThermalParameters; ++p)
    out[kOrderAt + static_cast<std::size_t>(p)] = r.model.order[p];
  put_f64(out + kReferenceAt, r.model.reference_c);
  put_f64(out + kMinAt, r.model.min_c);
  put_f64(out + kMaxAt, r.model.max_c);
  std::uint8_t* c = out + kCoefficientAt;
  for (int p = 0; p < kThermalParameters; ++p) {
    for (int k = 0; k <= kMaxThermalOrder; ++k, c += 8) put_f64(c, r.model.coefficient[p][k]);
  }
  const std::size_t used = r.count < kThermalRecordPoints ? r.count : kThermalRecordPoints;
  for (std::size_t i = 0; i < used; ++i) put_point(out + kPointsAt + i * kPointSize, r.points[i]);
}

std::uint32_t point_digest(const ThermalRecordPoint& point) {
  std::uint8_t bytes[kPointSize] = {};
  put_point(bytes, point);
  return crc32(bytes, kPointSize);
}

namespace {

void read_fields(const std::uint8_t (&in)[kThermalRecordSize], ThermalRecord& out) {
  ThermalRecord& r = out;
  r.write_counter = get_u32(in + kCounterAt);
  r.count = in[kCountAt];
  r.model.points = in[kModelPointsAt];
  for (int p = 0; p < kThermalParameters; ++p)
    r.model.order[p] = in[kOrderAt + static_cast<std::size_t>(p)];
  r.model.reference_c = get_f64(in + kReferenceAt);
  r.model.min_c = get_f64(in + kMinAt);
  r.model.max_c = get_f64(in + kMaxAt);
  const std::uint8_t* c = in + kCoefficientAt;
  for (int p = 0; p < kThermalParameters; ++p) {
    for (int k = 0; k <= kMaxThermalOrder; ++k, c += 8) r.model.coefficient[p][k] = get_f64(c);
  }
  const std::size_t used = r.count < kThermalRecordPoints ? r.count : kThermalRecordPoints;
  for (std::size_t i = 0; i < used; ++i) get_point(in + kPointsAt + i * kPointSize, r.points[i]);
}

}  // namespace

Status deserialise(const std::uint8_t (&in)[kThermalRecordSize], ThermalRecord& out,
                   ThermalFault* fault) {
  if (fault != nullptr) *fault = ThermalFault::kNone;
  if (get_u32(in + kMagicAt) != kThermalMagic) return Status::kCorruptRecord;
  // A later layout keeps the magic and version fields where they are.
  if (get_u16(in + kVersionAt) > kThermalVersion) return Status::kUnsupportedRecordVersion;
  if (get_u16(in + kVersionAt) != kThermalVersion ||
      get_u16(in + kLengthAt) != kThermalRecordSize || get_u32(in + kCrcAt) != crc32(in, kCrcAt)) {
    return Status::kCorruptRecord;
  }
  ThermalRecord r;
  read_fields(in, r);
  const ThermalFault found = check(r);
  if (fault != nullptr) *fault = found;
  if (found != ThermalFault::kNone) return Status::kInvalidThermalModel;
  out = r;
  return Status::kOk;
}

Status refit(ThermalRecord& record, double reference_c, OrderCriterion criterion, int max_order) {
  if (record.count == 0) return Status::kTooFewPoses;
  if (record.count > kThermalRecordPoints) return Status::kCapacityExceeded;
  ThermalPoint<double> points[kThermalRecordPoints];
  for (std::size_t i = 0; i < record.count; ++i) points[i] = fit_point(record.points[i]);
  ThermalFitConfig<double> config;
  config.reference_c = reference_c;
  config.criterion = criterion;
  config.max_order = max_order;
  return fit_thermal_model(points, record.count, config, record.model);
}

// Below four points held-out allows order 0 only (its small-sample penalty needs order + 3
// points), so two and three points are ordered by BIC, a line when they differ by more than
// their sigmas, never a curve through three points (no degree of freedom left to judge it).
ThermalFitConfig<double> stored_fit_config(std::size_t count, double reference_c) {
  const bool few = count < 4;
  ThermalFitConfig<double> config;
  config.reference_c = reference_c;
  config.criterion = few ? OrderCriterion::kBic : OrderCriterion::kHeldOut;
  config.max_order = few ? 1 : kMaxThermalOrder;
  return config;
}

ThermalPoint<double> fit_point(const ThermalRecordPoint& point) {
  ThermalPoint<double> p;
  p.temperature_c = static_cast<double>(point.temperature_c);
  for (int q = 0; q < kThermalParameters; ++q) {
    p.value[q] = point.value[q];
    p.sigma[q] = static_cast<double>(point.sigma[q]);
  }
  return p;
}

Status refit_stored(ThermalRecord& record, double reference_c) {
  const ThermalFitConfig<double> config = stored_fit_config(record.count, reference_c);
  ThermalRecord next = record;
  const Status fitted = refit(next, reference_c, config.criterion, config.max_order);
  if (fitted != Status::kOk) return fitted;
  if (check(next) != ThermalFault::kNone) return Status::kInvalidThermalModel;
  record = next;
  return Status::kOk;
}

namespace {

bool same_point(const ThermalRecordPoint& a, const ThermalRecordPoint& b) {
  bool same = a.temperature_c == b.temperature_c;
  for (int p = 0; p < kThermalParameters; ++p) {
    same = same && a.value[p] == b.value[p] && a.sigma[p] == b.sigma[p];
  }
  return same;
}

}  // namespace

Status single_point_model(const ThermalRecordPoint& point, double reference_c, ThermalRecord& out) {
  ThermalRecord next;
  next.points[0] = point;
  next.count = 1;
  const Status fitted = refit_stored(next, reference_c);
  if (fitted != Status::kOk) return fitted;
  out = next;
  return Status::kOk;
}

Status place(ThermalRecord& record, const ThermalRecordPoint& point) {
  if (record.count == 0 || record.count > kThermalRecordPoints) return Status::kInvalidThermalModel;
  std::size_t nearest = 0;
  float nearest_k = std::abs(record.points[0].temperature_c - point.temperature_c);
  for (std::size_t i = 1; i < record.count; ++i) {
    const float k = std::abs(record.points[i].temperature_c - point.temperature_c);
    if (k < nearest_k) {
      nearest = i;
      nearest_k = k;
    }
  }
  const bool replace = nearest_k < kThermalSameTemperatureC || record.count == kThermalRecordPoints;
  const std::size_t at = replace ? nearest : record.count;
  record.points[at] = point;
  if (!replace) ++record.count;
  return Status::kOk;
}

Status extend(ThermalRecord& record, const ThermalRecordPoint& point) {
  ThermalRecord next = record;
  const Status placed = place(next, point);
  if (placed != Status::kOk) return placed;
  const Status fitted = refit_stored(next, record.model.reference_c);
  if (fitted != Status::kOk) return fitted;
  record = next;
  return Status::kOk;
}

bool holds(const ThermalRecord& record, const ThermalRecordPoint& point) {
  for (std::size_t i = 0; i < record.count && i < kThermalRecordPoints; ++i) {
    if (same_point(record.points[i], point)) return true;
  }
  return false;
}

bool point_of(const CalibrationRecord& record, ThermalRecordPoint& out) {
  if (!has_temperature(record)) return false;
  ThermalRecordPoint p;
  p.temperature_c = 0.5f * (record.temperature_min_c + record.temperature_max_c);
  constexpr float kSigmaFloor = 1e-3f;
  for (int k = 0; k < kRecordKaEntries; ++k) {
    p.value[k] = record.Ka[k];
    p.sigma[k] = std::max(record.sigma_Ka[k], kSigmaFloor);
  }
  for (int a = 0; a < 3; ++a) {
    p.value[kRecordKaEntries + a] = record.Da[a];
    p.sigma[kRecordKaEntries + a] = std::max(record.sigma_Da[a], kSigmaFloor);
  }
  out = p;
  return true;
}

bool holds(const ThermalRecord& model, const CalibrationRecord& record) {
  ThermalRecordPoint p;
  return point_of(record, p) && holds(model, p);
}

Status remove(ThermalRecord& record, const ThermalRecordPoint& point) {
  if (record.count == 0 || record.count > kThermalRecordPoints) return Status::kInvalidThermalModel;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < record.count; ++i) {
    if (!same_point(record.points[i], point)) ++kept;
  }
  if (kept == record.count) return Status::kBadState;
  if (kept == 0) return Status::kTooFewPoses;
  kept = 0;
  for (std::size_t i = 0; i < record.count; ++i) {
    if (!same_point(record.points[i], point)) record.points[kept++] = record.points[i];
  }
  for (std::size_t i = kept; i < kThermalRecordPoints; ++i) record.points[i] = {};
  record.count = static_cast<std::uint8_t>(kept);
  return Status::kOk;
}

Status without(ThermalRecord& record, const ThermalRecordPoint& point) {
  ThermalRecord next = record;
  const Status removed = remove(next, point);
  if (removed != Status::kOk) return removed;
  const Status fitted = refit_stored(next, record.model.reference_c);
  if (fitted != Status::kOk) return fitted;
  record = next;
  return Status::kOk;
}

ThermalRecordPoint point_in(const std::uint8_t (&bytes)[kThermalRecordSize], std::size_t i) {
  ThermalRecordPoint point;
  get_point(bytes + kPointsAt + i * kPointSize, point);
  return point;
}

double temperature_in(const std::uint8_t (&bytes)[kThermalRecordSize], std::size_t i) {
  return static_cast<double>(get_f32(bytes + kPointsAt + i * kPointSize));
}

void put_parameter(std::uint8_t (&bytes)[kThermalRecordSize], int parameter, int order,
                   const double (&coefficient)[kMaxThermalOrder + 1]) {
  const auto p = static_cast<std::size_t>(parameter);
  bytes[kOrderAt + p] = static_cast<std::uint8_t>(order);
  std::uint8_t* c = bytes + kCoefficientAt + p * 8 * (kMaxThermalOrder + 1);
  for (int k = 0; k <= kMaxThermalOrder; ++k, c += 8) put_f64(c, coefficient[k]);
}

void put_range(std::uint8_t (&bytes)[kThermalRecordSize], double reference_c, double min_c,
               double max_c, std::uint8_t points) {
  bytes[kModelPointsAt] = points;
  put_f64(bytes + kReferenceAt, reference_c);
  put_f64(bytes + kMinAt, min_c);
  put_f64(bytes + kMaxAt, max_c);
}

std::uint8_t count_in(const std::uint8_t (&bytes)[kThermalRecordSize]) { return bytes[kCountAt]; }

double reference_in(const std::uint8_t (&bytes)[kThermalRecordSize]) {
  return get_f64(bytes + kReferenceAt);
}

std::uint32_t counter_in(const std::uint8_t (&bytes)[kThermalRecordSize]) {
  return get_u32(bytes + kCounterAt);
}

std::size_t matches_in(const std::uint8_t (&bytes)[kThermalRecordSize],
                       const ThermalRecordPoint& point) {
  std::size_t matches = 0;
  const std::size_t count = std::min<std::size_t>(bytes[kCountAt], kThermalRecordPoints);
  for (std::size_t i = 0; i < count; ++i) {
    if (same_point(point_in(bytes, i), point)) ++matches;
  }
  return matches;
}

Status place_in(std::uint8_t (&bytes)[kThermalRecordSize], const ThermalRecordPoint& point) {
  // place()'s choice, on the stored temperatures (the floats place() compares).
  const std::size_t count = bytes[kCountAt];
  if (count == 0 || count > kThermalRecordPoints) return Status::kInvalidThermalModel;
  std::size_t nearest = 0;
  float nearest_k = std::abs(get_f32(bytes + kPointsAt) - point.temperature_c);
  for (std::size_t i = 1; i < count; ++i) {
    const float k = std::abs(get_f32(bytes + kPointsAt + i * kPointSize) - point.temperature_c);
    if (k < nearest_k) {
      nearest = i;
      nearest_k = k;
    }
  }
  const bool replace = nearest_k < kThermalSameTemperatureC || count == kThermalRecordPoints;
  const std::size_t at = replace ? nearest : count;
  put_point(bytes + kPointsAt + at * kPointSize, point);
  if (!replace) bytes[kCountAt] = static_cast<std::uint8_t>(count + 1);
  return Status::kOk;
}

Status remove_in(std::uint8_t (&bytes)[kThermalRecordSize], const ThermalRecordPoint& point) {
  const std::size_t count = bytes[kCountAt];
  if (count == 0 || count > kThermalRecordPoints) return Status::kInvalidThermalModel;
  const std::size_t matches = matches_in(bytes, point);
  if (matches == 0) return Status::kBadState;
  if (matches == count) return Status::kTooFewPoses;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < count; ++i) {
    if (same_point(point_in(bytes, i), point)) continue;
    if (kept != i) {
      std::memmove(bytes + kPointsAt + kept * kPointSize, bytes + kPointsAt + i * kPointSize,
                   kPointSize);
    }
    ++kept;
  }
  std::memset(bytes + kPointsAt + kept * kPointSize, 0, (kThermalRecordPoints - kept) * kPointSize);
  bytes[kCountAt] = static_cast<std::uint8_t>(kept);
  return Status::kOk;
}

void seal(std::uint8_t (&bytes)[kThermalRecordSize], std::uint32_t write_counter) {
  put_u32(bytes + kCounterAt, write_counter);
  put_u32(bytes + kCrcAt, crc32(bytes, kCrcAt));
}

Status decode_fields(const std::uint8_t (&bytes)[kThermalRecordSize], ThermalRecord& out) {
  ThermalRecord r;
  read_fields(bytes, r);
  if (check(r) != ThermalFault::kNone) return Status::kInvalidThermalModel;
  out = r;
  return Status::kOk;
}

}  // namespace psocal::firmware
