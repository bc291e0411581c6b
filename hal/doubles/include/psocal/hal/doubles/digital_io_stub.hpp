// Test double: lines whose inputs the test sets and whose outputs it reads back.
#pragma once

#include "psocal/hal/digital_io.hpp"

namespace psocal::hal {

class DigitalIoStub final : public DigitalIo {
 public:
  Result write(LineRole role, bool asserted) override {
    if (role != LineRole::kStatusLed) return Result::kInvalidArgument;
    led = asserted;
    ++led_writes;
    return Result::kOk;
  }
  Result read(LineRole role, bool& asserted) override {
    switch (role) {
      case LineRole::kStatusLed: asserted = led; return Result::kOk;
      case LineRole::kCalibrateStrap: asserted = strap; return Result::kOk;
      case LineRole::kServiceInterlock: asserted = interlock; return Result::kOk;
    }
    return Result::kInvalidArgument;
  }

  bool led = false;
  int led_writes = 0;
  bool strap = false;
  bool interlock = false;
};

}  // namespace psocal::hal
