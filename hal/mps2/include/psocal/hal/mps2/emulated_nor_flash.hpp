// The MPS2 boards have no NOR flash a program can erase (QEMU models their code memory as
// RAM): this stand-in is an STM32F4-like NOR flash kept in a host file through semihosting,
// so its content survives a power cycle (a restart of the emulator) and a kill at any moment.
//
// Semantics and timing of an STM32F405 at 2.7-3.6 V (PSIZE x32, datasheet typical values):
// 16 KiB sectors, erase 250 ms each, erased to 0xFF in 64 parts spread over that time (a kill
// mid-erase leaves part of the sector old); 32-bit program units, 16 us each, each bit only
// from 1 to 0. A fault knob stands in for power loss (after the n-th part erased or unit
// programmed, the board's power_lost handler runs and never returns) and one for a flash
// that refuses to erase. Thread context only. Nothing waits: poll() erases the parts whose
// time has come (a few per call) and ends a program once its time is over.
#pragma once

#include "psocal/hal/clock.hpp"
#include "psocal/hal/mps2/nor_flash.hpp"

#include <cstdint>

namespace psocal::hal::mps2 {

struct EmulatedNorFlashConfig {
  std::size_t sectors = 2;
  std::size_t sector_size = 16384;
  std::uint32_t erase_us = 250000;
  std::uint32_t program_us = 16;
  std::uint32_t power_loss_after =
      0;                      ///< Operations (erase parts + units) before power loss; 0: never.
  bool refuse_erase = false;  ///< Every erase fails (a worn-out sector).
  void (*power_lost)(std::uint32_t operation, bool erasing) = nullptr;  ///< Must not return.
};

class EmulatedNorFlash final : public NorFlash {
 public:
  static constexpr std::size_t kEraseParts = 64;
  static constexpr std::size_t kProgramUnit = 4;

  EmulatedNorFlash(const Clock& clock, const EmulatedNorFlashConfig& config)
      : clock_(clock), config_(config) {}
  /// Opens the image file, creating it erased (all 0xFF) when missing. False on failure.
  bool attach(const char* path);

  std::size_t sectors() const override { return config_.sectors; }
  std::size_t sector_size() const override { return config_.sector_size; }
  std::size_t program_unit() const override { return kProgramUnit; }
  Result read(std::size_t sector, std::size_t offset, std::uint8_t* data,
              std::size_t length) override;
  Result begin_erase(std::size_t sector) override;
  Result begin_program(std::size_t sector, std::size_t offset, const std::uint8_t* unit) override;
  Result poll() override;

  /// Erase parts one poll() writes at most, when it was not called for a while.
  static constexpr std::size_t kPartsPerPoll = 4;

 private:
  enum class Operation : std::uint8_t { kNone, kErasing, kProgramming };

  bool in_range(std::size_t sector, std::size_t offset, std::size_t length) const;
  void count_operation(bool erasing);
  bool put(std::uint32_t address, const std::uint8_t* data, std::size_t length);
  Result poll_erase();

  const Clock& clock_;
  EmulatedNorFlashConfig config_;
  int file_ = -1;
  Operation operation_ = Operation::kNone;
  std::size_t sector_ = 0;
  std::uint64_t started_us_ = 0;
  std::uint64_t busy_until_us_ = 0;
  std::size_t parts_erased_ = 0;
  std::uint32_t operations_ = 0;
};

}  // namespace psocal::hal::mps2
