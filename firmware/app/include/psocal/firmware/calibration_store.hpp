// Two-slot storage of calibration records: a write, torn at any byte, never loses the
// calibration that was active before it.
//
// Each write goes to the slot that does not hold the active record, with a write counter one
// above it; the newest valid record is active, the other valid one is the previous.
//
// No rollback: the store writes only while it knows what both slots hold (after a load() that
// read them both). A load that fails part-way keeps what the store last knew, and store() and
// revert() first retry the load and refuse (kStorageFailed) while it still fails, so a write
// never lands on the active record with a lower counter than it.
#pragma once

#include "psocal/firmware/calibration_record.hpp"
#include "psocal/hal/storage.hpp"

namespace psocal::firmware {

class CalibrationStore {
 public:
  explicit CalibrationStore(hal::Storage& storage) : storage_(storage) {}
  CalibrationStore(const CalibrationStore&) = delete;
  CalibrationStore& operator=(const CalibrationStore&) = delete;

  /// Reads both slots and picks the active record. kOk with or without a record (see
  /// has_active()); kStorageFailed when the medium cannot be read or a slot is too small, in
  /// which case what the store knew before (active, previous) is kept and writes are refused
  /// until a load succeeds.
  Status load();
  /// True after a load() (or erase()) that succeeded and no write left a slot unknown since.
  bool known() const { return known_; }
  /// True when a valid record is active.
  bool has_active() const { return active_slot_ >= 0; }
  /// True when the other slot holds a valid, older record.
  bool has_previous() const { return previous_slot_ >= 0; }
  /// The active record (valid when has_active()).
  const CalibrationRecord& active() const { return records_[active_slot_ < 0 ? 0 : active_slot_]; }
  /// The previous record (valid when has_previous()).
  const CalibrationRecord& previous() const {
    return records_[previous_slot_ < 0 ? 0 : previous_slot_];
  }
  /// Slots found corrupt (not erased, but failing their checks) by the last load().
  std::uint32_t corrupt_slots() const { return corrupt_slots_; }

  /// Stores `record` as the new active one (its write_counter is set here). kCorruptRecord
  /// when the record fails validate() (the checks load() applies); kStorageFailed when the
  /// slots are not known and a load still fails, or on a write error or a slot not reading
  /// back identical. On any failure the active record is unchanged.
  Status store(CalibrationRecord record);
  /// Makes the previous record active again (written anew with a higher counter over the
  /// current one). kBadState when there is no previous record; kStorageFailed as store().
  Status revert();
  /// Erases both slots, older first. kStorageFailed on a write error.
  Status erase();

 private:
  Status write_slot(int slot, const CalibrationRecord& record);
  /// After a failed write to `slot`: that slot is unknown now, re-read what the medium holds.
  void recover(int slot);

  hal::Storage& storage_;
  CalibrationRecord records_[hal::kStorageSlots]{};
  int active_slot_ = -1;
  int previous_slot_ = -1;
  std::uint32_t corrupt_slots_ = 0;
  bool known_ = false;
};

}  // namespace psocal::firmware
