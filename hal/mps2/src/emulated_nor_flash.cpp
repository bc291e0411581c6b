#include "psocal/hal/mps2/emulated_nor_flash.hpp"

#include "psocal/hal/mps2/semihosting.hpp"

#include <cstring>

namespace psocal::hal::mps2 {

bool EmulatedNorFlash::attach(const char* path) {
  file_ = semihosting::open(path, semihosting::OpenMode::kReadWriteBinary);
  const long expected = static_cast<long>(config_.sectors * config_.sector_size);
  long done = file_ >= 0 ? semihosting::length(file_) : -1;
  if (done == expected) return true;
  // A part with fewer sectors (an image made before the layout grew) keeps them and gains
  // erased ones; a missing, unreadable or longer file is a new part, fully erased.
  const bool grow = done >= 0 && done < expected &&
                    done % static_cast<long>(config_.sector_size) == 0 &&
                    semihosting::seek(file_, static_cast<std::uint32_t>(done));
  if (!grow) {
    if (file_ >= 0) semihosting::close(file_);
    file_ = semihosting::open(path, semihosting::OpenMode::kCreateBinary);
    if (file_ < 0) return false;
    done = 0;
  }
  std::uint8_t blank[256];
  std::memset(blank, 0xFF, sizeof blank);
  for (; done < expected; done += static_cast<long>(sizeof blank)) {
    if (semihosting::write(file_, blank, sizeof blank) != sizeof blank) return false;
  }
  return true;
}

bool EmulatedNorFlash::in_range(std::size_t sector, std::size_t offset, std::size_t length) const {
  return file_ >= 0 && sector < config_.sectors && offset <= config_.sector_size &&
         length <= config_.sector_size - offset;
}

void EmulatedNorFlash::count_operation(bool erasing) {
  ++operations_;
  if (config_.power_loss_after != 0 && operations_ >= config_.power_loss_after &&
      config_.power_lost != nullptr) {
    config_.power_lost(operations_, erasing);
  }
}

bool EmulatedNorFlash::put(std::uint32_t address, const std::uint8_t* data, std::size_t length) {
  return semihosting::seek(file_, address) && semihosting::write(file_, data, length) == length;
}

Result EmulatedNorFlash::read(std::size_t sector, std::size_t offset, std::uint8_t* data,
                              std::size_t length) {
  if (!in_range(sector, offset, length)) return Result::kInvalidArgument;
  if (operation_ != Operation::kNone) return Result::kBusy;
  const auto address = static_cast<std::uint32_t>(sector * config_.sector_size + offset);
  if (!semihosting::seek(file_, address) || semihosting::read(file_, data, length) != length) {
    return Result::kIoError;
  }
  return Result::kOk;
}

Result EmulatedNorFlash::begin_erase(std::size_t sector) {
  if (!in_range(sector, 0, config_.sector_size)) return Result::kInvalidArgument;
  if (poll() == Result::kBusy) return Result::kBusy;
  if (config_.refuse_erase) return Result::kIoError;
  operation_ = Operation::kErasing;
  sector_ = sector;
  started_us_ = clock_.now_us();
  parts_erased_ = 0;
  return Result::kOk;
}

Result EmulatedNorFlash::poll_erase() {
  // The erase is the flash's work, not the CPU's: parts land as their time comes.
  const std::uint64_t elapsed = clock_.now_us() - started_us_;
  std::size_t due = static_cast<std::size_t>(elapsed * kEraseParts / config_.erase_us);
  if (due > kEraseParts) due = kEraseParts;
  const std::size_t part = config_.sector_size / kEraseParts;
  std::uint8_t blank[256];
  std::memset(blank, 0xFF, sizeof blank);
  for (std::size_t n = 0; parts_erased_ < due && n < kPartsPerPoll; ++n, ++parts_erased_) {
    for (std::size_t done = 0; done < part; done += sizeof blank) {
      const std::size_t length = part - done < sizeof blank ? part - done : sizeof blank;
      const auto address =
          static_cast<std::uint32_t>(sector_ * config_.sector_size + parts_erased_ * part + done);
      if (!put(address, blank, length)) {
        operation_ = Operation::kNone;
        return Result::kIoError;
      }
    }
    count_operation(true);
  }
  if (parts_erased_ < kEraseParts) return Result::kBusy;
  operation_ = Operation::kNone;
  return Result::kOk;
}

Result EmulatedNorFlash::poll() {
  switch (operation_) {
    case Operation::kNone: return Result::kOk;
    case Operation::kErasing: return poll_erase();
    case Operation::kProgramming:
      if (clock_.now_us() < busy_until_us_) return Result::kBusy;
      operation_ = Operation::kNone;
      return Result::kOk;
  }
  return Result::kOk;
}

Result EmulatedNorFlash::begin_program(std::size_t sector, std::size_t offset,
                                       const std::uint8_t* unit) {
  if (offset % kProgramUnit != 0 || !in_range(sector, offset, kProgramUnit)) {
    return Result::kInvalidArgument;
  }
  if (poll() == Result::kBusy) return Result::kBusy;
  std::uint8_t cell[kProgramUnit];
  if (read(sector, offset, cell, kProgramUnit) != Result::kOk) return Result::kIoError;
  for (std::size_t i = 0; i < kProgramUnit; ++i)
    cell[i] = static_cast<std::uint8_t>(cell[i] & unit[i]);
  const auto address = static_cast<std::uint32_t>(sector * config_.sector_size + offset);
  if (!put(address, cell, kProgramUnit)) return Result::kIoError;
  operation_ = Operation::kProgramming;
  busy_until_us_ = clock_.now_us() + config_.program_us;
  count_operation(false);
  return Result::kOk;
}

}  // namespace psocal::hal::mps2
