// hal::DigitalIo of the MPS2 boards: the status LED on the FPGA's LED register (FPGAIO LED0,
// bit 0, at 0x40028000 on the AN385/AN386; QEMU models it). QEMU gives the board's push
// buttons and switches no input, so the calibrate strap and the service interlock are a
// documented stand-in: levels fixed for the boot, from the boot arguments (strap=1,
// interlock=1). A board with real input pins reads them here instead. Thread context.
#pragma once

#include "psocal/hal/digital_io.hpp"

#include <cstdint>

namespace psocal::hal::mps2 {

class BoardLines final : public DigitalIo {
 public:
  BoardLines(bool strap_asserted, bool interlock_asserted)
      : strap_(strap_asserted), interlock_(interlock_asserted) {}

  Result write(LineRole role, bool asserted) override;
  Result read(LineRole role, bool& asserted) override;

 private:
  bool strap_;
  bool interlock_;
};

}  // namespace psocal::hal::mps2
