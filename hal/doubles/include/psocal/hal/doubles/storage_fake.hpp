// Test double: two slots in memory, with power loss injected at any byte of a write and
// writes that land a few bytes per step, as a slow medium's do.
#pragma once

#include "psocal/hal/storage.hpp"

#include <array>
#include <cstring>

namespace psocal::hal {

class StorageFake final : public Storage {
 public:
  static constexpr std::size_t kSlotSize = 256;

  StorageFake() { for (auto& s : slots) s.fill(0xFF); }
  std::size_t slot_size() const override { return kSlotSize; }
  Result read(std::size_t slot, std::uint8_t* data, std::size_t length) override {
    if (slot >= kStorageSlots || length > kSlotSize) return Result::kInvalidArgument;
    if (writing_) return Result::kBusy;
    if (fail_reads) return Result::kIoError;
    std::memcpy(data, slots[slot].data(), length);
    return Result::kOk;
  }
  Result begin_write(std::size_t slot, const std::uint8_t* data, std::size_t length) override {
    if (writing_) return Result::kBusy;
    if (slot >= kStorageSlots || length > kSlotSize) return Result::kInvalidArgument;
    ++writes;
    if (fail_writes) return Result::kIoError;
    slot_ = slot;
    data_ = data;
    length_ = length;
    landed_ = 0;
    writing_ = true;
    return Result::kOk;
  }
  Result step_write() override {
    if (!writing_) return Result::kInvalidArgument;
    ++steps;
    const std::size_t left = length_ - landed_;
    std::size_t n = bytes_per_step == 0 || bytes_per_step > left ? left : bytes_per_step;
    const bool tear = tear_at >= 0 && landed_ + n >= limit_of_tear();
    if (tear) n = limit_of_tear() - landed_;
    std::memcpy(slots[slot_].data() + landed_, data_ + landed_, n);
    landed_ += n;
    if (tear) {
      // Power lost after tear_at bytes: those landed, the rest of the slot is as it was.
      tear_at = -1;
      writing_ = false;
      return Result::kIoError;
    }
    if (landed_ < length_) return Result::kBusy;
    writing_ = false;
    return Result::kOk;
  }
  /// True while a write runs.
  bool writing() const { return writing_; }
  /// Power lost (and back): a running write stops where it is, with what landed so far.
  void power_cycle() { writing_ = false; }

  std::array<std::array<std::uint8_t, kSlotSize>, kStorageSlots> slots{};
  int tear_at = -1;         ///< >= 0: the next write stops after this many bytes and fails.
  bool fail_writes = false; ///< Every write fails without touching the slot.
  bool fail_reads = false;  ///< Every read fails.
  std::size_t bytes_per_step = 0;  ///< Bytes one step_write() lands; 0: the whole write.
  int writes = 0;           ///< Writes attempted.
  int steps = 0;            ///< step_write() calls while a write ran.

 private:
  std::size_t limit_of_tear() const {
    const auto at = static_cast<std::size_t>(tear_at);
    return at < length_ ? at : length_;
  }

  bool writing_ = false;
  std::size_t slot_ = 0;
  const std::uint8_t* data_ = nullptr;
  std::size_t length_ = 0;
  std::size_t landed_ = 0;
};

}  // namespace psocal::hal
