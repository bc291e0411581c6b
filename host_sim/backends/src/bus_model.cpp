#include "psocal/sim/backends/bus_model.hpp"

#include <algorithm>

namespace psocal::sim {
namespace {

// CRC-15/CAN: polynomial 0x4599 over the bits from start of frame to the end of the data.
std::uint32_t crc15(const std::vector<bool>& bits) {
  std::uint32_t crc = 0;
  for (bool bit : bits) {
    const bool top = ((crc >> 14) & 1u) != 0;
    crc = (crc << 1) & 0x7FFFu;
    if (top != bit) crc ^= 0x4599u;
  }
  return crc;
}

void push(std::vector<bool>& bits, std::uint32_t value, unsigned width) {
  for (unsigned i = width; i-- > 0;) bits.push_back(((value >> i) & 1u) != 0);
}

}  // namespace

std::uint32_t frame_bits(const hal::CanFrame& frame) {
  const std::uint8_t length = frame.length > 8 ? std::uint8_t{8} : frame.length;
  std::vector<bool> bits;
  bits.reserve(stuffed_region_bits(length));
  bits.push_back(false);              // start of frame (dominant)
  push(bits, frame.id & 0x7FFu, 11);  // identifier
  push(bits, 0, 3);                   // RTR (data frame), IDE (standard), r0
  push(bits, length, 4);              // DLC
  for (std::uint8_t i = 0; i < length; ++i) push(bits, frame.data[i], 8);
  push(bits, crc15(bits), 15);
  // After five equal bits in a row the transmitter inserts one of the other level, which
  // itself counts towards the next run.
  std::uint32_t stuffed = 0;
  unsigned run = 0;
  bool level = !bits.front();
  for (bool bit : bits) {
    run = bit == level ? run + 1 : 1;
    level = bit;
    if (run == 5) {
      ++stuffed;
      level = !level;
      run = 1;
    }
  }
  return static_cast<std::uint32_t>(bits.size()) + stuffed + kUnstuffedTailBits;
}

void BusLoadMeter::add(const hal::CanFrame& frame, std::uint64_t time_us) {
  if (frames_ == 0) start_us_ = time_us - time_us % window_us_;
  const std::uint32_t bits = frame_bits(frame);
  ++frames_;
  bits_ += bits;
  const std::size_t window = static_cast<std::size_t>((time_us - start_us_) / window_us_);
  if (window_bits_.size() <= window) window_bits_.resize(window + 1, 0);
  window_bits_[window] += bits;
}

double BusLoadMeter::mean_load(double bit_rate, std::uint64_t end_us) const {
  if (frames_ == 0 || end_us <= start_us_) return 0.0;
  return static_cast<double>(bits_) / (bit_rate * static_cast<double>(end_us - start_us_) * 1e-6);
}

double BusLoadMeter::peak_load(double bit_rate) const {
  const std::uint64_t most =
      window_bits_.empty() ? 0 : *std::max_element(window_bits_.begin(), window_bits_.end());
  return static_cast<double>(most) / (bit_rate * static_cast<double>(window_us_) * 1e-6);
}

}  // namespace psocal::sim
