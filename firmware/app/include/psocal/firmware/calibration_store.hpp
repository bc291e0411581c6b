// Two-slot storage of calibration records: a write, torn at any byte, never loses the
// calibration that was active before it.
//
// Each write goes to the slot that does not hold the active record, with a write counter one
// above it; the newest valid record is active, the other valid one is the previous. A slot
// that a torn write left corrupt is erased before a record is written to it, so no later
// torn write can complete an older record from the bytes it left.
//
// No rollback: the store writes only while it knows what both slots hold (after a load() that
// read them both). A load that fails part-way keeps what the store last knew, and store() and
// revert() first retry the load and refuse (kStorageFailed) while it still fails, so a write
// never lands on the active record with a lower counter than it.
//
// Writes are incremental: begin_store(), begin_revert() or begin_erase() start one, step()
// advances it with bounded work, so a slow erase never blocks the caller's poll loop. What
// the store reports as active changes only once a write has ended and read back intact.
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

  /// Starts storing `record` as the new active one (its write_counter is set here); step()
  /// finishes it. kOk: started; kCorruptRecord when the record fails validate() (the checks
  /// load() applies); kBusy while another write runs; kStorageFailed when the slots are not
  /// known and a load still fails, or the medium refuses at once. On any failure the active
  /// record is unchanged.
  Status begin_store(CalibrationRecord record);
  /// Starts making the previous record active again (written anew with a higher counter over
  /// the current one). kBadState when there is no previous record; otherwise as begin_store().
  Status begin_revert();
  /// Starts erasing both slots, older first. kBusy while another write runs; kStorageFailed
  /// when the medium refuses at once, or cannot be read after a failed load() (the order
  /// needs the active slot known).
  Status begin_erase();
  /// Advances the running write with bounded work (never waiting for the medium). kBusy while
  /// it runs, then its outcome once: kOk (active() and previous() describe the slots now), or
  /// kStorageFailed on a write error or a slot not reading back identical, after which the
  /// store knows what the medium holds (the active record as before a store or revert).
  /// kBadState when no write runs.
  Status step();
  /// True while a write begun runs.
  bool busy() const { return operation_ != Operation::kNone; }

  /// Blocking forms (begin, then step to the end) for tools and tests; a poll loop steps.
  Status store(CalibrationRecord record);
  Status revert();
  Status erase();

 private:
  enum class Operation : std::uint8_t {
    kNone,
    kClearThenStore,  ///< Erasing a slot a torn write left dirty, then kStore.
    kStore,
    kRevert,
    kErase,
  };

  /// Starts writing bytes_ to `slot`.
  Status begin_slot(int slot);
  /// Steps a blocking form's write to its end.
  Status finish(Status begun);
  /// After a failed write to `slot`: that slot is unknown now, re-read what the medium holds.
  void recover(int slot);

  hal::Storage& storage_;
  CalibrationRecord records_[hal::kStorageSlots]{};
  int active_slot_ = -1;
  int previous_slot_ = -1;
  std::uint32_t corrupt_slots_ = 0;
  bool dirty_[hal::kStorageSlots] = {false, false};  ///< Neither erased nor a valid record.
  bool known_ = false;
  // The write running: what, to which slot, the bytes the medium is given (they must stay
  // put until it ends), and for an erase the slot that comes next.
  Operation operation_ = Operation::kNone;
  int target_ = -1;
  int erase_next_ = -1;
  CalibrationRecord writing_{};
  std::uint8_t bytes_[kRecordSize]{};
};

}  // namespace psocal::firmware
