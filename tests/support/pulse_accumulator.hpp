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
    for (int a = 0; a < 3; ++a) counts[a] = carry(a, static_cast<double>(rate(a)) * seconds);
  }
  /// The same for a gate given in microseconds (rate * 1e-6 * gate_us, in that order, so the
  /// counts of a harness that states its gate so stay the same to the last bit).
  template <typename Rate>
  void gate_us(const Rate& rate, std::uint32_t gate_us, std::int32_t (&counts)[3]) {
    for (int a = 0; a < 3; ++a) {
      counts[a] = carry(a, static_cast<double>(rate(a)) * 1e-6 * static_cast<double>(gate_us));
    }
  }

 private:
  // The whole pulses of axis `a` this gate; the fraction waits for the next.
  std::int32_t carry(int a, double pulses_this_gate) {
    const double pulses = pulses_this_gate + carry_[a];
    const double whole = std::floor(pulses);
    carry_[a] = pulses - whole;
    return static_cast<std::int32_t>(whole);
  }

  double carry_[3] = {0, 0, 0};
};

}  // namespace psocal::testing
