// Test double: two slots in memory, with power loss injected at any byte of a write. The fault
// knobs (tear_at, fail_writes, fail_reads, writes) and their order are StorageFaults'.
#pragma once

#include "psocal/hal/doubles/storage_faults.hpp"
#include "psocal/hal/storage.hpp"

#include <array>
#include <cstring>

namespace psocal::hal {

class StorageFake final : public Storage, public StorageFaults {
 public:
  static constexpr std::size_t kSlotSize = 256;

  StorageFake() { for (auto& s : slots) s.fill(0xFF); }
  std::size_t slot_size() const override { return kSlotSize; }
  Result read(std::size_t slot, std::uint8_t* data, std::size_t length) override {
    const Result result = plan_read(slot, length, kSlotSize);
    if (result == Result::kOk) std::memcpy(data, slots[slot].data(), length);
    return result;
  }
  Result write(std::size_t slot, const std::uint8_t* data, std::size_t length) override {
    const StorageWritePlan plan = plan_write(slot, length, kSlotSize);
    if (plan.landed > 0) std::memcpy(slots[slot].data(), data, plan.landed);
    return plan.result;
  }

  std::array<std::array<std::uint8_t, kSlotSize>, kStorageSlots> slots{};
};

}  // namespace psocal::hal
