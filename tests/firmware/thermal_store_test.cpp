// The stored thermal model: its layout, its named checks, and the two-slot store's torn-write
// and no-rollback guarantees, as the calibration record's tests check them for records.
#include "psocal/firmware/thermal_store.hpp"
#include "psocal/firmware/calibration_record.hpp"
#include "psocal/hal/doubles/storage_fake.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace psocal::firmware {
namespace {

using ModelStorage = hal::SizedStorageFake<2048>;

template <typename T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// Field by field, bit for bit (NaN patterns and signed zeros included), over what is stored.
bool same(const ThermalRecord& a, const ThermalRecord& b) {
  bool equal = a.write_counter == b.write_counter && a.count == b.count &&
               a.model.points == b.model.points &&
               same_bits(a.model.reference_c, b.model.reference_c) &&
               same_bits(a.model.min_c, b.model.min_c) && same_bits(a.model.max_c, b.model.max_c);
  for (int p = 0; p < kThermalParameters; ++p) {
    equal = equal && a.model.order[p] == b.model.order[p];
    for (int k = 0; k <= kMaxThermalOrder; ++k) {
      equal = equal && same_bits(a.model.coefficient[p][k], b.model.coefficient[p][k]);
    }
  }
  for (std::size_t i = 0; i < a.count && i < kThermalRecordPoints; ++i) {
    equal = equal && same_bits(a.points[i].temperature_c, b.points[i].temperature_c);
    for (int p = 0; p < kThermalParameters; ++p) {
      equal = equal && same_bits(a.points[i].value[p], b.points[i].value[p]) &&
              same_bits(a.points[i].sigma[p], b.points[i].sigma[p]);
    }
  }
  return equal;
}

/// The store's whole active record (points included), decoded from what it keeps.
ThermalRecord active_record(const ThermalStore& store) {
  ThermalRecord record;
  EXPECT_EQ(store.active_record(record), Status::kOk);
  return record;
}

/// Calibrations of a 5.6e5 counts/g sensor drifting 30 ppm/K in scale and 50 ug/K in bias,
/// at `n` temperatures from `low` to `high`, fitted.
ThermalRecord fitted(std::size_t n, float low, float high, double scale = 5.6e5) {
  ThermalRecord r;
  r.count = static_cast<std::uint8_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float t =
        n == 1 ? low : low + (high - low) * static_cast<float>(i) / static_cast<float>(n - 1);
    const double dt = static_cast<double>(t) - 25.0;
    const double base[kThermalParameters] = {scale,         12.5,   -3.75,   scale * 1.001, 7.1,
                                             scale * 0.999, 1500.0, -2200.0, 300.0};
    ThermalRecordPoint& p = r.points[i];
    p.temperature_c = t;
    for (int q = 0; q < kThermalParameters; ++q) {
      const bool diagonal = q == 0 || q == 3 || q == 5;
      const double drift = diagonal ? 30e-6 * scale * dt : q >= 6 ? 50e-6 * scale * dt : 0.0;
      p.value[q] = base[q] + drift +
                   0.01 * std::sin(static_cast<double>(i * 7 + static_cast<std::size_t>(q)));
      p.sigma[q] = 0.5f;
    }
  }
  EXPECT_EQ(refit(r, 25.0, OrderCriterion::kHeldOut), Status::kOk);
  return r;
}

