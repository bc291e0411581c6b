// Test double: two slots in memory, with power loss injected at any byte of a write.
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
    if (fail_reads) return Result::kIoError;
    std::memcpy(data, slots[slot].data(), length);
    return Result::kOk;
  }
  Result write(std::size_t slot, const std::uint8_t* data, std::size_t length) override {
    if (slot >= kStorageSlots || length > kSlotSize) return Result::kInvalidArgument;
    ++writes;
    if (tear_at >= 0) {
      // Power lost after tear_at bytes: those landed, the rest of the slot is as it was.
      const std::size_t landed = static_cast<std::size_t>(tear_at) < length
                                     ? static_cast<std::size_t>(tear_at) : length;
      std::memcpy(slots[slot].data(), data, landed);
      tear_at = -1;
      return Result::kIoError;
    }
    if (fail_writes) return Result::kIoError;
    std::memcpy(slots[slot].data(), data, length);
    return Result::kOk;
  }

  std::array<std::array<std::uint8_t, kSlotSize>, kStorageSlots> slots{};
  int tear_at = -1;         ///< >= 0: the next write stops after this many bytes and fails.
  bool fail_writes = false; ///< Every write fails without touching the slot.
  bool fail_reads = false;  ///< Every read fails.
  int writes = 0;           ///< Writes attempted.
};

}  // namespace psocal::hal
