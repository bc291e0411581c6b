// How long classic CAN frames take on the wire, and the bus load they make: the exact bit
// count of a frame (11-bit identifier, data frame) with its stuff bits, computed from the
// frame's own bits and CRC-15, the worst case the standard allows, and a meter of the load
// a stream of frames puts on a bus of a given bit rate.
#pragma once

#include "psocal/hal/can_link.hpp"

#include <cstdint>
#include <vector>

namespace psocal::sim {

/// Bits from start of frame to the end of the CRC field (the part that is bit-stuffed) of a
/// classic data frame with an 11-bit identifier and `length` bytes: 1 + 11 + 3 + 4 + 8n + 15.
constexpr std::uint32_t stuffed_region_bits(std::uint8_t length) { return 34u + 8u * length; }
/// Bits after the CRC that are never stuffed: CRC and ACK delimiters, ACK slot, end of frame
/// (7) and the intermission (3) before the next frame may start.
constexpr std::uint32_t kUnstuffedTailBits = 13;
/// The longest the frame can be: one stuff bit per four bits after the first.
constexpr std::uint32_t worst_case_frame_bits(std::uint8_t length) {
  return stuffed_region_bits(length) + (stuffed_region_bits(length) - 1u) / 4u + kUnstuffedTailBits;
}
/// The frame without stuff bits.
constexpr std::uint32_t unstuffed_frame_bits(std::uint8_t length) {
  return stuffed_region_bits(length) + kUnstuffedTailBits;
}

/// The frame's exact length on the wire, stuff bits and intermission included.
std::uint32_t frame_bits(const hal::CanFrame& frame);

/// Sums the bits of the frames seen, overall and per window, for load at any bit rate.
class BusLoadMeter {
 public:
  /// `window_us`: the length of the windows the peak load is taken over, > 0.
  explicit BusLoadMeter(std::uint64_t window_us = 100000) : window_us_(window_us) {}
  /// A frame that reached the wire at `time_us`.
  void add(const hal::CanFrame& frame, std::uint64_t time_us);
  std::uint64_t frames() const { return frames_; }
  std::uint64_t bits() const { return bits_; }
  /// Mean load over [first frame's window, `end_us`) at `bit_rate` bit/s, 0..1 (or more: an
  /// offered load a real bus of that rate could not carry).
  double mean_load(double bit_rate, std::uint64_t end_us) const;
  /// Highest load of one window at `bit_rate`.
  double peak_load(double bit_rate) const;

 private:
  std::uint64_t window_us_;
  std::uint64_t frames_ = 0;
  std::uint64_t bits_ = 0;
  std::uint64_t start_us_ = 0;
  std::vector<std::uint64_t> window_bits_;
};

}  // namespace psocal::sim
