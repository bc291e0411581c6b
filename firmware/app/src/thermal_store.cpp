#include "psocal/firmware/thermal_store.hpp"

#include "byte_layout.hpp"

#include <cstring>

namespace psocal::firmware {
namespace {

// The fit's data: the points of the record in the store's buffer, and its results written
// there. Made for each step (the store itself stays a plain class).
class RecordBytes final : public ThermalFitData<double> {
 public:
  explicit RecordBytes(std::uint8_t (&bytes)[kThermalRecordSize]) : bytes_(bytes) {}
  ThermalPoint<double> point(std::size_t i) const override {
    return fit_point(point_in(bytes_, i));
  }
  double temperature(std::size_t i) const override { return temperature_in(bytes_, i); }
  void put(int parameter, int order, const double (&coefficient)[kMaxThermalOrder + 1]) override {
    put_parameter(bytes_, parameter, order, coefficient);
  }

 private:
  std::uint8_t (&bytes_)[kThermalRecordSize];
};

}  // namespace

Status ThermalStore::load() {
  if (busy()) return Status::kBusy;
  if (storage_ == nullptr || storage_->slot_size() < kThermalRecordSize)
    return Status::kStorageFailed;
  // First pass: which slots hold a valid model and their counters; the second decodes the
  // newest. Nothing changes until both passes succeed.
  bool valid[hal::kStorageSlots] = {false, false};
  bool dirty[hal::kStorageSlots] = {false, false};
  std::uint32_t counter[hal::kStorageSlots] = {0, 0};
  std::uint32_t corrupt = 0;
  ThermalFault fault = ThermalFault::kNone;
  ThermalRecord decoded;
  for (std::size_t slot = 0; slot < hal::kStorageSlots; ++slot) {
    if (storage_->read(slot, bytes_, kThermalRecordSize) != hal::Result::kOk) {
      known_ = false;
      return Status::kStorageFailed;
    }
    ThermalFault slot_fault = ThermalFault::kNone;
    valid[slot] = deserialise(bytes_, decoded, &slot_fault) == Status::kOk;
    counter[slot] = decoded.write_counter;
    if (slot_fault != ThermalFault::kNone) fault = slot_fault;
    dirty[slot] = !valid[slot] && !layout::erased(bytes_, kThermalRecordSize);
    if (dirty[slot]) ++corrupt;
  }
  int winner = -1;
  if (valid[0] && valid[1]) {
    winner = layout::newer_counter(counter[0], counter[1]) ? 0 : 1;
  } else if (valid[0] || valid[1]) {
    winner = valid[0] ? 0 : 1;
  }
  if (winner >= 0) {
    if (storage_->read(static_cast<std::size_t>(winner), bytes_, kThermalRecordSize) !=
            hal::Result::kOk ||
        deserialise(bytes_, decoded) != Status::kOk) {
      known_ = false;
      return Status::kStorageFailed;
    }
    keep(decoded);  // bytes_ holds its slot's bytes: its points are read from there
  }
  active_slot_ = winner;
  corrupt_slots_ = corrupt;
  for (std::size_t slot = 0; slot < hal::kStorageSlots; ++slot) dirty_[slot] = dirty[slot];
  last_fault_ = fault;
  known_ = true;
  return Status::kOk;
}

bool holds(const ThermalActive& active, const CalibrationRecord& record) {
  ThermalRecordPoint point;
  if (!point_of(record, point)) return false;
  const std::uint32_t digest = point_digest(point);
  for (std::size_t i = 0; i < active.count && i < kThermalRecordPoints; ++i) {
    if (active.point_digests[i] == digest) return true;
  }
  return false;
}

void ThermalStore::keep(const ThermalRecord& record) {
  active_.write_counter = record.write_counter;
  active_.model = record.model;
  active_.count = record.count;
  for (std::size_t i = 0; i < kThermalRecordPoints; ++i) {
    active_.point_digests[i] = i < record.count ? point_digest(record.points[i]) : 0u;
  }
}

Status ThermalStore::active_record(ThermalRecord& out) const {
  if (busy()) return Status::kBusy;
  if (!has_active()) return Status::kBadState;
  if (!known_) return Status::kStorageFailed;  // a failed load may have left another slot here
  ThermalRecord decoded;
  if (deserialise(bytes_, decoded) != Status::kOk ||
      decoded.write_counter != active_.write_counter) {
    return Status::kStorageFailed;
  }
  out = decoded;
  return Status::kOk;
}

void ThermalStore::recover() {
  known_ = false;
  if (load() != Status::kOk) active_slot_ = -1;  // unknown: nothing applied, writes wait
}

Status ThermalStore::begin_slot(int slot, const std::uint8_t* data) {
  target_ = slot;
  const hal::Result result = storage_->begin_write(
      static_cast<std::size_t>(slot), data != nullptr ? data : bytes_, kThermalRecordSize);
  if (result == hal::Result::kOk) return Status::kOk;
  operation_ = Operation::kNone;
  if (result == hal::Result::kBusy) {
    // Nothing started; bytes_ holds the refused write's bytes: the active slot's go back.
    if (has_active() && storage_->read(static_cast<std::size_t>(active_slot_), bytes_,
                                       kThermalRecordSize) != hal::Result::kOk) {
      known_ = false;
    }
    return Status::kBusy;
  }
  recover();  // the medium may have started on the slot before refusing
  return Status::kStorageFailed;
}

Status ThermalStore::begin_store(const ThermalRecord& record) {
  if (busy()) return Status::kBusy;
  if (check(record) != ThermalFault::kNone) return Status::kInvalidThermalModel;
  if (storage_ == nullptr || (!known_ && load() != Status::kOk)) return Status::kStorageFailed;
  ThermalRecord writing = record;
  for (std::size_t i = writing.count; i < kThermalRecordPoints; ++i) writing.points[i] = {};
  writing.write_counter = has_active() ? active_.write_counter + 1u : 1u;
  // From here bytes_ holds the write's bytes, not the active record's: a write that fails
  // re-reads the medium (recover()), which puts them back.
  serialise(writing, bytes_);
  expected_crc_ = layout::get_u32(bytes_ + kThermalRecordSize - 4);
  return begin_record_write();
}

Status ThermalStore::begin_record_write() {
  const int target = active_slot_ == 0 ? 1 : 0;
  if (!dirty_[target]) {
    operation_ = Operation::kStore;
    return begin_slot(target);
  }
  // As CalibrationStore::begin_store(): written over in place, a write torn again could
  // complete an older model from the bytes the torn write left. bytes_ holds the model, so
  // the erased bytes come from flash.
  operation_ = Operation::kClearThenStore;
  return begin_slot(target, layout::kErasedBlock<kThermalRecordSize>.bytes);
}

Status ThermalStore::begin_erase() {
  if (busy()) return Status::kBusy;
  // As CalibrationStore::begin_erase(): the order protects the active model only when known.
  if (storage_ == nullptr || (!known_ && load() != Status::kOk)) return Status::kStorageFailed;
  std::memset(bytes_, 0xFF, kThermalRecordSize);
  erase_next_ = active_slot_ == 0 ? 0 : 1;
  operation_ = Operation::kErase;
  return begin_slot(active_slot_ == 0 ? 1 : 0);
}

bool ThermalStore::reads_back(int slot) {
  if (operation_ == Operation::kClearThenStore) {
    // bytes_ holds the model still to be written: the header is read back, which is what a
    // reader looks at first (a slot whose header is erased is never a model).
    std::uint8_t header[layout::kHeaderSize];
    return storage_->read(static_cast<std::size_t>(slot), header, sizeof header) ==
               hal::Result::kOk &&
           layout::erased(header, sizeof header);
  }
  // Read back into the write's own buffer (no second 1.2 KiB copy): an erase must read
  // erased, a store must read a record that passes every check with the CRC written; its
  // model becomes active_, and bytes_ then holds the active slot's bytes again.
  if (storage_->read(static_cast<std::size_t>(slot), bytes_, kThermalRecordSize) !=
      hal::Result::kOk) {
    return false;
  }
  if (operation_ == Operation::kErase) return layout::erased(bytes_, kThermalRecordSize);
  ThermalRecord decoded;
  if (layout::get_u32(bytes_ + kThermalRecordSize - 4) != expected_crc_ ||
      deserialise(bytes_, decoded) != Status::kOk) {
    return false;
  }
  keep(decoded);
  return true;
}

Status ThermalStore::step() {
  if (operation_ != Operation::kStore && operation_ != Operation::kErase &&
      operation_ != Operation::kClearThenStore) {
    return Status::kBadState;
  }
  const hal::Result result = storage_->step_write();
  if (result == hal::Result::kBusy) return Status::kBusy;
  const int slot = target_;
  if (result != hal::Result::kOk || !reads_back(slot)) {
    operation_ = Operation::kNone;
    recover();
    return Status::kStorageFailed;
  }
  if (operation_ == Operation::kClearThenStore) {
    dirty_[slot] = false;
    operation_ = Operation::kStore;
    return begin_slot(slot) == Status::kOk ? Status::kBusy : Status::kStorageFailed;
  }
  if (operation_ == Operation::kStore) {
    active_slot_ = slot;
  } else if (operation_ == Operation::kErase) {
    if (active_slot_ == slot) active_slot_ = -1;
    dirty_[slot] = false;
    if (erase_next_ >= 0) {
      const int next = erase_next_;
      erase_next_ = -1;
      const Status begun = begin_slot(next);
      return begun == Status::kOk ? Status::kBusy : Status::kStorageFailed;
    }
    known_ = true;
  }
  operation_ = Operation::kNone;
  return Status::kOk;
}

Status ThermalStore::begin_refit(const ThermalRecord& record) {
  if (operation_ == Operation::kFitted) operation_ = Operation::kNone;
  if (busy()) return Status::kBusy;
  if (storage_ == nullptr || (!known_ && load() != Status::kOk)) return Status::kStorageFailed;
  if (record.count == 0) return Status::kTooFewPoses;  // refit()'s statuses
  if (record.count > kThermalRecordPoints) return Status::kCapacityExceeded;
  // From here bytes_ holds the record being fitted, not the active record's bytes: a fit
  // that ends without a write puts them back (restore()). No CRC yet: seal() adds it.
  serialise_fields(record, bytes_);
  return begin_fit();
}

Status ThermalStore::begin_refit(Edit edit, const ThermalRecordPoint& point) {
  const bool fitted = operation_ == Operation::kFitted;
  if (!fitted) {
    if (busy()) return Status::kBusy;
    if (!has_active()) return Status::kBadState;
    // bytes_ hold the active slot's bytes only while the slots are known (active_record()).
    if (!known_ || counter_in(bytes_) != active_.write_counter) return Status::kStorageFailed;
  }
  const Status edited = edit == Edit::kPlace ? place_in(bytes_, point) : remove_in(bytes_, point);
  if (edited != Status::kOk) return edited;  // nothing changed
  operation_ = Operation::kNone;
  return begin_fit();
}

Status ThermalStore::begin_fit() {
  const std::uint8_t count = count_in(bytes_);
  const double reference_c = reference_in(bytes_);
  const Status begun = fit_.begin(count, stored_fit_config(count, reference_c));
  if (begun != Status::kOk) {
    restore();
    return begun;
  }
  fit_checked_ = false;
  operation_ = Operation::kRefit;
  return Status::kOk;
}

Status ThermalStore::step_refit() {
  if (operation_ != Operation::kRefit) return Status::kBadState;
  if (fit_checked_) {  // apart from the check: the caller's next work gets a poll of its own
    operation_ = Operation::kFitted;
    return Status::kOk;
  }
  Status status = Status::kOk;
  if (fit_.running()) {
    RecordBytes data(bytes_);
    status = fit_.step(data);
    if (status == Status::kBusy) return status;
    if (status == Status::kOk) {
      put_range(bytes_, fit_.reference_c(), fit_.min_c(), fit_.max_c(),
                static_cast<std::uint8_t>(fit_.count()));
      return Status::kBusy;  // the check has a step of its own
    }
  } else {
    // refit_stored()'s check of the result.
    ThermalRecord result;
    if (decode_fields(bytes_, result) == Status::kOk) {
      fit_checked_ = true;
      return Status::kBusy;
    }
    status = Status::kInvalidThermalModel;
  }
  operation_ = Operation::kNone;
  restore();
  return status;
}

std::size_t ThermalStore::matches(const ThermalRecordPoint& point) const {
  const bool active_bytes = !busy() && known_ && has_active();
  if (operation_ != Operation::kFitted && !active_bytes) return 0;
  return matches_in(bytes_, point);
}

Status ThermalStore::store_fitted() {
  if (operation_ != Operation::kFitted) return Status::kBadState;
  // bytes_ hold the record serialise() wrote (points past the count zero) with the model
  // step_refit() checked: begin_store()'s bytes but for the counter and the CRC.
  seal(bytes_, has_active() ? active_.write_counter + 1u : 1u);
  expected_crc_ = layout::get_u32(bytes_ + kThermalRecordSize - 4);
  return begin_record_write();
}

void ThermalStore::cancel_refit() {
  if (!refitting()) return;
  fit_.abort();
  operation_ = Operation::kNone;
  restore();
}

void ThermalStore::restore() {
  if (has_active() && storage_->read(static_cast<std::size_t>(active_slot_), bytes_,
                                     kThermalRecordSize) != hal::Result::kOk) {
    known_ = false;
  }
}

Status ThermalStore::finish(Status begun) {
  if (begun != Status::kOk) return begun;
  Status status = step();
  while (status == Status::kBusy) status = step();
  return status;
}

Status ThermalStore::store(const ThermalRecord& record) { return finish(begin_store(record)); }
Status ThermalStore::erase() { return finish(begin_erase()); }

}  // namespace psocal::firmware
