// Test double: two slots in memory, with power loss injected at any byte of a write and
// writes that land a few bytes per step, as a slow medium's do. The fault knobs (tear_at,
// fail_writes, fail_reads, writes) and their order are StorageFaults'.
#pragma once

#include "psocal/hal/doubles/storage_faults.hpp"
#include "psocal/hal/storage.hpp"

#include <array>
#include <cstring>

namespace psocal::hal {

/// Slots of `SlotSize` bytes; StorageFake is the size a calibration record needs.
template <std::size_t SlotSize>
class SizedStorageFake final : public Storage, public StorageFaults {
 public:
  static constexpr std::size_t kSlotSize = SlotSize;

  SizedStorageFake() {
    for (auto& s : slots) s.fill(0xFF);
  }
  std::size_t slot_size() const override { return kSlotSize; }
  Result read(std::size_t slot, std::uint8_t* data, std::size_t length) override {
    const Result result = plan_read(slot, length, kSlotSize);
    if (result == Result::kInvalidArgument) return result;
    if (writing_) return Result::kBusy;
    if (result == Result::kOk) std::memcpy(data, slots[slot].data(), length);
    return result;
  }
  Result begin_write(std::size_t slot, const std::uint8_t* data, std::size_t length) override {
    if (writing_) return Result::kBusy;
    plan_ = plan_write(slot, length, kSlotSize);
    // Refused, or failing without touching the slot: answered at once.
    if (plan_.result != Result::kOk && plan_.landed == 0) return plan_.result;
    slot_ = slot;
    data_ = data;
    landed_ = 0;
    writing_ = true;
    return Result::kOk;
  }
  Result step_write() override {
    if (!writing_) return Result::kInvalidArgument;
    ++steps;
    // The plan's bytes land bytes_per_step at a time; a torn write fails once its part landed.
    const std::size_t left = plan_.landed - landed_;
    const std::size_t n = bytes_per_step == 0 || bytes_per_step > left ? left : bytes_per_step;
    std::memcpy(slots[slot_].data() + landed_, data_ + landed_, n);
    landed_ += n;
    if (landed_ < plan_.landed) return Result::kBusy;
    writing_ = false;
    return plan_.result;
  }
  /// True while a write runs.
  bool writing() const { return writing_; }
  /// Power lost (and back): a running write stops where it is, with what landed so far.
  void power_cycle() { writing_ = false; }

  std::array<std::array<std::uint8_t, kSlotSize>, kStorageSlots> slots{};
  std::size_t bytes_per_step = 0;  ///< Bytes one step_write() lands; 0: the whole write.
  int steps = 0;                   ///< step_write() calls while a write ran; only grows.

 private:
  bool writing_ = false;
  std::size_t slot_ = 0;
  const std::uint8_t* data_ = nullptr;
  std::size_t landed_ = 0;
  StorageWritePlan plan_{};
};

using StorageFake = SizedStorageFake<256>;

}  // namespace psocal::hal
