// Simulated non-volatile storage: two slots in memory, optionally mirrored to a file so that
// a calibration survives the process (a simulated power cycle across runs). Fault knobs: a
// write torn at a chosen byte offset (power lost mid-write: the bytes before the offset
// landed, the rest of the slot is as it was), failing writes, failing reads.
#pragma once

#include "psocal/hal/doubles/storage_faults.hpp"
#include "psocal/hal/storage.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace psocal::sim {

class SimStorage final : public hal::ImmediateStorage {
 public:
  static constexpr std::size_t kDefaultSlotSize = 256;

  /// Both slots erased (0xFF), in memory only. Throws std::invalid_argument for size 0.
  explicit SimStorage(std::size_t slot_size = kDefaultSlotSize);
  /// Backed by the file at `path`: its contents (slot 0 then slot 1) when it exists, erased
  /// slots otherwise; each successful or torn write is saved to it. Throws
  /// std::runtime_error when the file exists with another size or cannot be read.
  SimStorage(std::string path, std::size_t slot_size = kDefaultSlotSize);

  std::size_t slot_size() const override { return slot_size_; }
  hal::Result read(std::size_t slot, std::uint8_t* data, std::size_t length) override;

  /// The next write stops after `offset` bytes and fails with kIoError, as at power loss.
  /// (The knobs' logic and order are hal::StorageFaults', the test fake's too.)
  void tear_next_write_at(std::size_t offset) { faults_.tear_at = static_cast<int>(offset); }
  /// Every write fails without touching the slot.
  void set_fail_writes(bool fail) { faults_.fail_writes = fail; }
  /// Every read fails.
  void set_fail_reads(bool fail) { faults_.fail_reads = fail; }
  /// Writes attempted, torn and failed ones included; only grows.
  std::uint32_t writes() const { return static_cast<std::uint32_t>(faults_.writes); }
  /// The bytes of a slot (slot < hal::kStorageSlots).
  const std::vector<std::uint8_t>& slot(std::size_t slot) const { return slots_.at(slot); }

 private:
  hal::Result write_now(std::size_t slot, const std::uint8_t* data, std::size_t length) override;
  bool save();

  std::size_t slot_size_;
  std::array<std::vector<std::uint8_t>, hal::kStorageSlots> slots_;
  std::string path_;  // empty: memory only
  hal::StorageFaults faults_;
};

}  // namespace psocal::sim
