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
  return r;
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
      EXPECT_EQ(deserialise(copy, out), Status::kCorruptRecord) << byte << ":" << bit;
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
  CalibrationRecord bad[7] = {sample_record(5.6e5), sample_record(5.6e5), sample_record(5.6e5),
                              sample_record(5.6e5), sample_record(5.6e5), sample_record(5.6e5),
                              sample_record(5.6e5)};
  bad[0].condition = std::nanf("");
  bad[1].sigma_Ka[2] = -1.0f;
  bad[2].sigma_Da[0] = -0.5f;
  bad[3].Ka[3] = -5.6e5;
  bad[4].residual_rms_ug = std::numeric_limits<float>::infinity();
  bad[5].residual_rms_ug = -1.0f;  // found by the storage fuzz target
  bad[6].condition = -3.0f;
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
    storage.tear_at = 30;       // the write to slot 0 is torn...
    storage.fail_reads = true;  // ...and the recovery read fails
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

}  // namespace
}  // namespace psocal::firmware
