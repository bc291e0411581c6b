#include "psocal/firmware/calibration_store.hpp"
#include "psocal/hal/doubles/storage_fake.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace psocal::firmware {
namespace {

CalibrationRecord sample_record(double scale) {
  CalibrationRecord r;
  const double ka[6] = {scale, -235.75, -692.85, scale * 1.005, -267.72, scale * 1.007};
  for (int i = 0; i < 6; ++i) {
    r.Ka[i] = ka[i];
    r.sigma_Ka[i] = 0.5f + static_cast<float>(i);
  }
  r.Da[0] = -3083.2;
  r.Da[1] = 11723.0;
  r.Da[2] = 6015.5;
  r.residual_rms_ug = 42.5f;
  r.condition = 25.0f;
  r.poses = 12;
  r.temperature_min_c = 21.5f;
  r.temperature_max_c = 24.25f;
  return r;
}

// A record as the version-1 firmware wrote it (its serialise(), before temperatures were
// stored): counter 7, Ka 560123.25 12.5 -3.75 559876.5 7.125 560001, sigma_Ka 0.5 + 0.25 i,
// Da 1500.5 -2200.25 300, sigma_Da 1.5 + i, residual 42.5, condition 3.25, 12 poses.
constexpr std::uint8_t kVersion1Record[kRecordSizeVersion1] = {
    0x50, 0x53, 0x43, 0x31, 0x01, 0x00, 0x8C, 0x00, 0x07, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x80, 0xF6, 0x17, 0x21, 0x41, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x29, 0x40,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x0E, 0xC0, 0x00, 0x00, 0x00, 0x00, 0x09, 0x16, 0x21, 0x41,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x1C, 0x40, 0x00, 0x00, 0x00, 0x00, 0x02, 0x17, 0x21, 0x41,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x72, 0x97, 0x40, 0x00, 0x00, 0x00, 0x00, 0x80, 0x30, 0xA1, 0xC0,
    0x00, 0x00, 0x00, 0x00, 0x00, 0xC0, 0x72, 0x40, 0x00, 0x00, 0x00, 0x3F, 0x00, 0x00, 0x40, 0x3F,
    0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0xA0, 0x3F, 0x00, 0x00, 0xC0, 0x3F, 0x00, 0x00, 0xE0, 0x3F,
    0x00, 0x00, 0xC0, 0x3F, 0x00, 0x00, 0x20, 0x40, 0x00, 0x00, 0x60, 0x40, 0x00, 0x00, 0x2A, 0x42,
    0x00, 0x00, 0x50, 0x40, 0x00, 0x0C, 0x00, 0x00, 0x11, 0x1B, 0x93, 0xDC,
};

/// The version-1 record as a slot holds it: its bytes, then the erased rest of the slot.
void slot_with_version1(std::uint8_t (&slot)[kRecordSize]) {
  std::memset(slot, 0xFF, kRecordSize);
  std::memcpy(slot, kVersion1Record, kRecordSizeVersion1);
}

TEST(CalibrationRecord, Crc32MatchesTheStandardCheckValue) {
  const char* text = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>(text), 9), 0xCBF43926u);
}

TEST(CalibrationRecord, RoundTripsEveryField) {
  const CalibrationRecord in = sample_record(5.6392e5);
  std::uint8_t bytes[kRecordSize];
  serialise(in, bytes);
  EXPECT_EQ(bytes[0], 'P');
  EXPECT_EQ(bytes[1], 'S');
  EXPECT_EQ(bytes[2], 'C');
  EXPECT_EQ(bytes[3], '1');
  CalibrationRecord out;
  ASSERT_EQ(deserialise(bytes, out), Status::kOk);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(out.Ka[i], in.Ka[i]);
    EXPECT_EQ(out.sigma_Ka[i], in.sigma_Ka[i]);
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(out.Da[i], in.Da[i]);
  EXPECT_EQ(out.residual_rms_ug, in.residual_rms_ug);
  EXPECT_EQ(out.poses, in.poses);
  EXPECT_EQ(out.temperature_min_c, 21.5f);
  EXPECT_EQ(out.temperature_max_c, 24.25f);
  EXPECT_TRUE(has_temperature(out));
}

