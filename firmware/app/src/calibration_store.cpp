#include "psocal/firmware/calibration_store.hpp"

#include "byte_layout.hpp"

#include <cstring>

namespace psocal::firmware {
namespace {

bool erased(const std::uint8_t (&bytes)[kRecordSize]) { return layout::erased(bytes, kRecordSize); }

}  // namespace

Status CalibrationStore::load() {
  if (busy()) return Status::kBusy;
  if (storage_.slot_size() < kRecordSize) return Status::kStorageFailed;
  // Both slots are read into locals first: a read failing part-way changes nothing.
  CalibrationRecord records[hal::kStorageSlots]{};
  bool valid[hal::kStorageSlots] = {false, false};
  bool dirty[hal::kStorageSlots] = {false, false};
  std::uint32_t corrupt = 0;
  for (std::size_t slot = 0; slot < hal::kStorageSlots; ++slot) {
    std::uint8_t bytes[kRecordSize];
    if (storage_.read(slot, bytes, kRecordSize) != hal::Result::kOk) {
      known_ = false;
      return Status::kStorageFailed;
    }
    valid[slot] = deserialise(bytes, records[slot]) == Status::kOk;
    dirty[slot] = !valid[slot] && !erased(bytes);
    if (dirty[slot]) ++corrupt;
  }
  active_slot_ = -1;
  previous_slot_ = -1;
  corrupt_slots_ = corrupt;
  for (std::size_t slot = 0; slot < hal::kStorageSlots; ++slot) dirty_[slot] = dirty[slot];
  for (std::size_t slot = 0; slot < hal::kStorageSlots; ++slot) records_[slot] = records[slot];
  if (valid[0] && valid[1]) {
    const bool first_newer =
        layout::newer_counter(records_[0].write_counter, records_[1].write_counter);
    active_slot_ = first_newer ? 0 : 1;
    previous_slot_ = first_newer ? 1 : 0;
  } else if (valid[0] || valid[1]) {
    active_slot_ = valid[0] ? 0 : 1;
  }
  known_ = true;
  return Status::kOk;
}

void CalibrationStore::recover(int slot) {
  if (previous_slot_ == slot) previous_slot_ = -1;
  if (active_slot_ == slot) active_slot_ = -1;
  known_ = false;
  load();  // whatever the medium holds now; on failure known_ stays false and writes wait
}

Status CalibrationStore::begin_slot(int slot) {
  target_ = slot;
  const hal::Result result =
      storage_.begin_write(static_cast<std::size_t>(slot), bytes_, kRecordSize);
  if (result == hal::Result::kOk) return Status::kOk;
  operation_ = Operation::kNone;
  if (result == hal::Result::kBusy) return Status::kBusy;
  recover(slot);  // the medium may have started on the slot before refusing
  return Status::kStorageFailed;
}

Status CalibrationStore::begin_store(CalibrationRecord record) {
  if (busy()) return Status::kBusy;
  if (validate(record) != Status::kOk) return Status::kCorruptRecord;
  if (!known_ && load() != Status::kOk) return Status::kStorageFailed;
  record.write_counter = has_active() ? active().write_counter + 1u : 1u;
  writing_ = record;
  const int target = active_slot_ == 0 ? 1 : 0;
  if (dirty_[target]) {
    // The slot holds what a torn write left: an older record's tail behind another write's
    // bytes. Written over in place, a write torn again could complete that older record (with
    // the counter this one reuses), so the slot is erased first.
    std::memset(bytes_, 0xFF, kRecordSize);
    operation_ = Operation::kClearThenStore;
  } else {
    serialise(writing_, bytes_);
    operation_ = Operation::kStore;
  }
  return begin_slot(target);
}

Status CalibrationStore::begin_revert() {
  if (busy()) return Status::kBusy;
  if (!known_ && load() != Status::kOk) return Status::kStorageFailed;
  if (!has_previous()) return Status::kBadState;
  // Overwrite the active slot: if this write is torn, the previous record (the one we are
  // reverting to) is the newest valid one left, which is the outcome asked for.
  writing_ = previous();
  // Newer than the previous record, which stays: one above the active one, unless the two
  // are so far apart (half the counter's range, only in crafted slots) that it would not be.
  const std::uint32_t above_active = active().write_counter + 1u;
  writing_.write_counter = layout::newer_counter(above_active, previous().write_counter)
                               ? above_active
                               : previous().write_counter + 1u;
  serialise(writing_, bytes_);
  operation_ = Operation::kRevert;
  return begin_slot(active_slot_);
}

Status CalibrationStore::begin_erase() {
  if (busy()) return Status::kBusy;
  // The order below keeps the active record through a failure midway only if the store knows
  // which slot is active: after a failed read it must read the medium again first.
  if (!known_ && load() != Status::kOk) return Status::kStorageFailed;
  std::memset(bytes_, 0xFF, kRecordSize);
  // The slot that is not active goes first, so a failure midway leaves the active record.
  erase_next_ = active_slot_ == 0 ? 0 : 1;
  operation_ = Operation::kErase;
  return begin_slot(active_slot_ == 0 ? 1 : 0);
}

Status CalibrationStore::step() {
  if (!busy()) return Status::kBadState;
  const hal::Result result = storage_.step_write();
  if (result == hal::Result::kBusy) return Status::kBusy;
  const int slot = target_;
  std::uint8_t check[kRecordSize];
  if (result != hal::Result::kOk ||
      storage_.read(static_cast<std::size_t>(slot), check, kRecordSize) != hal::Result::kOk ||
      std::memcmp(bytes_, check, kRecordSize) != 0) {
    // The target slot is now unknown, the other is untouched: re-read what the medium holds.
    operation_ = Operation::kNone;
    recover(slot);
    return Status::kStorageFailed;
  }
  switch (operation_) {
    case Operation::kClearThenStore: {
      dirty_[slot] = false;
      serialise(writing_, bytes_);
      operation_ = Operation::kStore;
      const Status begun = begin_slot(slot);
      return begun == Status::kOk ? Status::kBusy : Status::kStorageFailed;
    }
    case Operation::kStore:
      records_[slot] = writing_;
      previous_slot_ = active_slot_;
      active_slot_ = slot;
      break;
    case Operation::kRevert: records_[slot] = writing_; break;
    case Operation::kErase:
      if (active_slot_ == slot) active_slot_ = -1;
      if (previous_slot_ == slot) previous_slot_ = -1;
      dirty_[slot] = false;
      if (erase_next_ >= 0) {
        const int next = erase_next_;
        erase_next_ = -1;
        const Status begun = begin_slot(next);
        return begun == Status::kOk ? Status::kBusy : Status::kStorageFailed;
      }
      known_ = true;  // both slots were just written erased
      break;
    case Operation::kNone: break;
  }
  operation_ = Operation::kNone;
  return Status::kOk;
}

Status CalibrationStore::finish(Status begun) {
  if (begun != Status::kOk) return begun;
  Status status = step();
  while (status == Status::kBusy) status = step();
  return status;
}

Status CalibrationStore::store(CalibrationRecord record) { return finish(begin_store(record)); }
Status CalibrationStore::revert() { return finish(begin_revert()); }
Status CalibrationStore::erase() { return finish(begin_erase()); }

}  // namespace psocal::firmware