/// Rewrites `bytes` with a valid CRC, so that only the content checks stand between it and
/// the unit.
void recrc(std::uint8_t (&bytes)[kThermalRecordSize]) {
  const std::uint32_t crc = crc32(bytes, kThermalRecordSize - 4);
  for (int i = 0; i < 4; ++i)
    bytes[kThermalRecordSize - 4 + static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>(crc >> (8 * i));
}

TEST(ThermalRecord, RoundTripsEveryFieldAndTheFitChoseOrdersByTheData) {
  ThermalRecord r = fitted(6, -20.0f, 60.0f);
  r.write_counter = 41;
  EXPECT_EQ(check(r), ThermalFault::kNone);
  EXPECT_EQ(r.model.min_c, -20.0);
  EXPECT_EQ(r.model.max_c, 60.0);
  EXPECT_EQ(r.model.order[0], 1);  // linear scale drift
  EXPECT_EQ(r.model.order[1], 0);  // constant cross term
  std::uint8_t bytes[kThermalRecordSize];
  serialise(r, bytes);
  ThermalRecord out;
  ASSERT_EQ(deserialise(bytes, out), Status::kOk);
  EXPECT_TRUE(same(r, out));
  // The magic, then the layout version and length as the header says.
  EXPECT_EQ(bytes[0], 'P');
  EXPECT_EQ(bytes[3], 'M');
  EXPECT_EQ(bytes[4] | (bytes[5] << 8), kThermalVersion);
  EXPECT_EQ(static_cast<std::size_t>(bytes[6] | (bytes[7] << 8)), kThermalRecordSize);
}

/// A calibration at `t_c` of the sensor fitted() describes, without its small wiggle.
ThermalRecordPoint point_at(float t_c, double scale = 5.6e5) {
  const double dt = static_cast<double>(t_c) - 25.0;
  const double base[kThermalParameters] = {scale,         12.5,   -3.75,   scale * 1.001, 7.1,
                                           scale * 0.999, 1500.0, -2200.0, 300.0};
  ThermalRecordPoint p;
  p.temperature_c = t_c;
  for (int q = 0; q < kThermalParameters; ++q) {
    const bool diagonal = q == 0 || q == 3 || q == 5;
    p.value[q] = base[q] + (diagonal ? 30e-6 * scale * dt : q >= 6 ? 50e-6 * scale * dt : 0.0);
    p.sigma[q] = 0.5f;
  }
  return p;
}

// The unit's first model: one calibration is order 0 everywhere (its own values); a second
// at another temperature gives each parameter the slope its two values show beyond their
// sigmas (420 counts of scale and 700 of bias over 25 K, against 0.5), where held-out PRESS
// with two points cannot see one; a calibration within 1 K replaces the point.
TEST(ThermalRecord, OnePointIsOrderZeroAndASecondGivesTheSlopesItShows) {
  const ThermalRecordPoint at_25 = point_at(25.0f);
  const ThermalRecordPoint at_0 = point_at(0.0f);
  ThermalRecord r;
  ASSERT_EQ(single_point_model(at_25, 25.0, r), Status::kOk);
  EXPECT_EQ(check(r), ThermalFault::kNone);
  EXPECT_EQ(r.count, 1);
  EXPECT_EQ(r.model.min_c, 25.0);
  EXPECT_EQ(r.model.max_c, 25.0);
  EXPECT_EQ(r.model.reference_c, 25.0);
  for (int q = 0; q < kThermalParameters; ++q) {
    EXPECT_EQ(r.model.order[q], 0) << q;
    EXPECT_NEAR(r.model.coefficient[q][0], at_25.value[q], 1e-9 * std::abs(at_25.value[q])) << q;
  }

  ThermalRecord two = r;
  ASSERT_EQ(extend(two, at_0), Status::kOk);
  EXPECT_EQ(two.count, 2);
  EXPECT_EQ(two.model.min_c, 0.0);
  EXPECT_EQ(two.model.max_c, 25.0);
  const int expected_order[kThermalParameters] = {1, 0, 0, 1, 0, 1, 1, 1, 1};
  for (int q = 0; q < kThermalParameters; ++q) {
    EXPECT_EQ(two.model.order[q], expected_order[q]) << q;
    EXPECT_NEAR(evaluate(two.model, 0.0).value[q], at_0.value[q], 1e-6) << q;
    EXPECT_NEAR(evaluate(two.model, 25.0).value[q], at_25.value[q], 1e-6) << q;
  }
  ThermalRecord held_out = two;
  ASSERT_EQ(refit(held_out, 25.0, OrderCriterion::kHeldOut), Status::kOk);
  EXPECT_EQ(held_out.model.order[0], 0) << "leaving one of two out judges no slope";

  ThermalRecordPoint near_25 = point_at(25.5f);
  near_25.value[0] += 3.0;
  ThermalRecord replaced = two;
  ASSERT_EQ(extend(replaced, near_25), Status::kOk);
  EXPECT_EQ(replaced.count, 2);
  EXPECT_TRUE(holds(replaced, near_25));
  EXPECT_FALSE(holds(replaced, at_25));
  EXPECT_TRUE(holds(replaced, at_0));
}

// without() takes out the point equal to the one given in every field, refits on the rest,
// and refuses (changing nothing) a point one ulp away or the model's only point.
TEST(ThermalRecord, WithoutTakesOutExactlyThePointGivenAndRefits) {
  const ThermalRecord r = fitted(4, 0.0f, 60.0f);
  ThermalRecordPoint nudged = r.points[3];
  nudged.value[4] = std::nextafter(nudged.value[4], 1e9);
  EXPECT_TRUE(holds(r, r.points[3]));
  EXPECT_FALSE(holds(r, nudged));
  ThermalRecord copy = r;
  EXPECT_EQ(without(copy, nudged), Status::kBadState);
  EXPECT_TRUE(same(copy, r));

  ASSERT_EQ(without(copy, r.points[3]), Status::kOk);
  EXPECT_EQ(check(copy), ThermalFault::kNone);
  EXPECT_EQ(copy.count, 3);
  EXPECT_EQ(copy.model.points, 3);
  EXPECT_EQ(copy.model.min_c, 0.0);
  EXPECT_EQ(copy.model.max_c, 40.0) << "60 C left";
  for (std::size_t i = 0; i < 3; ++i) EXPECT_TRUE(holds(copy, r.points[i])) << i;
  for (double v : copy.points[3].value) EXPECT_EQ(v, 0.0) << "the slot left is cleared";
  EXPECT_FALSE(holds(copy, r.points[3]));
  EXPECT_EQ(copy.model.reference_c, r.model.reference_c);

  ThermalRecord one;
  ASSERT_EQ(single_point_model(r.points[0], 25.0, one), Status::kOk);
  const ThermalRecord before = one;
  EXPECT_EQ(without(one, r.points[0]), Status::kTooFewPoses);
  EXPECT_TRUE(same(one, before));
}

TEST(ThermalRecord, EverySingleBitFlipIsRefusedByName) {
  const ThermalRecord r = fitted(4, 0.0f, 40.0f);
  std::uint8_t bytes[kThermalRecordSize];
  serialise(r, bytes);
  for (std::size_t byte = 0; byte < kThermalRecordSize; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      std::uint8_t flipped[kThermalRecordSize];
      std::memcpy(flipped, bytes, kThermalRecordSize);
      flipped[byte] = static_cast<std::uint8_t>(flipped[byte] ^ (1u << bit));
      ThermalRecord out = r;
      out.write_counter = 999;
      const Status status = deserialise(flipped, out);
      // A higher version number is named as such; anything else is corrupt.
      const bool later =
          (byte == 4 || byte == 5) && (flipped[4] | (flipped[5] << 8)) > kThermalVersion;
      EXPECT_EQ(status, later ? Status::kUnsupportedRecordVersion : Status::kCorruptRecord)
          << "byte " << byte << " bit " << bit;
      EXPECT_EQ(out.write_counter, 999u);  // untouched
    }
  }
}