TEST(CalibrationRecord, ARecordWithoutTemperaturesRoundTripsAsUnknown) {
  CalibrationRecord in = sample_record(5.6e5);
  in.temperature_min_c = std::nanf("");
  in.temperature_max_c = std::nanf("");
  std::uint8_t bytes[kRecordSize];
  serialise(in, bytes);
  CalibrationRecord out;
  ASSERT_EQ(deserialise(bytes, out), Status::kOk);
  EXPECT_FALSE(has_temperature(out));
  EXPECT_TRUE(std::isnan(out.temperature_max_c));
}

TEST(CalibrationRecord, AVersion1RecordLoadsWithEveryFieldAndNoTemperature) {
  std::uint8_t slot[kRecordSize];
  slot_with_version1(slot);
  CalibrationRecord out;
  ASSERT_EQ(deserialise(slot, out), Status::kOk);
  EXPECT_EQ(out.write_counter, 7u);
  const double ka[6] = {560123.25, 12.5, -3.75, 559876.5, 7.125, 560001.0};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(out.Ka[i], ka[i]);
    EXPECT_EQ(out.sigma_Ka[i], 0.5f + 0.25f * static_cast<float>(i));
  }
  const double da[3] = {1500.5, -2200.25, 300.0};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(out.Da[i], da[i]);
    EXPECT_EQ(out.sigma_Da[i], 1.5f + static_cast<float>(i));
  }
  EXPECT_EQ(out.residual_rms_ug, 42.5f);
  EXPECT_EQ(out.condition, 3.25f);
  EXPECT_EQ(out.poses, 12);
  EXPECT_FALSE(has_temperature(out));
  // Whatever follows a version-1 record in its slot is not part of it.
  std::memset(slot + kRecordSizeVersion1, 0x00, kRecordSize - kRecordSizeVersion1);
  EXPECT_EQ(deserialise(slot, out), Status::kOk);
  // Its own CRC still guards it.
  slot[20] ^= 0x01;
  EXPECT_EQ(deserialise(slot, out), Status::kCorruptRecord);
}

TEST(CalibrationRecord, ALaterVersionIsRefusedByNameAndOutIsUntouched) {
  std::uint8_t bytes[kRecordSize];
  serialise(sample_record(5.6e5), bytes);
  bytes[4] = 3;  // version 3
  CalibrationRecord out;
  out.poses = 99;
  EXPECT_EQ(deserialise(bytes, out), Status::kUnsupportedRecordVersion);
  EXPECT_EQ(out.poses, 99);
  EXPECT_STREQ(to_string(Status::kUnsupportedRecordVersion), "unsupported_record_version");
  // A version-1 header on version-2 bytes (or the reverse) matches neither layout's CRC.
  serialise(sample_record(5.6e5), bytes);
  bytes[4] = 1;
  EXPECT_EQ(deserialise(bytes, out), Status::kCorruptRecord);
}

TEST(CalibrationStore, AStoredVersion1RecordStaysActiveAndIntactUntilANewerOneIsWritten) {
  hal::StorageFake storage;
  std::uint8_t slot[kRecordSize];
  slot_with_version1(slot);
  std::memcpy(storage.slots[0].data(), slot, kRecordSize);
  CalibrationStore store(storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ASSERT_TRUE(store.has_active());
  EXPECT_EQ(store.active().write_counter, 7u);
  EXPECT_EQ(store.active().Ka[0], 560123.25);
  EXPECT_EQ(store.corrupt_slots(), 0u);
  // The new record goes to the other slot; the version-1 one stays byte for byte, as the
  // previous calibration a revert brings back.
  ASSERT_EQ(store.store(sample_record(5.6e5)), Status::kOk);
  EXPECT_EQ(std::memcmp(storage.slots[0].data(), kVersion1Record, kRecordSizeVersion1), 0);
  CalibrationStore reloaded(storage);
  ASSERT_EQ(reloaded.load(), Status::kOk);
  EXPECT_EQ(reloaded.active().write_counter, 8u);
  EXPECT_TRUE(has_temperature(reloaded.active()));
  ASSERT_TRUE(reloaded.has_previous());
  EXPECT_EQ(reloaded.previous().Ka[0], 560123.25);
  ASSERT_EQ(reloaded.revert(), Status::kOk);
  EXPECT_EQ(reloaded.active().Ka[0], 560123.25);
  EXPECT_FALSE(has_temperature(reloaded.active()));
}

TEST(CalibrationRecord, EverySingleBitFlipIsDetected) {
  std::uint8_t bytes[kRecordSize];
  serialise(sample_record(5.6e5), bytes);
  for (std::size_t byte = 0; byte < kRecordSize; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      std::uint8_t copy[kRecordSize];
      std::memcpy(copy, bytes, kRecordSize);
      copy[byte] = static_cast<std::uint8_t>(copy[byte] ^ (1u << bit));
      CalibrationRecord out;
      // A flip that raises the version field reads as a later layout; refused all the same.
      const Status expected = byte == 4 && ((2u ^ (1u << bit)) > 2u)
                                  ? Status::kUnsupportedRecordVersion
                              : byte == 5 ? Status::kUnsupportedRecordVersion
                                          : Status::kCorruptRecord;
      EXPECT_EQ(deserialise(copy, out), expected) << byte << ":" << bit;
    }
  }
}

