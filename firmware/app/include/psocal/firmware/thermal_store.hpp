// Two-slot storage of the thermal model, with the calibration store's guarantees: a write,
// torn at any byte, never loses the model that was active before it, and never rolls it back.
//
// Each write goes to the slot that does not hold the active model, with a write counter one
// above it; the newest valid model is active. The store writes only while it knows what both
// slots hold (after a load() that read them both); a failed load keeps what it knew and
// refuses writes (kStorageFailed) until a load succeeds. A slot a torn write left corrupt is
// erased before a model is written to it, as the calibration store does. Writes are stepped
// as the calibration store's are. It keeps the active model decoded (what the unit applies) and its
// points serialised, in the one buffer a write or a read also uses (RAM); the other slot's
// model is not kept.
#pragma once

#include "psocal/firmware/thermal_record.hpp"
#include "psocal/hal/storage.hpp"

namespace psocal::firmware {

/// The active model as the store keeps it decoded: a ThermalRecord without its points, which
/// it keeps as digests (point_digest()) to tell whether a calibration is one of them.
struct ThermalActive {
  std::uint32_t write_counter = 0;                         ///< The record's write counter.
  ThermalModel<double> model{};                            ///< What the unit applies.
  std::uint8_t count = 0;                                  ///< Points the record holds.
  std::uint32_t point_digests[kThermalRecordPoints] = {};  ///< point_digest() of each point.
};

/// True when `record` is one of `active`'s points (its point_of() has a digest the model's
/// points have; two different points share one with odds of 2^-32).
bool holds(const ThermalActive& active, const CalibrationRecord& record);

class ThermalStore {
 public:
  /// `storage` null: no model storage (has_active() stays false, writes are kStorageFailed).
  explicit ThermalStore(hal::Storage* storage) : storage_(storage) {}
  ThermalStore(const ThermalStore&) = delete;
  ThermalStore& operator=(const ThermalStore&) = delete;

  /// True when a medium was given.
  bool present() const { return storage_ != nullptr; }
  /// Reads both slots and picks the newest valid model. kOk with or without one; kStorageFailed
  /// when there is no medium, it cannot be read or a slot is too small (what the store knew is
  /// kept, writes wait for a load that succeeds); kBusy while a write runs.
  Status load();
  bool known() const { return known_; }
  bool has_active() const { return active_slot_ >= 0; }
  /// The active model (valid when has_active()).
  const ThermalActive& active() const { return active_; }
  /// The whole active record, points included, decoded from the store's copy of its bytes
  /// into `out` (a new calibration extends it). kBadState without an active model, kBusy
  /// while a write runs (the buffer holds the write's bytes), kStorageFailed when the slots
  /// are not known (a load failed part-way); `out` is untouched on error.
  Status active_record(ThermalRecord& out) const;
  /// Slots found corrupt (not erased, failing their checks) by the last load(), and the named
  /// fault of the last slot whose contents failed check() (kNone when none did).
  std::uint32_t corrupt_slots() const { return corrupt_slots_; }
  ThermalFault last_fault() const { return last_fault_; }

  /// Starts storing `record` as the new active model (its write_counter set here, its points
  /// past `count` cleared); step() finishes it. kInvalidThermalModel when it fails check();
  /// kBusy while another write runs; kStorageFailed when the slots are not known and a load
  /// still fails, or the medium refuses at once. On any failure the active model is unchanged.
  Status begin_store(const ThermalRecord& record);
  /// Starts erasing both slots, the one not active first. kStorageFailed as begin_store()
  /// when the store does not know its slots and cannot read them.
  Status begin_erase();
  /// Advances the running write with bounded work: kBusy while it runs, then kOk (active()
  /// is the model written, or none after an erase) or kStorageFailed (a write error or a
  /// slot not reading back identical; the store re-reads what the medium holds). kBadState
  /// when no write runs.
  Status step();
  bool busy() const { return operation_ != Operation::kNone; }