// Each hostile content, its CRC made valid, is refused by the check that names it, at load
// and at store alike; the store's active model stays what it was.
TEST(ThermalStore, HostileContentsAreRefusedByNameAtStoreAndAtLoad) {
  const ThermalRecord good = fitted(5, -10.0f, 50.0f);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const char* name;
    ThermalFault fault;
    void (*spoil)(ThermalRecord&, double);
  };
  const Case cases[] = {
      {"no points", ThermalFault::kPointCount,
       [](ThermalRecord& r, double) {
         r.count = 0;
         r.model.points = 0;
       }},
      {"too many", ThermalFault::kPointCount,
       [](ThermalRecord& r, double) {
         r.count = kThermalRecordPoints + 1;
         r.model.points = r.count;
       }},
      {"model count differs", ThermalFault::kPointCount,
       [](ThermalRecord& r, double) { r.model.points = 3; }},
      {"NaN coefficient", ThermalFault::kNonFinite,
       [](ThermalRecord& r, double n) { r.model.coefficient[6][0] = n; }},
      {"infinite value", ThermalFault::kNonFinite,
       [](ThermalRecord& r, double) { r.points[2].value[4] = HUGE_VAL; }},
      {"NaN sigma", ThermalFault::kNonFinite,
       [](ThermalRecord& r, double n) { r.points[1].sigma[0] = static_cast<float>(n); }},
      {"NaN reference", ThermalFault::kNonFinite,
       [](ThermalRecord& r, double n) { r.model.reference_c = n; }},
      {"order 4", ThermalFault::kOrder, [](ThermalRecord& r, double) { r.model.order[2] = 4; }},
      {"order 255", ThermalFault::kOrder, [](ThermalRecord& r, double) { r.model.order[8] = 255; }},
      {"hidden cubic", ThermalFault::kAboveOrder,
       [](ThermalRecord& r, double) {
         r.model.order[1] = 0;
         r.model.coefficient[1][3] = 1e-3;
       }},
      {"reference 500 C", ThermalFault::kTemperature,
       [](ThermalRecord& r, double) { r.model.reference_c = 500.0; }},
      {"point at -300 C", ThermalFault::kTemperature,
       [](ThermalRecord& r, double) {
         r.points[0].temperature_c = -300.0f;
         r.model.min_c = -300.0;
       }},
      {"range wider than the points", ThermalFault::kRange,
       [](ThermalRecord& r, double) { r.model.max_c = 120.0; }},
      {"range narrower", ThermalFault::kRange,
       [](ThermalRecord& r, double) { r.model.min_c = 0.0; }},
      {"zero sigma", ThermalFault::kSigma,
       [](ThermalRecord& r, double) { r.points[3].sigma[7] = 0.0f; }},
      {"negative sigma", ThermalFault::kSigma,
       [](ThermalRecord& r, double) { r.points[4].sigma[2] = -1.0f; }},
      {"sign-flipped scale", ThermalFault::kScale,
       [](ThermalRecord& r, double) { r.model.coefficient[3][0] = -r.model.coefficient[3][0]; }},
      {"a point's scale zero", ThermalFault::kScale,
       [](ThermalRecord& r, double) { r.points[0].value[5] = 0.0; }},
  };
  for (const Case& c : cases) {
    ThermalRecord hostile = good;
    c.spoil(hostile, nan);
    EXPECT_EQ(check(hostile), c.fault) << c.name;

    // Offered to the store: refused by name, nothing written.
    ModelStorage storage;
    ThermalStore store(&storage);
    ASSERT_EQ(store.load(), Status::kOk);
    ASSERT_EQ(store.store(good), Status::kOk);
    const int writes = storage.writes;
    EXPECT_EQ(store.store(hostile), Status::kInvalidThermalModel) << c.name;
    EXPECT_EQ(storage.writes, writes) << c.name;
    EXPECT_EQ(store.active().write_counter, 1u);

    // Written into the other slot with a valid CRC and a higher counter: the load refuses it
    // by name and keeps the good model.
    hostile.write_counter = 7;
    std::uint8_t bytes[kThermalRecordSize];
    serialise(hostile, bytes);
    if (hostile.count > kThermalRecordPoints) bytes[12] = hostile.count;  // serialise caps
    recrc(bytes);
    ThermalRecord out;
    ThermalFault fault = ThermalFault::kNone;
    EXPECT_EQ(deserialise(bytes, out, &fault), Status::kInvalidThermalModel) << c.name;
    EXPECT_EQ(fault, c.fault) << c.name << ": " << to_string(fault);
    std::memcpy(storage.slots[1].data(), bytes, kThermalRecordSize);
    ThermalStore reloaded(&storage);
    ASSERT_EQ(reloaded.load(), Status::kOk);
    EXPECT_EQ(reloaded.corrupt_slots(), 1u) << c.name;
    EXPECT_EQ(reloaded.last_fault(), c.fault) << c.name;
    ASSERT_TRUE(reloaded.has_active()) << c.name;
    EXPECT_TRUE(same(active_record(reloaded), active_record(store))) << c.name;
  }
  EXPECT_STREQ(to_string(Status::kInvalidThermalModel), "invalid_thermal_model");
  EXPECT_STREQ(to_string(ThermalFault::kAboveOrder), "above_order");
}