TEST(CalibrationRecord, ACrcValidRecordWithNanIsRefused) {
  CalibrationRecord bad = sample_record(5.6e5);
  bad.Da[1] = std::nan("");
  std::uint8_t bytes[kRecordSize];
  serialise(bad, bytes);
  CalibrationRecord out;
  EXPECT_EQ(deserialise(bytes, out), Status::kCorruptRecord);
}

TEST(CalibrationStore, EmptyStorageHoldsNothingAndIsNotCorrupt) {
  hal::StorageFake storage;
  CalibrationStore store(storage);
  ASSERT_EQ(store.load(), Status::kOk);
  EXPECT_FALSE(store.has_active());
  EXPECT_EQ(store.corrupt_slots(), 0u);
}

TEST(CalibrationStore, NewestRecordWinsAndSurvivesReload) {
  hal::StorageFake storage;
  CalibrationStore store(storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);
  ASSERT_EQ(store.store(sample_record(2.0e5)), Status::kOk);
  ASSERT_EQ(store.store(sample_record(3.0e5)), Status::kOk);
  CalibrationStore reloaded(storage);
  ASSERT_EQ(reloaded.load(), Status::kOk);
  ASSERT_TRUE(reloaded.has_active());
  EXPECT_EQ(reloaded.active().Ka[0], 3.0e5);
  ASSERT_TRUE(reloaded.has_previous());
  EXPECT_EQ(reloaded.previous().Ka[0], 2.0e5);
  EXPECT_EQ(reloaded.active().write_counter, 3u);
}

// Power lost at every byte of a write: the calibration active before it is still there.
// (At offset kRecordSize every byte landed: the write is complete, only its report was lost.)
TEST(CalibrationStore, ATornStoreAtAnyByteKeepsThePreviousCalibration) {
  for (int offset = 0; offset < static_cast<int>(kRecordSize); ++offset) {
    hal::StorageFake storage;
    {
      CalibrationStore store(storage);
      ASSERT_EQ(store.load(), Status::kOk);
      ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);
      ASSERT_EQ(store.store(sample_record(2.0e5)), Status::kOk);
      storage.tear_at = offset;
      EXPECT_EQ(store.store(sample_record(3.0e5)), Status::kStorageFailed);
      ASSERT_TRUE(store.has_active());
      EXPECT_EQ(store.active().Ka[0], 2.0e5) << "offset " << offset;
    }
    CalibrationStore after_reboot(storage);
    ASSERT_EQ(after_reboot.load(), Status::kOk);
    ASSERT_TRUE(after_reboot.has_active()) << "offset " << offset;
    EXPECT_EQ(after_reboot.active().Ka[0], 2.0e5) << "offset " << offset;
  }
}

