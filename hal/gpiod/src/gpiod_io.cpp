#include "psocal/hal/gpiod/gpiod_io.hpp"

#include "gpiod_lines.hpp"

#include <exception>

namespace psocal::hal {

struct GpiodIo::Lines {
  gpiod::line led;
  gpiod::line strap;
  gpiod::line interlock;
};

GpiodIo::GpiodIo(std::unique_ptr<Lines> lines) : lines_(std::move(lines)) {}
GpiodIo::~GpiodIo() = default;

std::unique_ptr<GpiodIo> GpiodIo::open(const GpioIoConfig& config, std::string& error) {
  auto lines = std::make_unique<Lines>();
  try {
    auto request_line = [&](const GpioLineConfig& line_config, int direction, gpiod::line& out) {
      if (line_config.name.empty()) return;
      out = detail::find_named_line(config.chip, line_config.name);
      gpiod::line_request request;
      request.consumer = kGpioConsumer;
      request.request_type = direction;
      request.flags = detail::request_flags(line_config);
      out.request(request, 0);
    };
    request_line(config.status_led, gpiod::line_request::DIRECTION_OUTPUT, lines->led);
    request_line(config.calibrate_strap, gpiod::line_request::DIRECTION_INPUT, lines->strap);
    request_line(config.service_interlock, gpiod::line_request::DIRECTION_INPUT, lines->interlock);
  } catch (const std::exception& e) {
    error = e.what();
    return nullptr;
  }
  return std::unique_ptr<GpiodIo>(new GpiodIo(std::move(lines)));
}

Result GpiodIo::write(LineRole role, bool asserted) {
  if (role != LineRole::kStatusLed) return Result::kInvalidArgument;
  if (!lines_->led) return Result::kUnavailable;
  try {
    lines_->led.set_value(asserted ? 1 : 0);  // libgpiod applies active-low
  } catch (const std::exception&) {
    return Result::kIoError;
  }
  return Result::kOk;
}

Result GpiodIo::read(LineRole role, bool& asserted) {
  const gpiod::line* line = nullptr;
  switch (role) {
    case LineRole::kStatusLed: line = &lines_->led; break;
    case LineRole::kCalibrateStrap: line = &lines_->strap; break;
    case LineRole::kServiceInterlock: line = &lines_->interlock; break;
  }
  if (line == nullptr || !*line) return Result::kUnavailable;
  try {
    asserted = line->get_value() != 0;
  } catch (const std::exception&) {
    return Result::kIoError;
  }
  return Result::kOk;
}

}  // namespace psocal::hal