// Fuzz-style property: whatever the store accepts, a reboot loads exactly; whatever it
// refuses leaves the model active before it, exactly, after a reboot too.
TEST(ThermalStore, WhatStoreAcceptsLoadReturnsExactlyAndARefusalChangesNothing) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  ModelStorage storage;
  ThermalStore store(&storage);
  ASSERT_EQ(store.load(), Status::kOk);
  int accepted = 0, refused = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const std::size_t n = 1 + static_cast<std::size_t>(rng() % kThermalRecordPoints);
    const float low = static_cast<float>(-40.0 + 60.0 * unit(rng));
    ThermalRecord r = fitted(n, low, low + static_cast<float>(1.0 + 80.0 * unit(rng)));
    // Spoil one field in half the trials, with a value from a hostile menu.
    if (rng() % 2 == 0) {
      const double menu[] = {std::numeric_limits<double>::quiet_NaN(),
                             HUGE_VAL,
                             -HUGE_VAL,
                             0.0,
                             -1.0,
                             1e308,
                             -1e-300,
                             250.0,
                             -90.0,
                             3.0};
      const double v = menu[rng() % 10];
      switch (rng() % 8) {
        case 0: r.model.coefficient[rng() % 9][rng() % 4] = v; break;
        case 1: r.points[rng() % n].value[rng() % 9] = v; break;
        case 2: r.points[rng() % n].sigma[rng() % 9] = static_cast<float>(v); break;
        case 3: r.points[rng() % n].temperature_c = static_cast<float>(v); break;
        case 4: r.model.order[rng() % 9] = static_cast<std::uint8_t>(rng() % 6); break;
        case 5: r.model.min_c = v; break;
        case 6: r.model.reference_c = v; break;
        default: r.count = static_cast<std::uint8_t>(rng() % 12); break;
      }
    }
    const ThermalRecord before = store.has_active() ? active_record(store) : ThermalRecord{};
    const bool had = store.has_active();
    const Status status = store.store(r);
    ThermalStore rebooted(&storage);
    ASSERT_EQ(rebooted.load(), Status::kOk);
    if (check(r) == ThermalFault::kNone) {
      ASSERT_EQ(status, Status::kOk) << "trial " << trial;
      ++accepted;
      ThermalRecord expected = r;
      expected.write_counter = had ? before.write_counter + 1u : 1u;
      ASSERT_TRUE(same(active_record(rebooted), expected)) << "trial " << trial;
      ASSERT_TRUE(same(active_record(store), expected)) << "trial " << trial;
    } else {
      ASSERT_EQ(status, Status::kInvalidThermalModel) << "trial " << trial;
      ++refused;
      ASSERT_EQ(rebooted.has_active(), had);
      if (had) {
        ASSERT_TRUE(same(active_record(rebooted), before)) << "trial " << trial;
      }
    }
  }
  // Both sides of the property were exercised.
  EXPECT_GT(accepted, 500);
  EXPECT_GT(refused, 300);
}