TEST(CalibrationStore, ATornRevertAtAnyByteEndsAtOneOfTheTwoRecords) {
  for (int offset = 0; offset <= static_cast<int>(kRecordSize); ++offset) {
    hal::StorageFake storage;
    CalibrationStore store(storage);
    ASSERT_EQ(store.load(), Status::kOk);
    ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);
    ASSERT_EQ(store.store(sample_record(2.0e5)), Status::kOk);
    storage.tear_at = offset;
    EXPECT_EQ(store.revert(), Status::kStorageFailed);
    CalibrationStore after_reboot(storage);
    ASSERT_EQ(after_reboot.load(), Status::kOk);
    ASSERT_TRUE(after_reboot.has_active()) << "offset " << offset;
    const double ka = after_reboot.active().Ka[0];
    EXPECT_TRUE(ka == 1.0e5 || ka == 2.0e5) << "offset " << offset;
    EXPECT_EQ(store.active().Ka[0], ka) << "the store's view matches the medium";
  }
}

TEST(CalibrationStore, ASteppedStoreChangesTheActiveRecordOnlyWhenItEnds) {
  hal::StorageFake storage;
  storage.bytes_per_step = 8;
  CalibrationStore store(storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);
  ASSERT_EQ(store.begin_store(sample_record(2.0e5)), Status::kOk);
  int steps = 0;
  Status status = Status::kBusy;
  while (status == Status::kBusy && steps < 1000) {
    EXPECT_TRUE(store.busy());
    EXPECT_EQ(store.active().Ka[0], 1.0e5) << "still the old record at step " << steps;
    EXPECT_EQ(store.begin_store(sample_record(3.0e5)), Status::kBusy) << "one write at a time";
    EXPECT_EQ(store.load(), Status::kBusy);
    status = store.step();
    ++steps;
  }
  ASSERT_EQ(status, Status::kOk);
  EXPECT_GE(steps, static_cast<int>(kRecordSize / 8));
  EXPECT_FALSE(store.busy());
  EXPECT_EQ(store.step(), Status::kBadState) << "nothing runs";
  EXPECT_EQ(store.active().Ka[0], 2.0e5);
  EXPECT_EQ(store.previous().Ka[0], 1.0e5);
}

TEST(CalibrationStore, PowerLostBetweenAnyTwoStepsKeepsThePreviousRecordOrTheNewOne) {
  for (int lost_after = 0; lost_after <= static_cast<int>(kRecordSize / 8) + 1; ++lost_after) {
    hal::StorageFake storage;
    storage.bytes_per_step = 8;
    {
      CalibrationStore store(storage);
      ASSERT_EQ(store.load(), Status::kOk);
      ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);
      ASSERT_EQ(store.store(sample_record(2.0e5)), Status::kOk);
      ASSERT_EQ(store.begin_store(sample_record(3.0e5)), Status::kOk);
      for (int k = 0; k < lost_after; ++k) store.step();
      storage.power_cycle();
    }
    CalibrationStore rebooted(storage);
    ASSERT_EQ(rebooted.load(), Status::kOk);
    ASSERT_TRUE(rebooted.has_active()) << "power lost after " << lost_after << " steps";
    const double active = rebooted.active().Ka[0];
    EXPECT_TRUE(active == 2.0e5 || active == 3.0e5) << lost_after;
    if (active == 2.0e5) {
      EXPECT_EQ(rebooted.active().write_counter, 2u);
    }
  }
}