  // A model's refit, in steps, before it is written. The record being fitted is held in the
  // store's own buffer (no second copy of it in RAM) and the fitted model lands there; each
  // fit is refit_stored()'s (Tref the record's reference), bit for bit. Nothing is written to
  // the medium and the active model is unchanged until store_fitted().

  /// Starts fitting `record`'s points. kBusy while a write runs; kStorageFailed as
  /// begin_store(); refit()'s statuses for no points or too many. May follow a fit that gave
  /// kOk (its result is dropped).
  Status begin_refit(const ThermalRecord& record);
  /// What a record is changed by before its fit: extend()'s placing of a point, without()'s
  /// removal of it.
  enum class Edit : std::uint8_t { kPlace, kRemove };
  /// Starts fitting the active record changed by `edit` with `point` (extend() or
  /// without() of active_record()), or, after a fit that gave kOk, that fit's record so
  /// changed. kBadState without an active model or a fitted record; kStorageFailed when the
  /// slots are not known or the buffer does not hold the active record; place()'s or
  /// remove()'s statuses (nothing changed then). The edit is done here (one pass over the
  /// points), the fit by step_refit().
  Status begin_refit(Edit edit, const ThermalRecordPoint& point);
  /// One bounded slice of the fit: kBusy while it runs; kOk when the fitted record is ready
  /// (store_fitted()); else refit_stored()'s status, the fit dropped. kBadState when no fit
  /// runs.
  Status step_refit();
  /// Points of the record a fit that gave kOk produced, or of the active record when no fit
  /// or write runs, equal to `point` in every field (holds()'s comparison); 0 otherwise.
  std::size_t matches(const ThermalRecordPoint& point) const;
  /// Starts storing the fitted record, as begin_store() with it; kBadState without one.
  Status store_fitted();
  /// Drops a fit, running or done: nothing is written, the store is as before it began.
  void cancel_refit();
  bool refitting() const {
    return operation_ == Operation::kRefit || operation_ == Operation::kFitted;
  }

  /// Blocking forms for tools and tests; a poll loop steps.
  Status store(const ThermalRecord& record);
  Status erase();

 private:
  enum class Operation : std::uint8_t {
    kNone,
    kClearThenStore,  ///< Erasing a slot a torn write left dirty, then kStore.
    kStore,
    kErase,
    kRefit,
    kFitted,
  };

  /// bytes_ back to the active slot's (after a fit held the record there).
  void restore();
  /// Starts the fit of the record in bytes_.
  Status begin_fit();

  /// Starts writing `data` (bytes_ unless given) to `slot`.
  Status begin_slot(int slot, const std::uint8_t* data = nullptr);
  /// Starts writing the sealed record in bytes_ to the slot that is not active (erased first
  /// when a torn write left it dirty).
  Status begin_record_write();
  Status finish(Status begun);
  /// True when slot `slot` reads back as written (a store's record decoded into active_).
  bool reads_back(int slot);
  /// Keeps `record`'s model, counter and count as the active model's.
  void keep(const ThermalRecord& record);
  void recover();

  hal::Storage* storage_;
  ThermalActive active_{};
  int active_slot_ = -1;
  std::uint32_t corrupt_slots_ = 0;
  bool dirty_[hal::kStorageSlots] = {false, false};  ///< Neither erased nor a valid model.
  ThermalFault last_fault_ = ThermalFault::kNone;
  bool known_ = false;
  Operation operation_ = Operation::kNone;
  int target_ = -1;
  int erase_next_ = -1;
  std::uint32_t expected_crc_ = 0;
  ThermalFit<double> fit_{};
  bool fit_checked_ = false;  ///< The fit ended and its record passed check(): kOk is next.
  /// While no write runs and the slots are known: the active slot's bytes (its points are
  /// read from here). Otherwise the write's bytes, or a slot being read.
  std::uint8_t bytes_[kThermalRecordSize]{};
};

}  // namespace psocal::firmware
