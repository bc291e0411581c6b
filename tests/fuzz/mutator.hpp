// A small deterministic input mutator for the replay binaries' --mutate mode: `make test` runs
// a short fuzzing session of every target with the ordinary compiler (and the sanitize
// preset's), with no libFuzzer. It has no coverage feedback; it mutates the corpus inputs the
// way libFuzzer's basic mutators do (bit flips, byte values, inserted, erased, duplicated and
// spliced ranges), so each session is the same for a seed and a failure reproduces.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace psocal::fuzz {

class Mutator {
 public:
  using Bytes = std::vector<std::uint8_t>;

  /// `max_size`: no mutant grows beyond it.
  Mutator(std::uint64_t seed, std::size_t max_size) : state_(seed | 1u), max_size_(max_size) {}

  /// `base` changed by one to four mutations; `other` (another input) is what a splice takes
  /// bytes from.
  Bytes mutate(const Bytes& base, const Bytes& other) {
    Bytes out = base;
    const int count = 1 + static_cast<int>(below(4));
    for (int i = 0; i < count; ++i) mutate_once(out, other);
    if (out.size() > max_size_) out.resize(max_size_);
    return out;
  }

  /// A value in 0..n-1 (0 when n is 0).
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }

 private:
  std::uint64_t next() {  // xorshift64*
    state_ ^= state_ >> 12;
    state_ ^= state_ << 25;
    state_ ^= state_ >> 27;
    return state_ * 0x2545F4914F6CDD1Dull;
  }
  std::uint8_t byte() { return static_cast<std::uint8_t>(next() >> 56); }

  void mutate_once(Bytes& out, const Bytes& other) {
    static constexpr std::uint8_t kInteresting[] = {0x00, 0x01, 0x7F, 0x80, 0xFF, 0x0D, 0x0A, 0x20};
    if (out.empty()) {
      out.push_back(byte());
      return;
    }
    const std::size_t at = below(out.size());
    switch (below(7)) {
      case 0: out[at] ^= static_cast<std::uint8_t>(1u << below(8)); break;
      case 1: out[at] = byte(); break;
      case 2: out[at] = kInteresting[below(sizeof kInteresting)]; break;
      case 3:
        out.insert(out.begin() + static_cast<std::ptrdiff_t>(at), 1 + below(4), byte());
        break;
      case 4: {
        const std::size_t n = std::min(out.size() - at, 1 + below(16));
        out.erase(out.begin() + static_cast<std::ptrdiff_t>(at),
                  out.begin() + static_cast<std::ptrdiff_t>(at + n));
        break;
      }
      case 5: {  // a range of itself repeated in place
        const std::size_t n = std::min(out.size() - at, 1 + below(32));
        const Bytes range(out.begin() + static_cast<std::ptrdiff_t>(at),
                          out.begin() + static_cast<std::ptrdiff_t>(at + n));
        out.insert(out.begin() + static_cast<std::ptrdiff_t>(at), range.begin(), range.end());
        break;
      }
      default: {  // splice: the rest from another input
        if (other.empty()) break;
        const std::size_t from = below(other.size());
        out.resize(at);
        out.insert(out.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
        break;
      }
    }
  }

  std::uint64_t state_;
  std::size_t max_size_;
};

}  // namespace psocal::fuzz