// A torn revert leaves B's slot holding A's first bytes and B's tail; A is active again. A
// store in that slot whose record starts as B does (B's counter, B's values) and loses power
// part-way must not complete B from the tail the revert left: the store erases such a slot
// before writing a record there.
TEST(CalibrationStore, AStoreTornInASlotATornWriteLeftNeverCompletesTheRecordThere) {
  const CalibrationRecord a = sample_record(1.0e5);
  const CalibrationRecord b = sample_record(2.0e5);
  CalibrationRecord like_b = b;  // B's bytes up to its temperatures, which the cut never reaches
  like_b.temperature_max_c = 30.0f;
  constexpr int kRevertLanded = 100;  // past the counter and Ka
  constexpr std::size_t kStep = 4;
  const int steps_to_end = static_cast<int>(2 * kRecordSize / kStep) + 2;
  for (int lost_after = 0; lost_after <= steps_to_end; ++lost_after) {
    hal::StorageFake storage;
    bool ended = false;
    {
      CalibrationStore store(storage);
      ASSERT_EQ(store.load(), Status::kOk);
      ASSERT_EQ(store.store(a), Status::kOk);
      ASSERT_EQ(store.store(b), Status::kOk);
      storage.tear_at = kRevertLanded;
      ASSERT_EQ(store.revert(), Status::kStorageFailed);
      ASSERT_TRUE(store.has_active());
      ASSERT_EQ(store.active().Ka[0], a.Ka[0]);
      ASSERT_EQ(store.active().write_counter, 1u);
      ASSERT_EQ(store.corrupt_slots(), 1u);
      storage.bytes_per_step = kStep;
      ASSERT_EQ(store.begin_store(like_b), Status::kOk);
      for (int k = 0; k < lost_after && !ended; ++k) ended = store.step() == Status::kOk;
      storage.power_cycle();
    }
    CalibrationStore rebooted(storage);
    ASSERT_EQ(rebooted.load(), Status::kOk);
    ASSERT_TRUE(rebooted.has_active()) << "power lost after " << lost_after << " steps";
    if (ended) {
      EXPECT_EQ(rebooted.active().temperature_max_c, 30.0f) << lost_after;
    } else {
      EXPECT_EQ(rebooted.active().Ka[0], a.Ka[0])
          << "B came back, power lost after " << lost_after << " steps";
    }
  }
}

// Counters compare as serial numbers (they may wrap). A previous record half the range below
// the active one (only crafted slots hold such a pair): the revert's record must still be
// newer than the previous record that stays beside it, or the next boot would pick by slot.
TEST(CalibrationStore, ARevertIsNewerThanThePreviousRecordHalfTheCounterRangeBelow) {
  for (int i = 0; i < 6; ++i) {
    const std::uint32_t distance = 0x7FFFFFFEu + static_cast<std::uint32_t>(i % 3);
    const std::size_t previous_slot = static_cast<std::size_t>(i / 3);  // either slot
    hal::StorageFake storage;
    CalibrationRecord previous = sample_record(1.0e5);
    CalibrationRecord active = sample_record(2.0e5);
    previous.write_counter = 5;
    active.write_counter = 5u + distance;
    std::uint8_t bytes[kRecordSize];
    serialise(previous, bytes);
    std::memcpy(storage.slots[previous_slot].data(), bytes, kRecordSize);
    serialise(active, bytes);
    std::memcpy(storage.slots[1 - previous_slot].data(), bytes, kRecordSize);
    CalibrationStore store(storage);
    ASSERT_EQ(store.load(), Status::kOk);
    ASSERT_TRUE(store.has_previous());
    const double reverted_to = store.previous().Ka[0];
    ASSERT_EQ(store.revert(), Status::kOk) << "distance " << distance;
    EXPECT_EQ(store.active().Ka[0], reverted_to);
    CalibrationStore rebooted(storage);
    ASSERT_EQ(rebooted.load(), Status::kOk);
    ASSERT_TRUE(rebooted.has_active());
    EXPECT_EQ(rebooted.active().Ka[0], reverted_to);
    EXPECT_EQ(rebooted.active().write_counter, store.active().write_counter)
        << "the revert's record, not the previous one it copies: distance " << distance
        << ", previous in slot " << previous_slot;
  }
}

TEST(CalibrationStore, ASteppedEraseClearsTheOlderSlotFirst) {
  hal::StorageFake storage;
  storage.bytes_per_step = 16;
  CalibrationStore store(storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);
  ASSERT_EQ(store.store(sample_record(2.0e5)), Status::kOk);
  ASSERT_EQ(store.begin_erase(), Status::kOk);
  Status status = Status::kBusy;
  bool saw_only_active = false;
  for (int k = 0; k < 1000 && status == Status::kBusy; ++k) {
    status = store.step();
    if (status == Status::kBusy && store.has_active() && !store.has_previous()) {
      saw_only_active = true;
      EXPECT_EQ(store.active().Ka[0], 2.0e5) << "the active record goes last";
    }
  }
  ASSERT_EQ(status, Status::kOk);
  EXPECT_TRUE(saw_only_active);
  EXPECT_FALSE(store.has_active());
  EXPECT_FALSE(store.has_previous());
  ASSERT_EQ(store.load(), Status::kOk);
  EXPECT_FALSE(store.has_active());
  EXPECT_EQ(store.corrupt_slots(), 0u);
}

