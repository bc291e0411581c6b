// A NOR flash as a storage backend needs it: sectors erased to 0xFF, programmed in units that
// can only clear bits. A board implements it with its flash controller (on an STM32F4: FLASH
// with PSIZE x32, sectors 1 and 2 of 16 KiB); EmulatedNorFlash stands in for one under QEMU.
#pragma once

#include "psocal/hal/interface.hpp"
#include "psocal/hal/result.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal::hal::mps2 {

class NorFlash : public Interface {
 public:
  virtual std::size_t sectors() const = 0;
  virtual std::size_t sector_size() const = 0;
  /// Bytes one program operation writes (4 on an STM32F4 at 2.7-3.6 V, PSIZE x32).
  virtual std::size_t program_unit() const = 0;
  /// Reads bytes of a sector; waits for a program still in flight first.
  virtual Result read(std::size_t sector, std::size_t offset, std::uint8_t* data,
                      std::size_t length) = 0;
  /// Erases a whole sector to 0xFF; returns when it is done (hundreds of milliseconds).
  virtual Result erase(std::size_t sector) = 0;
  /// Programs one unit at `offset` (a multiple of program_unit()): each bit can only go from
  /// 1 to 0, so what lands is the old content AND `unit`.
  virtual Result program(std::size_t sector, std::size_t offset, const std::uint8_t* unit) = 0;

 protected:
  ~NorFlash() = default;
};

}  // namespace psocal::hal::mps2