// Random bytes with a valid magic, version, length and CRC: the load either refuses them by
// name or hands out a model that passes every check.
TEST(ThermalStore, RandomContentsWithAValidCrcNeverLoadAModelThatFailsItsChecks) {
  std::mt19937 rng(77);
  const ThermalRecord good = fitted(5, 0.0f, 40.0f);
  std::uint8_t base[kThermalRecordSize];
  serialise(good, base);
  int refused = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::uint8_t bytes[kThermalRecordSize];
    std::memcpy(bytes, base, kThermalRecordSize);
    const int changes = 1 + static_cast<int>(rng() % 8);
    for (int c = 0; c < changes; ++c)
      bytes[8 + rng() % (kThermalRecordSize - 12)] = static_cast<std::uint8_t>(rng());
    recrc(bytes);
    ThermalRecord out;
    ThermalFault fault = ThermalFault::kNone;
    const Status status = deserialise(bytes, out, &fault);
    if (status == Status::kOk) {
      EXPECT_EQ(check(out), ThermalFault::kNone);
      EXPECT_EQ(fault, ThermalFault::kNone);
    } else {
      ASSERT_EQ(status, Status::kInvalidThermalModel);
      EXPECT_NE(fault, ThermalFault::kNone);
      ++refused;
    }
  }
  EXPECT_GT(refused, 100);
}

TEST(ThermalStore, EmptyOrMissingStorageHoldsNoModel) {
  ModelStorage storage;
  ThermalStore store(&storage);
  EXPECT_EQ(store.load(), Status::kOk);
  EXPECT_FALSE(store.has_active());
  EXPECT_EQ(store.corrupt_slots(), 0u);
  ThermalStore none(nullptr);
  EXPECT_FALSE(none.present());
  EXPECT_EQ(none.load(), Status::kStorageFailed);
  EXPECT_EQ(none.store(fitted(3, 0.0f, 30.0f)), Status::kStorageFailed);
  hal::StorageFake small;  // a slot too small for the model
  ThermalStore cramped(&small);
  EXPECT_EQ(cramped.load(), Status::kStorageFailed);
}

