// hal::Storage on a NOR flash: one slot per erase sector (slot i on sector first + i), so a
// write to one slot never touches the other. write() erases the slot's sector, then programs
// the bytes unit by unit (the tail padded with 0xFF); a write torn at any unit leaves a slot
// the record's CRC refuses and the other slot intact. Thread context only; write() returns
// when the flash has finished (the erase is the long part).
#pragma once

#include "psocal/hal/mps2/nor_flash.hpp"
#include "psocal/hal/storage.hpp"

namespace psocal::hal::mps2 {

/// Counters; they only grow.
struct NorFlashCounters {
  std::uint32_t erases = 0;          ///< Sectors erased.
  std::uint32_t programs = 0;        ///< Units programmed.
  std::uint32_t failures = 0;        ///< Erase or program operations the flash refused.
};

class NorFlashStorage final : public Storage {
 public:
  NorFlashStorage(NorFlash& flash, std::size_t first_sector)
      : flash_(flash), first_sector_(first_sector) {}

  std::size_t slot_size() const override { return flash_.sector_size(); }
  Result read(std::size_t slot, std::uint8_t* data, std::size_t length) override;
  Result write(std::size_t slot, const std::uint8_t* data, std::size_t length) override;
  const NorFlashCounters& counters() const { return counters_; }

 private:
  bool valid(std::size_t slot, std::size_t length) const;

  NorFlash& flash_;
  std::size_t first_sector_;
  NorFlashCounters counters_{};
};

}  // namespace psocal::hal::mps2
