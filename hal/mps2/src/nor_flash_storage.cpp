#include "psocal/hal/mps2/nor_flash_storage.hpp"

namespace psocal::hal::mps2 {

bool NorFlashStorage::valid(std::size_t slot, std::size_t length) const {
  return slot < kStorageSlots && first_sector_ + slot < flash_.sectors() &&
         length <= flash_.sector_size();
}

Result NorFlashStorage::read(std::size_t slot, std::uint8_t* data, std::size_t length) {
  if (!valid(slot, length)) return Result::kInvalidArgument;
  if (phase_ != Phase::kIdle) return Result::kBusy;
  return flash_.read(first_sector_ + slot, 0, data, length);
}

Result NorFlashStorage::fail(Result result) {
  ++counters_.failures;
  phase_ = Phase::kIdle;
  return result == Result::kBusy ? Result::kIoError : result;
}

Result NorFlashStorage::begin_write(std::size_t slot, const std::uint8_t* data,
                                    std::size_t length) {
  if (phase_ != Phase::kIdle) return Result::kBusy;
  const std::size_t unit = flash_.program_unit();
  if (!valid(slot, length) || unit == 0 || unit > kMaxUnit) return Result::kInvalidArgument;
  const Result result = flash_.begin_erase(first_sector_ + slot);
  if (result != Result::kOk) return fail(result);
  sector_ = first_sector_ + slot;
  data_ = data;
  length_ = length;
  offset_ = 0;
  phase_ = Phase::kErasing;
  return Result::kOk;
}

Result NorFlashStorage::step_write() {
  if (phase_ == Phase::kIdle) return Result::kInvalidArgument;
  Result result = flash_.poll();
  if (result == Result::kBusy) return Result::kBusy;
  if (result != Result::kOk) return fail(result);
  if (phase_ == Phase::kErasing) {
    ++counters_.erases;
    phase_ = Phase::kProgramming;
  }
  const std::size_t unit = flash_.program_unit();
  for (; offset_ < length_; offset_ += unit) {
    std::uint8_t bytes[kMaxUnit];
    bool blank = true;
    for (std::size_t i = 0; i < unit; ++i) {
      bytes[i] = offset_ + i < length_ ? data_[offset_ + i] : std::uint8_t{0xFF};
      blank = blank && bytes[i] == 0xFF;
    }
    if (blank) continue;  // erased already: programming all ones changes nothing
    result = flash_.begin_program(sector_, offset_, bytes);
    if (result != Result::kOk) return fail(result);
    ++counters_.programs;
    offset_ += unit;
    return Result::kBusy;  // one unit per step; the next step finds it done
  }
  phase_ = Phase::kIdle;
  return Result::kOk;
}

}  // namespace psocal::hal::mps2