// Power lost at every byte of a write: the model active before it is still there.
TEST(ThermalStore, ATornStoreAtAnyByteKeepsThePreviousModel) {
  const ThermalRecord first = fitted(3, 10.0f, 30.0f);
  const ThermalRecord second = fitted(5, -10.0f, 50.0f);
  const ThermalRecord third = fitted(7, -20.0f, 60.0f);
  for (int offset = 0; offset < static_cast<int>(kThermalRecordSize); offset += 7) {
    ModelStorage storage;
    ThermalStore store(&storage);
    ASSERT_EQ(store.load(), Status::kOk);
    ASSERT_EQ(store.store(first), Status::kOk);
    ASSERT_EQ(store.store(second), Status::kOk);
    storage.tear_at = offset;
    EXPECT_EQ(store.store(third), Status::kStorageFailed);
    ASSERT_TRUE(store.has_active());
    EXPECT_EQ(store.active().model.max_c, 50.0) << "offset " << offset;
    ThermalStore after_reboot(&storage);
    ASSERT_EQ(after_reboot.load(), Status::kOk);
    ASSERT_TRUE(after_reboot.has_active()) << "offset " << offset;
    EXPECT_EQ(after_reboot.active().write_counter, 2u) << "offset " << offset;
    EXPECT_EQ(after_reboot.active().model.max_c, 50.0) << "offset " << offset;
    // The next store lands above it: never a rollback.
    ASSERT_EQ(after_reboot.store(third), Status::kOk);
    EXPECT_EQ(after_reboot.active().write_counter, 3u);
  }
}

TEST(ThermalStore, ASteppedStoreChangesTheActiveModelOnlyWhenItEndsAndPowerLossKeepsOneOfThem) {
  const ThermalRecord old_model = fitted(3, 10.0f, 30.0f);
  const ThermalRecord new_model = fitted(6, -20.0f, 60.0f);
  for (int cut = 0; cut < 20; ++cut) {
    ModelStorage storage;
    storage.bytes_per_step = 64;
    ThermalStore store(&storage);
    ASSERT_EQ(store.load(), Status::kOk);
    ASSERT_EQ(store.store(old_model), Status::kOk);
    ASSERT_EQ(store.begin_store(new_model), Status::kOk);
    Status status = Status::kBusy;
    for (int step = 0; step < cut && status == Status::kBusy; ++step) {
      EXPECT_EQ(store.active().model.max_c, 30.0);
      status = store.step();
    }
    if (status == Status::kBusy) storage.power_cycle();  // power lost mid-write
    ThermalStore rebooted(&storage);
    ASSERT_EQ(rebooted.load(), Status::kOk);
    ASSERT_TRUE(rebooted.has_active());
    const double max_c = rebooted.active().model.max_c;
    EXPECT_TRUE(max_c == 30.0 || (max_c == 60.0 && status == Status::kOk)) << "cut " << cut;
  }
}

