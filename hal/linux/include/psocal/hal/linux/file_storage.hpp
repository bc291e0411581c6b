// Storage backend: one file per slot in a directory.
//
// Each write goes to a temporary file that is fsync'ed and then renamed over the slot's file,
// and the directory is fsync'ed after the rename. rename() is atomic, so after a power loss a
// slot holds either its old bytes or its new ones, never a mixture, and a write to one slot
// never touches the other's file: the firmware's two-slot guarantee holds on any POSIX
// file system that honours fsync.
#pragma once

#include "psocal/hal/storage.hpp"

#include <string>

namespace psocal::hal {

class FileStorage final : public ImmediateStorage {
 public:
  static constexpr std::size_t kDefaultSlotSize = 256;

  /// Slots of the thermal model (a ThermalRecord is 1236 bytes).
  static constexpr std::size_t kThermalSlotSize = 2048;

  /// Slots live in `directory` as `name`0.bin and `name`1.bin (slot0.bin and slot1.bin for
  /// the calibration records; another name, such as "thermal", is another storage area beside
  /// them); the directory must exist.
  explicit FileStorage(std::string directory, std::size_t slot_size = kDefaultSlotSize,
                       std::string name = "slot");

  std::size_t slot_size() const override { return slot_size_; }
  /// A missing slot file, and the part past a short file's end, read as erased (0xFF); a
  /// missing directory is kIoError.
  Result read(std::size_t slot, std::uint8_t* data, std::size_t length) override;

  /// Path of slot `slot`'s file.
  std::string slot_path(std::size_t slot) const;

 private:
  /// Replaces the slot's whole file with `length` bytes then 0xFF padding to the slot size.
  Result write_now(std::size_t slot, const std::uint8_t* data, std::size_t length) override;

  std::string directory_;
  std::string name_;
  std::size_t slot_size_;
};

}  // namespace psocal::hal
