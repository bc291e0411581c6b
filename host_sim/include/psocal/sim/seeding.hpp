// Seeds derived from a run's seed, so that independent parts of a simulation get independent
// random streams and a trial's streams depend only on (seed, trial index).
#pragma once

#include <cstdint>

namespace psocal::sim {

/// splitmix64 finaliser of seed + stream: consecutive seeds give unrelated streams.
constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + stream * 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace psocal::sim