TEST(ThermalStore, TheActiveRecordIsDecodedWholeAndRefusedWithoutAModelOrWhileAWriteRuns) {
  const ThermalRecord old_model = fitted(3, 10.0f, 30.0f);
  const ThermalRecord new_model = fitted(6, -20.0f, 60.0f);
  ModelStorage storage;
  storage.bytes_per_step = 64;
  ThermalStore store(&storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ThermalRecord out = new_model;
  EXPECT_EQ(store.active_record(out), Status::kBadState);
  EXPECT_TRUE(same(out, new_model)) << "untouched on error";
  ASSERT_EQ(store.store(old_model), Status::kOk);
  ThermalRecord expected = old_model;
  expected.write_counter = 1;
  ASSERT_EQ(store.active_record(out), Status::kOk);
  EXPECT_TRUE(same(out, expected));
  // While the next write runs its bytes are in the buffer: refused, the model still applied.
  ASSERT_EQ(store.begin_store(new_model), Status::kOk);
  EXPECT_EQ(store.active_record(out), Status::kBusy);
  EXPECT_EQ(store.active().model.max_c, 30.0);
  Status status = Status::kBusy;
  while (status == Status::kBusy) status = store.step();
  ASSERT_EQ(status, Status::kOk);
  expected = new_model;
  expected.write_counter = 2;
  ASSERT_EQ(store.active_record(out), Status::kOk);
  EXPECT_TRUE(same(out, expected));
  // A write that fails re-reads the medium: the buffer holds the active record again.
  storage.fail_writes = true;
  EXPECT_EQ(store.store(old_model), Status::kStorageFailed);
  ASSERT_EQ(store.active_record(out), Status::kOk);
  EXPECT_TRUE(same(out, expected));
}

TEST(ThermalStore, AFailedLoadBlocksWritesAndAFailedWriteKeepsTheModel) {
  ModelStorage storage;
  ThermalStore store(&storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ASSERT_EQ(store.store(fitted(3, 10.0f, 30.0f)), Status::kOk);
  ASSERT_EQ(store.store(fitted(4, 0.0f, 40.0f)), Status::kOk);
  storage.fail_writes = true;
  EXPECT_EQ(store.store(fitted(5, -10.0f, 50.0f)), Status::kStorageFailed);
  EXPECT_EQ(store.active().model.max_c, 40.0);
  storage.fail_writes = false;
  // A unit booting while reads fail knows nothing and writes nothing.
  ThermalStore blind(&storage);
  storage.fail_reads = true;
  EXPECT_EQ(blind.load(), Status::kStorageFailed);
  EXPECT_FALSE(blind.known());
  const int writes = storage.writes;
  EXPECT_EQ(blind.store(fitted(5, -10.0f, 50.0f)), Status::kStorageFailed);
  EXPECT_EQ(storage.writes, writes);
  storage.fail_reads = false;
  ASSERT_EQ(blind.store(fitted(5, -10.0f, 50.0f)), Status::kOk);
  EXPECT_EQ(blind.active().write_counter, 3u);  // above the newest: no rollback
}

// As the calibration store: an erase after a failed boot read reads the slots first, so a
// torn erase never hits the active model first.
TEST(ThermalStore, AnEraseAfterAFailedBootReadReadsFirstAndKeepsTheModelIfTorn) {
  for (int offset = 0; offset < static_cast<int>(kThermalRecordSize); offset += 97) {
    ModelStorage storage;
    {
      ThermalStore store(&storage);
      ASSERT_EQ(store.load(), Status::kOk);
      ASSERT_EQ(store.store(fitted(3, 10.0f, 30.0f)), Status::kOk);  // slot 0
    }
    ThermalStore blind(&storage);
    storage.fail_reads = true;
    ASSERT_EQ(blind.load(), Status::kStorageFailed);
    const int writes = storage.writes;
    EXPECT_EQ(blind.erase(), Status::kStorageFailed);
    EXPECT_EQ(storage.writes, writes) << "nothing erased while the slots are unknown";
    storage.fail_reads = false;
    storage.tear_at = offset;
    EXPECT_EQ(blind.erase(), Status::kStorageFailed) << "offset " << offset;
    ThermalStore rebooted(&storage);
    ASSERT_EQ(rebooted.load(), Status::kOk);
    ASSERT_TRUE(rebooted.has_active()) << "offset " << offset;
    EXPECT_EQ(rebooted.active().model.max_c, 30.0);
  }
}

// A factory reset torn in the model's slot leaves its first bytes erased and the rest of it.
// A store there of a model that starts as the erased one does (the same counter, the same
// first values) and loses power part-way must not complete the erased model: the store
// erases such a slot before writing a model there.
TEST(ThermalStore, AStoreTornInASlotATornEraseLeftNeverCompletesTheErasedModel) {
  const ThermalRecord erased_model = fitted(3, 10.0f, 30.0f);
  ThermalRecord like_it = erased_model;  // differs only in its last point's last sigma
  like_it.points[2].sigma[kThermalParameters - 1] = 0.75f;
  like_it.write_counter = 1;  // the counter a store with no model active gives
  std::uint8_t old_bytes[kThermalRecordSize];
  std::uint8_t new_bytes[kThermalRecordSize];
  ThermalRecord first = erased_model;
  first.write_counter = 1;
  serialise(first, old_bytes);
  serialise(like_it, new_bytes);
  std::size_t agree = 0;
  while (agree < kThermalRecordSize && old_bytes[agree] == new_bytes[agree]) ++agree;
  constexpr std::size_t kStep = 4;
  constexpr std::size_t kEraseLanded = 5 * kStep;
  ASSERT_GT(agree, kEraseLanded + kStep);
  const std::size_t cut = agree / kStep * kStep;  // whole steps, all where the two agree

  ModelStorage storage;
  {
    ThermalStore store(&storage);
    ASSERT_EQ(store.load(), Status::kOk);
    ASSERT_EQ(store.store(erased_model), Status::kOk);  // slot 0, counter 1
    storage.bytes_per_step = kStep;
    ASSERT_EQ(store.begin_erase(), Status::kOk);  // slot 1 first, then slot 0
    while (storage.slots[0][0] != 0xFF) ASSERT_EQ(store.step(), Status::kBusy);
    while (storage.slots[0][kEraseLanded - 1] != 0xFF) ASSERT_EQ(store.step(), Status::kBusy);
    storage.power_cycle();
  }
  ThermalStore store(&storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ASSERT_FALSE(store.has_active());
  ASSERT_EQ(store.corrupt_slots(), 1u);
  ASSERT_EQ(store.begin_store(like_it), Status::kOk);
  // Power is lost once the new model's first `cut` bytes are in slot 0.
  Status status = Status::kBusy;
  while (status == Status::kBusy && std::memcmp(storage.slots[0].data(), new_bytes, cut) != 0) {
    status = store.step();
  }
  ASSERT_EQ(status, Status::kBusy);
  storage.power_cycle();
  ThermalStore rebooted(&storage);
  ASSERT_EQ(rebooted.load(), Status::kOk);
  EXPECT_FALSE(rebooted.has_active()) << "the erased model came back";
}

TEST(ThermalStore, EraseLeavesNoModel) {
  ModelStorage storage;
  ThermalStore store(&storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ASSERT_EQ(store.store(fitted(3, 10.0f, 30.0f)), Status::kOk);
  ASSERT_EQ(store.store(fitted(4, 0.0f, 40.0f)), Status::kOk);
  ASSERT_EQ(store.erase(), Status::kOk);
  EXPECT_FALSE(store.has_active());
  ThermalStore rebooted(&storage);
  ASSERT_EQ(rebooted.load(), Status::kOk);
  EXPECT_FALSE(rebooted.has_active());
  EXPECT_EQ(rebooted.corrupt_slots(), 0u);
}

TEST(ThermalStore, TellsWhetherACalibrationIsOneOfItsPointsAfterAReboot) {
  // A calibration at 20-21 C taken in as the model's second point, the others fitted.
  CalibrationRecord calibration;
  const double ka[6] = {5.6e5, 12.5, -3.75, 5.6e5 * 1.001, 7.1, 5.6e5 * 0.999};
  for (int k = 0; k < 6; ++k) {
    calibration.Ka[k] = ka[k];
    calibration.sigma_Ka[k] = 0.5f;
  }
  const double da[3] = {1500.0, -2200.0, 300.0};
  for (int a = 0; a < 3; ++a) {
    calibration.Da[a] = da[a];
    calibration.sigma_Da[a] = 0.5f;
  }
  calibration.temperature_min_c = 20.0f;
  calibration.temperature_max_c = 21.0f;
  ThermalRecord model = fitted(4, -20.0f, 60.0f);
  ASSERT_TRUE(point_of(calibration, model.points[1]));
  ASSERT_EQ(refit(model, 25.0, OrderCriterion::kHeldOut), Status::kOk);

  ModelStorage storage;
  {
    ThermalStore store(&storage);
    ASSERT_EQ(store.load(), Status::kOk);
    ASSERT_EQ(store.store(model), Status::kOk);
  }
  ThermalStore rebooted(&storage);
  ASSERT_EQ(rebooted.load(), Status::kOk);
  EXPECT_TRUE(holds(rebooted.active(), calibration));

  CalibrationRecord other = calibration;  // one sigma one bit away
  other.sigma_Ka[4] = std::nextafter(other.sigma_Ka[4], 1.0f);
  EXPECT_FALSE(holds(rebooted.active(), other));
  other = calibration;  // the same values a kelvin warmer
  other.temperature_min_c = 21.0f;
  other.temperature_max_c = 22.0f;
  EXPECT_FALSE(holds(rebooted.active(), other));
  other = calibration;  // no temperature: never a point
  other.temperature_min_c = other.temperature_max_c = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(holds(rebooted.active(), other));
  ThermalRecord decoded;
  ASSERT_EQ(rebooted.active_record(decoded), Status::kOk);
  EXPECT_TRUE(holds(decoded, calibration)) << "the digest agrees with the points themselves";
}

}  // namespace
}  // namespace psocal::firmware
