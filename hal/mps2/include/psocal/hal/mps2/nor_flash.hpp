// A NOR flash as a storage backend needs it: sectors erased to 0xFF, programmed in units that
// can only clear bits. A board implements it with its flash controller (on an STM32F4: FLASH
// with PSIZE x32, sectors 1 and 2 of 16 KiB); EmulatedNorFlash stands in for one under QEMU.
// Erase and program only start an operation, as a controller's start bit does; poll() says
// when it is over (the controller's busy flag and error bits), so nothing here waits.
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
  /// Reads bytes of a sector. kBusy while an operation is in flight.
  virtual Result read(std::size_t sector, std::size_t offset, std::uint8_t* data,
                      std::size_t length) = 0;
  /// Starts erasing a whole sector to 0xFF (it takes hundreds of milliseconds). kBusy while
  /// an operation is in flight; kIoError when the flash refuses.
  virtual Result begin_erase(std::size_t sector) = 0;
  /// Starts programming one unit at `offset` (a multiple of program_unit()): each bit can
  /// only go from 1 to 0, so what lands is the old content AND `unit`. kBusy as begin_erase().
  virtual Result begin_program(std::size_t sector, std::size_t offset,
                               const std::uint8_t* unit) = 0;
  /// Bounded work, never a wait: kBusy while the operation started runs, kOk once it is over
  /// (or none was started), kIoError once when it failed.
  virtual Result poll() = 0;

 protected:
  ~NorFlash() = default;
};

}  // namespace psocal::hal::mps2
