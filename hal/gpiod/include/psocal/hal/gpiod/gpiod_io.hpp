// DigitalIo backend: the status LED, calibrate strap and service interlock as named GPIO lines.
#pragma once

#include "psocal/hal/digital_io.hpp"
#include "psocal/hal/gpiod/gpio_line.hpp"

#include <memory>
#include <string>

namespace psocal::hal {

struct GpioIoConfig {
  std::string chip;  ///< gpiochip name or path; empty: search every chip for each line.
  GpioLineConfig status_led;
  GpioLineConfig calibrate_strap;
  GpioLineConfig service_interlock;
};

class GpiodIo final : public DigitalIo {
 public:
  /// Requests every named line (the LED as an output, deasserted); nullptr with `error` set
  /// when a named line is missing or busy. Lines with an empty name stay kUnavailable.
  static std::unique_ptr<GpiodIo> open(const GpioIoConfig& config, std::string& error);
  ~GpiodIo();

  Result write(LineRole role, bool asserted) override;
  Result read(LineRole role, bool& asserted) override;

 private:
  struct Lines;
  explicit GpiodIo(std::unique_ptr<Lines> lines);
  std::unique_ptr<Lines> lines_;
};

}  // namespace psocal::hal
