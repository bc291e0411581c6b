#include "psocal/hal/mps2/nor_flash_storage.hpp"

namespace psocal::hal::mps2 {

bool NorFlashStorage::valid(std::size_t slot, std::size_t length) const {
  return slot < kStorageSlots && first_sector_ + slot < flash_.sectors() &&
         length <= flash_.sector_size();
}

Result NorFlashStorage::read(std::size_t slot, std::uint8_t* data, std::size_t length) {
  if (!valid(slot, length)) return Result::kInvalidArgument;
  return flash_.read(first_sector_ + slot, 0, data, length);
}

Result NorFlashStorage::write(std::size_t slot, const std::uint8_t* data, std::size_t length) {
  if (!valid(slot, length)) return Result::kInvalidArgument;
  const std::size_t sector = first_sector_ + slot;
  Result result = flash_.erase(sector);
  if (result != Result::kOk) {
    ++counters_.failures;
    return result;
  }
  ++counters_.erases;
  constexpr std::size_t kMaxUnit = 8;
  const std::size_t unit = flash_.program_unit();
  if (unit == 0 || unit > kMaxUnit) return Result::kInvalidArgument;
  for (std::size_t offset = 0; offset < length; offset += unit) {
    std::uint8_t bytes[kMaxUnit];
    bool blank = true;
    for (std::size_t i = 0; i < unit; ++i) {
      bytes[i] = offset + i < length ? data[offset + i] : std::uint8_t{0xFF};
      blank = blank && bytes[i] == 0xFF;
    }
    if (blank) continue;  // erased already: programming all ones changes nothing
    result = flash_.program(sector, offset, bytes);
    if (result != Result::kOk) {
      ++counters_.failures;
      return result;
    }
    ++counters_.programs;
  }
  return Result::kOk;
}

}  // namespace psocal::hal::mps2
