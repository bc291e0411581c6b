// A front-end's pulse counter for tests: whole pulses per gate interval, the fraction of a
// pulse carried into the next gate, so that the counts average to the rate exactly.
#pragma once

#include <cmath>
#include <cstdint>

namespace psocal::testing {

class PulseAccumulator {
 public:
  /// Whole pulses of one gate of `seconds` at `rate` (per axis, pulses per second; anything
  /// indexable as rate(a), such as an Eigen vector).
  template <typename Rate>
  void gate(const Rate& rate, double seconds, std::int32_t (&counts)[3]) {
    for (int a = 0; a < 3; ++a) {
      const double pulses = static_cast<double>(rate(a)) * seconds + carry_[a];
      const double whole = std::floor(pulses);
      carry_[a] = pulses - whole;
      counts[a] = static_cast<std::int32_t>(whole);
    }
  }

 private:
  double carry_[3] = {0, 0, 0};
};

}  // namespace psocal::testing
