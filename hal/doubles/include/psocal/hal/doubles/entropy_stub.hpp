// Test double: a deterministic entropy source (SplitMix64 from a seed the test picks), with a
// knob that makes it fail. Never a source for a real unit.
#pragma once

#include "psocal/hal/entropy_source.hpp"

#include <cstdint>

namespace psocal::hal {

class EntropyStub final : public EntropySource {
 public:
  explicit EntropyStub(std::uint64_t seed = 1) : state(seed) {}

  Result fill(std::uint8_t* data, std::size_t length) override {
    ++calls;
    if (fail != Result::kOk) return fail;
    for (std::size_t i = 0; i < length; ++i) {
      if (i % 8 == 0) word = next();
      data[i] = static_cast<std::uint8_t>(word >> (8 * (i % 8)));
    }
    return Result::kOk;
  }

  std::uint64_t state;        ///< Generator state; the same seed gives the same bytes.
  Result fail = Result::kOk;  ///< Set to make every fill() fail with this code.
  std::uint32_t calls = 0;    ///< fill() calls so far.

 private:
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t word = 0;
};

}  // namespace psocal::hal
