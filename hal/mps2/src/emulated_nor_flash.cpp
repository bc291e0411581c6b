#include "psocal/hal/mps2/emulated_nor_flash.hpp"

#include "interrupts.hpp"
#include "psocal/hal/mps2/semihosting.hpp"

#include <cstring>

namespace psocal::hal::mps2 {

bool EmulatedNorFlash::attach(const char* path) {
  file_ = semihosting::open(path, semihosting::OpenMode::kReadWriteBinary);
  const long expected = static_cast<long>(config_.sectors * config_.sector_size);
  if (file_ >= 0 && semihosting::length(file_) == expected) return true;
  if (file_ >= 0) semihosting::close(file_);
  // Missing or of another size: a new part, fully erased.
  file_ = semihosting::open(path, semihosting::OpenMode::kCreateBinary);
  if (file_ < 0) return false;
  std::uint8_t blank[256];
  std::memset(blank, 0xFF, sizeof blank);
  for (long done = 0; done < expected; done += static_cast<long>(sizeof blank)) {
    if (semihosting::write(file_, blank, sizeof blank) != sizeof blank) return false;
  }
  return true;
}

bool EmulatedNorFlash::in_range(std::size_t sector, std::size_t offset,
                                std::size_t length) const {
  return file_ >= 0 && sector < config_.sectors && offset <= config_.sector_size &&
         length <= config_.sector_size - offset;
}

void EmulatedNorFlash::settle() {
  const std::uint64_t start = clock_.now_us();
  std::uint64_t now = start;
  while (now < busy_until_us_) now = clock_.now_us();
  waited_us_ += now - start;
}

void EmulatedNorFlash::count_operation(bool erasing) {
  ++operations_;
  if (config_.power_loss_after != 0 && operations_ >= config_.power_loss_after &&
      config_.power_lost != nullptr) {
    config_.power_lost(operations_, erasing);
  }
}

bool EmulatedNorFlash::put(std::uint32_t address, const std::uint8_t* data,
                           std::size_t length) {
  return semihosting::seek(file_, address) && semihosting::write(file_, data, length) == length;
}

Result EmulatedNorFlash::read(std::size_t sector, std::size_t offset, std::uint8_t* data,
                              std::size_t length) {
  if (!in_range(sector, offset, length)) return Result::kInvalidArgument;
  settle();
  const auto address = static_cast<std::uint32_t>(sector * config_.sector_size + offset);
  if (!semihosting::seek(file_, address) || semihosting::read(file_, data, length) != length) {
    return Result::kIoError;
  }
  return Result::kOk;
}

Result EmulatedNorFlash::erase(std::size_t sector) {
  if (!in_range(sector, 0, config_.sector_size)) return Result::kInvalidArgument;
  settle();
  if (config_.refuse_erase) return Result::kIoError;
  const std::size_t part = config_.sector_size / kEraseParts;
  std::uint8_t blank[256];
  std::memset(blank, 0xFF, sizeof blank);
  const std::uint64_t start = clock_.now_us();
  for (std::size_t i = 0; i < kEraseParts; ++i) {
    // The erase is the flash's work, not the CPU's: sleep until this part's time.
    const std::uint64_t due = start + config_.erase_us * (i + 1) / kEraseParts;
    const std::uint64_t before = clock_.now_us();
    std::uint64_t now = before;
    while (now < due) {
      wait_for_interrupt();
      now = clock_.now_us();
    }
    waited_us_ += now - before;
    for (std::size_t done = 0; done < part; done += sizeof blank) {
      const std::size_t n = part - done < sizeof blank ? part - done : sizeof blank;
      if (!put(static_cast<std::uint32_t>(sector * config_.sector_size + i * part + done),
               blank, n)) {
        return Result::kIoError;
      }
    }
    count_operation(true);
  }
  return Result::kOk;
}

Result EmulatedNorFlash::program(std::size_t sector, std::size_t offset,
                                 const std::uint8_t* unit) {
  if (offset % kProgramUnit != 0 || !in_range(sector, offset, kProgramUnit)) {
    return Result::kInvalidArgument;
  }
  std::uint8_t cell[kProgramUnit];
  if (read(sector, offset, cell, kProgramUnit) != Result::kOk) return Result::kIoError;
  for (std::size_t i = 0; i < kProgramUnit; ++i) cell[i] = static_cast<std::uint8_t>(cell[i] & unit[i]);
  const auto address = static_cast<std::uint32_t>(sector * config_.sector_size + offset);
  if (!put(address, cell, kProgramUnit)) return Result::kIoError;
  busy_until_us_ = clock_.now_us() + config_.program_us;
  count_operation(false);
  return Result::kOk;
}

}  // namespace psocal::hal::mps2
