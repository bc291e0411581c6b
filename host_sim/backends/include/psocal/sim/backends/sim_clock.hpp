// A clock that only the simulation moves: every node of one simulation reads the same time,
// and a run is reproducible whatever the host's speed.
#pragma once

#include "psocal/hal/clock.hpp"

#include <cstdint>

namespace psocal::sim {

class SimClock final : public hal::Clock {
 public:
  /// Starts at `start_us` (1 s by default, so that 0 never means "now").
  explicit SimClock(std::uint64_t start_us = 1000000) : now_us_(start_us) {}
  std::uint64_t now_us() const override { return now_us_; }
  /// Moves time forward by `us` microseconds.
  void advance_us(std::uint64_t us) { now_us_ += us; }
  /// Moves time forward by `ms` milliseconds.
  void advance_ms(std::uint64_t ms) { now_us_ += ms * 1000u; }

 private:
  std::uint64_t now_us_;
};

}  // namespace psocal::sim
