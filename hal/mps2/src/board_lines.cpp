#include "psocal/hal/mps2/board_lines.hpp"

namespace psocal::hal::mps2 {
namespace {

volatile std::uint32_t& fpgaio_led() {
  return *reinterpret_cast<volatile std::uint32_t*>(std::uintptr_t{0x40028000u});
}

}  // namespace

Result BoardLines::write(LineRole role, bool asserted) {
  if (role != LineRole::kStatusLed) return Result::kInvalidArgument;
  const std::uint32_t others = fpgaio_led() & ~1u;
  fpgaio_led() = others | (asserted ? 1u : 0u);
  return Result::kOk;
}

Result BoardLines::read(LineRole role, bool& asserted) {
  switch (role) {
    case LineRole::kCalibrateStrap: asserted = strap_; return Result::kOk;
    case LineRole::kServiceInterlock: asserted = interlock_; return Result::kOk;
    case LineRole::kStatusLed: asserted = (fpgaio_led() & 1u) != 0u; return Result::kOk;
  }
  return Result::kInvalidArgument;
}

}  // namespace psocal::hal::mps2
