// Little-endian fields of the stored layouts (records, the thermal model): IEEE-754 values
// travel as their bit patterns, so a layout is the same on every target.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace psocal::firmware::layout {

// The header every stored layout begins with: magic, version, length, write counter. A later
// version keeps the magic and version where they are, so a reader can name it.
constexpr std::size_t kMagicAt = 0, kVersionAt = 4, kLengthAt = 6, kCounterAt = 8;
constexpr std::size_t kHeaderSize = kCounterAt + 4;

/// True when write counter `a` is newer than `b`: a serial-number comparison, so a counter may
/// wrap (a tie at half the range, which only crafted slots reach, is "not newer").
inline bool newer_counter(std::uint32_t a, std::uint32_t b) {
  return static_cast<std::int32_t>(a - b) > 0;
}

inline void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
inline std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
inline void put_f64(std::uint8_t* p, double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  put_u64(p, bits);
}
inline void put_f32(std::uint8_t* p, float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  put_u32(p, bits);
}
inline double get_f64(const std::uint8_t* p) {
  const std::uint64_t bits = get_u64(p);
  double v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}
inline float get_f32(const std::uint8_t* p) {
  const std::uint32_t bits = get_u32(p);
  float v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

/// `N` erased bytes in read-only memory (flash on the MCU): what a write that erases a slot
/// sends when the writer's own buffer holds something it still needs.
template <std::size_t N>
struct ErasedBlock {
  std::uint8_t bytes[N];
};
template <std::size_t N>
constexpr ErasedBlock<N> make_erased_block() {
  ErasedBlock<N> block{};
  for (auto& byte : block.bytes) byte = 0xFF;
  return block;
}
template <std::size_t N>
inline constexpr ErasedBlock<N> kErasedBlock = make_erased_block<N>();

/// True when every byte is 0xFF (an erased slot).
inline bool erased(const std::uint8_t* bytes, std::size_t length) {
  for (std::size_t i = 0; i < length; ++i) {
    if (bytes[i] != 0xFF) return false;
  }
  return true;
}

/// Writes the header fields (the rest of the layout is the caller's).
inline void put_header(std::uint8_t* out, std::uint32_t magic, std::uint16_t version,
                       std::uint16_t length, std::uint32_t write_counter) {
  put_u32(out + kMagicAt, magic);
  put_u16(out + kVersionAt, version);
  put_u16(out + kLengthAt, length);
  put_u32(out + kCounterAt, write_counter);
}

}  // namespace psocal::firmware::layout
