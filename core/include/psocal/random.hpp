// A small deterministic PRNG (xoshiro128**), seeded by the caller: no global state, no clock.
#pragma once

#include <cstdint>

namespace psocal {

class Random {
 public:
  /// Expands a 32-bit seed into the 128-bit state (splitmix32); every seed, 0 included, is valid.
  explicit Random(std::uint32_t seed = 0) { reseed(seed); }

  /// Restarts the sequence from `seed`.
  void reseed(std::uint32_t seed) {
    for (std::uint32_t& word : state_) {
      seed += 0x9E3779B9u;
      std::uint32_t z = seed;
      z = (z ^ (z >> 16)) * 0x85EBCA6Bu;
      z = (z ^ (z >> 13)) * 0xC2B2AE35u;
      word = z ^ (z >> 16);
    }
  }

  /// Next 32 random bits.
  std::uint32_t next() {
    const std::uint32_t result = rotl(state_[1] * 5u, 7) * 9u;
    const std::uint32_t t = state_[1] << 9;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 11);
    return result;
  }

  /// Uniform in [0, 1), 24 bits: the same sequence for float and double.
  template <typename Scalar>
  Scalar uniform() {
    return static_cast<Scalar>(next() >> 8) * static_cast<Scalar>(1.0 / 16777216.0);
  }

 private:
  static std::uint32_t rotl(std::uint32_t x, int k) { return (x << k) | (x >> (32 - k)); }
  std::uint32_t state_[4]{};
};

}  // namespace psocal
