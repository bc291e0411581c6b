// Two-slot storage of the thermal model, with the calibration store's guarantees: a write,
// torn at any byte, never loses the model that was active before it, and never rolls it back.
//
// Each write goes to the slot that does not hold the active model, with a write counter one
// above it; the newest valid model is active. The store writes only while it knows what both
// slots hold (after a load() that read them both); a failed load keeps what it knew and
// refuses writes (kStorageFailed) until a load succeeds. Writes are stepped as the
// calibration store's are. It keeps the active model decoded (what the unit applies) and its
// points serialised, in the one buffer a write or a read also uses (RAM); the other slot's
// model is not kept.
#pragma once

#include "psocal/firmware/thermal_record.hpp"
#include "psocal/hal/storage.hpp"

namespace psocal::firmware {

/// The active model as the store keeps it decoded: a ThermalRecord without its points, which
/// it keeps as digests (point_digest()) to tell whether a calibration is one of them.
struct ThermalActive {
  std::uint32_t write_counter = 0;  ///< The record's write counter.
  ThermalModel<double> model{};     ///< What the unit applies.
  std::uint8_t count = 0;           ///< Points the record holds.
  std::uint32_t point_digests[kThermalRecordPoints] = {};  ///< point_digest() of each point.
};

/// True when `record` is one of `active`'s points (its point_of() has a digest the model's
/// points have; two different points share one with odds of 2^-32).
bool holds(const ThermalActive& active, const CalibrationRecord& record);

class ThermalStore : private ThermalFitData<double> {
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
  /// Starts erasing both slots, the one not active first.
  Status begin_erase();
  /// Advances the running write with bounded work: kBusy while it runs, then kOk (active()
  /// is the model written, or none after an erase) or kStorageFailed (a write error or a
  /// slot not reading back identical; the store re-reads what the medium holds). kBadState
  /// when no write runs.
  Status step();
  bool busy() const { return operation_ != Operation::kNone; }

  /// Starts fitting a model to `record`'s points in steps (step_refit()), with the fit
  /// refit_stored() runs (Tref `record.model.reference_c`): the store's buffer holds the
  /// record while it runs and the fitted model lands in it, so the fit needs no second copy
  /// of the record. Nothing is written to the medium; the active model is unchanged.
  /// kBusy while a write runs; kStorageFailed as begin_store(); the fit's argument statuses
  /// (refit_stored()'s) at once. May follow a fit that gave kOk (its result is dropped).
  Status begin_refit(const ThermalRecord& record);
  /// One bounded slice of the fit (ThermalFit::step()): kBusy while it runs; kOk when the
  /// fitted record is ready (fitted(), store_fitted()); else refit_stored()'s status, the fit
  /// dropped. kBadState when no fit runs.
  Status step_refit();
  /// The record a fit that gave kOk produced (refit_stored()'s result); kBadState otherwise.
  Status fitted(ThermalRecord& out) const;
  /// Starts storing the fitted record, as begin_store() with it.
  Status store_fitted();
  /// Drops a fit, running or done: nothing is written, the store is as before begin_refit().
  void cancel_refit();
  bool refitting() const {
    return operation_ == Operation::kRefit || operation_ == Operation::kFitted;
  }

  /// Blocking forms for tools and tests; a poll loop steps.
  Status store(const ThermalRecord& record);
  Status erase();

 private:
  enum class Operation : std::uint8_t { kNone, kStore, kErase, kRefit, kFitted };

  // The fit's data: the points of the record in bytes_, and its results written there.
  ThermalPoint<double> point(std::size_t i) const override;
  double temperature(std::size_t i) const override;
  void put(int parameter, int order, const double (&coefficient)[kMaxThermalOrder + 1]) override;
  /// bytes_ back to the active slot's (after a fit held the record there).
  void restore();

  Status begin_slot(int slot);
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
  ThermalFault last_fault_ = ThermalFault::kNone;
  bool known_ = false;
  Operation operation_ = Operation::kNone;
  int target_ = -1;
  int erase_next_ = -1;
  std::uint32_t expected_crc_ = 0;
  ThermalFit<double> fit_{};
  /// While no write runs and the slots are known: the active slot's bytes (its points are
  /// read from here). Otherwise the write's bytes, or a slot being read.
  std::uint8_t bytes_[kThermalRecordSize]{};
};

}  // namespace psocal::firmware
