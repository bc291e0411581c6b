// What every recording the readers return must satisfy (candump and column targets).
#pragma once

#include "fuzz_support.hpp"

#include "psocal/sim/recording.hpp"

#include <cmath>

namespace psocal::fuzz {

inline void check_recording(const sim::Recording& r) {
  PSOCAL_FUZZ_CHECK(!r.samples.empty() && r.samples.size() == r.time_s.size(),
                    "a recording without samples, or with times and samples apart");
  PSOCAL_FUZZ_CHECK(std::isfinite(r.gate_seconds) && r.gate_seconds > 0, "gate not positive");
  for (std::size_t i = 0; i < r.samples.size(); ++i) {
    PSOCAL_FUZZ_CHECK(std::isfinite(r.time_s[i]), "a non-finite time");
    PSOCAL_FUZZ_CHECK(r.samples[i].interval_us > 0, "a sample with a zero interval");
    if (i > 0) {
      PSOCAL_FUZZ_CHECK(r.time_s[i] > r.time_s[i - 1], "time does not increase");
      PSOCAL_FUZZ_CHECK(r.samples[i].sequence > r.samples[i - 1].sequence,
                        "sequence does not increase");
    }
  }
}

}  // namespace psocal::fuzz
