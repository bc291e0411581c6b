// hal::Storage on a NOR flash: one slot per erase sector (slot i on sector first + i), so a
// write to one slot never touches the other. A write erases the slot's sector, then programs
// the bytes unit by unit (the tail padded with 0xFF); a write torn at any unit leaves a slot
// the record's CRC refuses and the other slot intact. Thread context only. Each step_write()
// polls the flash and, once the operation in flight is over, starts the next one (at most one
// program unit), so no call waits for the erase.
#pragma once

#include "psocal/hal/mps2/nor_flash.hpp"
#include "psocal/hal/storage.hpp"

namespace psocal::hal::mps2 {

/// Counters; they only grow.
struct NorFlashCounters {
  std::uint32_t erases = 0;    ///< Sectors erased.
  std::uint32_t programs = 0;  ///< Units programmed.
  std::uint32_t failures = 0;  ///< Erase or program operations the flash refused.
};

class NorFlashStorage final : public Storage {
 public:
  NorFlashStorage(NorFlash& flash, std::size_t first_sector)
      : flash_(flash), first_sector_(first_sector) {}

  std::size_t slot_size() const override { return flash_.sector_size(); }
  Result read(std::size_t slot, std::uint8_t* data, std::size_t length) override;
  Result begin_write(std::size_t slot, const std::uint8_t* data, std::size_t length) override;
  Result step_write() override;
  const NorFlashCounters& counters() const { return counters_; }

  /// Largest program unit supported.
  static constexpr std::size_t kMaxUnit = 8;

 private:
  enum class Phase : std::uint8_t { kIdle, kErasing, kProgramming };

  bool valid(std::size_t slot, std::size_t length) const;
  Result fail(Result result);

  NorFlash& flash_;
  std::size_t first_sector_;
  NorFlashCounters counters_{};
  Phase phase_ = Phase::kIdle;
  std::size_t sector_ = 0;
  const std::uint8_t* data_ = nullptr;
  std::size_t length_ = 0;
  std::size_t offset_ = 0;  // the next unit to program
};

}  // namespace psocal::hal::mps2
