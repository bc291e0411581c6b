// Test double: a keyed, deterministic message authenticator that is NOT cryptographic (FNV-1a
// over key and message, spread over the output). Different keys or messages give different
// MACs, which is all the firmware's logic needs; tests of the cryptography itself use the
// mbedTLS backend. Heap-free; a knob makes it fail.
#pragma once

#include "psocal/hal/message_authenticator.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal::hal {

class MacStub final : public MessageAuthenticator {
 public:
  /// A stub keyed with `length` bytes (copied, up to kMaxKey; a longer key is cut).
  MacStub(const std::uint8_t* key, std::size_t length) {
    key_length_ = length < kMaxKey ? length : kMaxKey;
    for (std::size_t i = 0; i < key_length_; ++i) key_[i] = key[i];
  }

  Result mac(const std::uint8_t* message, std::size_t length,
             std::uint8_t (&out)[kMacSize]) override {
    ++calls;
    if (fail != Result::kOk) return fail;
    std::uint32_t h = 2166136261u;
    for (std::size_t i = 0; i < key_length_; ++i) h = (h ^ key_[i]) * 16777619u;
    h = (h ^ static_cast<std::uint32_t>(key_length_)) * 16777619u;
    for (std::size_t i = 0; i < length; ++i) h = (h ^ message[i]) * 16777619u;
    for (std::size_t i = 0; i < kMacSize; ++i) {
      h = (h ^ static_cast<std::uint32_t>(i)) * 16777619u;
      out[i] = static_cast<std::uint8_t>(h >> 24);
    }
    return Result::kOk;
  }

  static constexpr std::size_t kMaxKey = 64;
  Result fail = Result::kOk;  ///< Set to make every mac() fail with this code.
  std::uint32_t calls = 0;    ///< mac() calls so far.

 private:
  std::uint8_t key_[kMaxKey] = {};
  std::size_t key_length_ = 0;
};

}  // namespace psocal::hal
