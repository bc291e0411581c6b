#include "psocal/sim/backends/sim_digital_io.hpp"

namespace psocal::sim {

hal::Result SimDigitalIo::write(hal::LineRole role, bool asserted) {
  if (index(role) >= level_.size()) return hal::Result::kInvalidArgument;
  if (!present_[index(role)]) return hal::Result::kUnavailable;
  if (role != hal::LineRole::kStatusLed) return hal::Result::kInvalidArgument;
  ++led_writes_;
  // The first write is a transition too: before it the line's level is unknown.
  if (led_history_.empty() || led() != asserted) {
    led_history_.push_back({clock_.now_us(), asserted});
  }
  set(role, asserted);
  return hal::Result::kOk;
}

hal::Result SimDigitalIo::read(hal::LineRole role, bool& asserted) {
  if (index(role) >= level_.size()) return hal::Result::kInvalidArgument;
  if (!present_[index(role)]) return hal::Result::kUnavailable;
  asserted = level_[index(role)];
  return hal::Result::kOk;
}

}  // namespace psocal::sim
