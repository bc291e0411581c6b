// The fault knobs of a simulated two-slot medium and the one order they apply in, written once
// for the test fake (StorageFake) and the simulator's backend (SimStorage): arguments are
// checked first; then a torn write lands its first bytes and fails; then a failing write fails
// without touching the slot.
#pragma once

#include "psocal/hal/result.hpp"
#include "psocal/hal/storage.hpp"

#include <cstddef>

namespace psocal::hal {

/// What a write is to do: land `landed` bytes (from the start), then answer `result`.
struct StorageWritePlan {
  Result result = Result::kOk;
  std::size_t landed = 0;
};

struct StorageFaults {
  int tear_at = -1;          ///< >= 0: the next write stops after this many bytes and fails.
  bool fail_writes = false;  ///< Every write fails without touching the slot.
  bool fail_reads = false;   ///< Every read fails.
  int writes = 0;            ///< Writes attempted (bad arguments not counted); only grows.

  /// The answer to a read of `length` bytes of `slot`; kOk means: copy them.
  Result plan_read(std::size_t slot, std::size_t length, std::size_t slot_size) const {
    if (slot >= kStorageSlots || length > slot_size) return Result::kInvalidArgument;
    return fail_reads ? Result::kIoError : Result::kOk;
  }
  /// What a write of `length` bytes to `slot` does; a tear is used up by it.
  StorageWritePlan plan_write(std::size_t slot, std::size_t length, std::size_t slot_size) {
    if (slot >= kStorageSlots || length > slot_size) return {Result::kInvalidArgument, 0};
    ++writes;
    if (tear_at >= 0) {
      // Power lost after tear_at bytes: those landed, the rest of the slot is as it was.
      const auto at = static_cast<std::size_t>(tear_at);
      tear_at = -1;
      return {Result::kIoError, at < length ? at : length};
    }
    if (fail_writes) return {Result::kIoError, 0};
    return {Result::kOk, length};
  }
};

}  // namespace psocal::hal
