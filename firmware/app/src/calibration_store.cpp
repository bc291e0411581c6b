#include "psocal/firmware/calibration_store.hpp"

#include <cstring>

namespace psocal::firmware {
namespace {

bool erased(const std::uint8_t (&bytes)[kRecordSize]) {
  for (std::uint8_t b : bytes) {
    if (b != 0xFF) return false;
  }
  return true;
}

}  // namespace

Status CalibrationStore::load() {
  if (storage_.slot_size() < kRecordSize) return Status::kStorageFailed;
  // Both slots are read into locals first: a read failing part-way changes nothing.
  CalibrationRecord records[hal::kStorageSlots]{};
  bool valid[hal::kStorageSlots] = {false, false};
  std::uint32_t corrupt = 0;
  for (std::size_t slot = 0; slot < hal::kStorageSlots; ++slot) {
    std::uint8_t bytes[kRecordSize];
    if (storage_.read(slot, bytes, kRecordSize) != hal::Result::kOk) {
      known_ = false;
      return Status::kStorageFailed;
    }
    valid[slot] = deserialise(bytes, records[slot]) == Status::kOk;
    if (!valid[slot] && !erased(bytes)) ++corrupt;
  }
  active_slot_ = -1;
  previous_slot_ = -1;
  corrupt_slots_ = corrupt;
  for (std::size_t slot = 0; slot < hal::kStorageSlots; ++slot) records_[slot] = records[slot];
  if (valid[0] && valid[1]) {
    // Serial-number comparison, so the counter may wrap.
    const bool first_newer =
        static_cast<std::int32_t>(records_[0].write_counter - records_[1].write_counter) > 0;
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

Status CalibrationStore::write_slot(int slot, const CalibrationRecord& record) {
  std::uint8_t bytes[kRecordSize];
  serialise(record, bytes);
  const std::size_t index = static_cast<std::size_t>(slot);
  if (storage_.write(index, bytes, kRecordSize) != hal::Result::kOk) return Status::kStorageFailed;
  std::uint8_t check[kRecordSize];
  if (storage_.read(index, check, kRecordSize) != hal::Result::kOk ||
      std::memcmp(bytes, check, kRecordSize) != 0) {
    return Status::kStorageFailed;
  }
  return Status::kOk;
}

Status CalibrationStore::store(CalibrationRecord record) {
  if (validate(record) != Status::kOk) return Status::kCorruptRecord;
  if (!known_ && load() != Status::kOk) return Status::kStorageFailed;
  const int target = active_slot_ == 0 ? 1 : 0;
  record.write_counter = has_active() ? active().write_counter + 1u : 1u;
  const Status status = write_slot(target, record);
  if (status != Status::kOk) {
    // The target slot is now unknown, the other is untouched: re-read what the medium holds.
    recover(target);
    return status;
  }
  records_[target] = record;
  previous_slot_ = active_slot_;
  active_slot_ = target;
  return Status::kOk;
}

Status CalibrationStore::revert() {
  if (!known_ && load() != Status::kOk) return Status::kStorageFailed;
  if (!has_previous()) return Status::kBadState;
  // Overwrite the active slot: if this write is torn, the previous record (the one we are
  // reverting to) is the newest valid one left, which is the outcome asked for.
  CalibrationRecord record = previous();
  record.write_counter = active().write_counter + 1u;
  const int target = active_slot_;
  const Status status = write_slot(target, record);
  if (status != Status::kOk) {
    recover(target);
    return status;
  }
  records_[target] = record;
  return Status::kOk;
}

Status CalibrationStore::erase() {
  std::uint8_t blank[kRecordSize];
  std::memset(blank, 0xFF, kRecordSize);
  // The slot that is not active goes first, so a failure midway leaves the active record.
  const int order[2] = {active_slot_ == 0 ? 1 : 0, active_slot_ == 0 ? 0 : 1};
  for (int slot : order) {
    if (storage_.write(static_cast<std::size_t>(slot), blank, kRecordSize) != hal::Result::kOk) {
      recover(slot);  // whatever survived is what is there now
      return Status::kStorageFailed;
    }
  }
  active_slot_ = -1;
  previous_slot_ = -1;
  known_ = true;  // both slots were just written erased
  return Status::kOk;
}

}  // namespace psocal::firmware