TEST(CalibrationStore, RevertBringsBackThePreviousRecord) {
  hal::StorageFake storage;
  CalibrationStore store(storage);
  ASSERT_EQ(store.load(), Status::kOk);
  EXPECT_EQ(store.revert(), Status::kBadState);
  ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);
  ASSERT_EQ(store.store(sample_record(2.0e5)), Status::kOk);
  ASSERT_EQ(store.revert(), Status::kOk);
  EXPECT_EQ(store.active().Ka[0], 1.0e5);
  CalibrationStore reloaded(storage);
  ASSERT_EQ(reloaded.load(), Status::kOk);
  EXPECT_EQ(reloaded.active().Ka[0], 1.0e5);
}

TEST(CalibrationStore, CorruptSlotIsCountedAndTheOtherUsed) {
  hal::StorageFake storage;
  CalibrationStore store(storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);  // slot 0
  ASSERT_EQ(store.store(sample_record(2.0e5)), Status::kOk);  // slot 1
  storage.slots[1][40] ^= 0x10;
  CalibrationStore reloaded(storage);
  ASSERT_EQ(reloaded.load(), Status::kOk);
  EXPECT_EQ(reloaded.corrupt_slots(), 1u);
  ASSERT_TRUE(reloaded.has_active());
  EXPECT_EQ(reloaded.active().Ka[0], 1.0e5);
}

TEST(CalibrationStore, EraseLeavesNothingAndFailedWritesReport) {
  hal::StorageFake storage;
  CalibrationStore store(storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);
  storage.fail_writes = true;
  EXPECT_EQ(store.store(sample_record(2.0e5)), Status::kStorageFailed);
  EXPECT_EQ(store.active().Ka[0], 1.0e5);
  EXPECT_EQ(store.erase(), Status::kStorageFailed);
  EXPECT_TRUE(store.has_active());
  storage.fail_writes = false;
  ASSERT_EQ(store.erase(), Status::kOk);
  CalibrationStore reloaded(storage);
  ASSERT_EQ(reloaded.load(), Status::kOk);
  EXPECT_FALSE(reloaded.has_active());
  storage.fail_reads = true;
  EXPECT_EQ(reloaded.load(), Status::kStorageFailed);
}

TEST(CalibrationRecord, OneValidationForStoreAndLoad) {
  EXPECT_EQ(validate(sample_record(5.6e5)), Status::kOk);
  CalibrationRecord bad[12];
  for (CalibrationRecord& r : bad) r = sample_record(5.6e5);
  bad[0].condition = std::nanf("");
  bad[1].sigma_Ka[2] = -1.0f;
  bad[2].sigma_Da[0] = -0.5f;
  bad[3].Ka[ka_index(1, 1)] = -5.6e5;  // a scale
  bad[4].residual_rms_ug = std::numeric_limits<float>::infinity();
  bad[5].temperature_min_c = std::nanf("");  // half a range
  bad[6].temperature_max_c = std::nanf("");
  bad[7].temperature_min_c = 30.0f;   // min above max
  bad[8].temperature_max_c = 250.0f;  // beyond the plausible range
  bad[9].temperature_min_c = -std::numeric_limits<float>::infinity();
  bad[10].residual_rms_ug = -1.0f;  // found by the storage fuzz target
  bad[11].condition = -3.0f;
  for (const CalibrationRecord& record : bad) {
    EXPECT_EQ(validate(record), Status::kCorruptRecord);
    std::uint8_t bytes[kRecordSize];
    serialise(record, bytes);
    CalibrationRecord out;
    EXPECT_EQ(deserialise(bytes, out), Status::kCorruptRecord) << "load refuses it";
    hal::StorageFake storage;
    CalibrationStore store(storage);
    ASSERT_EQ(store.load(), Status::kOk);
    EXPECT_EQ(store.store(record), Status::kCorruptRecord) << "and so does store";
    EXPECT_EQ(storage.writes, 0);
  }
}

// A load that fails part-way keeps what the store knew, and the store writes nothing until a
// load succeeds.
TEST(CalibrationStore, AFailedLoadKeepsWhatTheStoreKnewAndBlocksWrites) {
  hal::StorageFake storage;
  CalibrationStore store(storage);
  ASSERT_EQ(store.load(), Status::kOk);
  ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);
  ASSERT_EQ(store.store(sample_record(2.0e5)), Status::kOk);
  storage.fail_reads = true;
  EXPECT_EQ(store.load(), Status::kStorageFailed);
  EXPECT_FALSE(store.known());
  ASSERT_TRUE(store.has_active());
  EXPECT_EQ(store.active().Ka[0], 2.0e5);
  ASSERT_TRUE(store.has_previous());
  EXPECT_EQ(store.previous().Ka[0], 1.0e5);
  const int writes = storage.writes;
  EXPECT_EQ(store.store(sample_record(3.0e5)), Status::kStorageFailed);
  EXPECT_EQ(store.revert(), Status::kStorageFailed);
  EXPECT_EQ(storage.writes, writes) << "nothing written while the slots are unknown";
  storage.fail_reads = false;
  ASSERT_EQ(store.store(sample_record(3.0e5)), Status::kOk);
  EXPECT_EQ(store.active().write_counter, 3u);
}

// Rollback path 1: a write fails and the read that should recover the slots fails too; the
// retry must neither reuse a counter nor land on the active record.
TEST(CalibrationStore, AFailedWriteAndFailedRecoveryReadThenARetryDoesNotRollBack) {
  hal::StorageFake storage;
  {
    CalibrationStore store(storage);
    ASSERT_EQ(store.load(), Status::kOk);
    ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);  // slot 0, counter 1
    ASSERT_EQ(store.store(sample_record(2.0e5)), Status::kOk);  // slot 1, counter 2
    storage.tear_at = 30;                                       // the write to slot 0 is torn...
    storage.fail_reads = true;                                  // ...and the recovery read fails
    EXPECT_EQ(store.store(sample_record(3.0e5)), Status::kStorageFailed);
    ASSERT_TRUE(store.has_active());
    EXPECT_EQ(store.active().Ka[0], 2.0e5);
    storage.fail_reads = false;
    ASSERT_EQ(store.store(sample_record(4.0e5)), Status::kOk);  // the retry
    EXPECT_EQ(store.active().write_counter, 3u);
  }
  CalibrationStore after_reboot(storage);
  ASSERT_EQ(after_reboot.load(), Status::kOk);
  ASSERT_TRUE(after_reboot.has_active());
  EXPECT_EQ(after_reboot.active().Ka[0], 4.0e5) << "the newest calibration wins after a reboot";
  ASSERT_TRUE(after_reboot.has_previous());
  EXPECT_EQ(after_reboot.previous().Ka[0], 2.0e5) << "the record active before is kept";
}

// A factory reset after a boot whose read failed: the store does not know which slot is
// active, so it must read the medium before erasing, or a torn erase may hit the active
// record first (found by the app fuzz target).
TEST(CalibrationStore, AnEraseAfterAFailedBootReadReadsFirstAndKeepsTheActiveRecordIfTorn) {
  for (int tear = 0; tear < static_cast<int>(kRecordSize); tear += 7) {
    hal::StorageFake storage;
    {
      CalibrationStore store(storage);
      ASSERT_EQ(store.load(), Status::kOk);
      ASSERT_EQ(store.store(sample_record(1.0e5)), Status::kOk);  // slot 0, counter 1
    }
    CalibrationStore store(storage);  // a reboot whose read fails
    storage.fail_reads = true;
    ASSERT_EQ(store.load(), Status::kStorageFailed);
    const int writes = storage.writes;
    EXPECT_EQ(store.erase(), Status::kStorageFailed) << "the slots cannot be read";
    EXPECT_EQ(storage.writes, writes) << "nothing erased while the slots are unknown";
    storage.fail_reads = false;
    storage.tear_at = tear;
    EXPECT_EQ(store.erase(), Status::kStorageFailed) << "tear at " << tear;
    CalibrationStore after_reboot(storage);
    ASSERT_EQ(after_reboot.load(), Status::kOk);
    ASSERT_TRUE(after_reboot.has_active()) << "tear at " << tear;
    EXPECT_EQ(after_reboot.active().Ka[0], 1.0e5);
  }
}

}  // namespace
}  // namespace psocal::firmware
