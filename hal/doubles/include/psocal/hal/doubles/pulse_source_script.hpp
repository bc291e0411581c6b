// Test double: a pulse source that plays back a script of reads the test wrote (samples, gaps
// in the sequence, overruns), in a fixed-capacity ring so that heap-free tests can use it.
#pragma once

#include "psocal/hal/pulse_source.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace psocal::hal {

template <std::size_t Capacity = 64>
class PulseSourceScript final : public PulseSource {
  static_assert(Capacity > 0, "a script holds at least one read");

 public:
  explicit PulseSourceScript(PulseKind kind = PulseKind::kAccumulated) : kind_(kind) {}

  PulseRead poll(PulseSample& out) override {
    ++polls;
    if (size_ == 0) return PulseRead::kNone;
    const Entry& entry = entries_[head_];
    head_ = (head_ + 1) % Capacity;
    --size_;
    out = entry.sample;
    return entry.read;
  }
  PulseKind kind() const override { return kind_; }

  /// Queues the next sample (sequence one past the last); false when the script is full.
  bool push(const std::int32_t (&counts)[3], std::uint32_t interval_us = 10000) {
    return queue(PulseRead::kSample, counts, interval_us);
  }
  /// Loses `lost` samples silently: the next pushed sample's sequence jumps by lost + 1.
  void skip(std::uint32_t lost) { next_sequence_ += lost; }
  /// Queues a sample the source reports as the first after `lost` lost samples (kOverrun).
  bool push_after_overrun(const std::int32_t (&counts)[3], std::uint32_t lost,
                          std::uint32_t interval_us = 10000) {
    skip(lost);
    return queue(PulseRead::kOverrun, counts, interval_us);
  }
  /// Reads still queued.
  std::size_t pending() const { return size_; }

  std::uint32_t polls = 0;  ///< poll() calls so far, kNone answers included.

 private:
  struct Entry {
    PulseRead read = PulseRead::kNone;
    PulseSample sample;
  };
  bool queue(PulseRead read, const std::int32_t (&counts)[3], std::uint32_t interval_us) {
    if (size_ == Capacity) return false;
    Entry& entry = entries_[(head_ + size_) % Capacity];
    entry.read = read;
    for (int a = 0; a < 3; ++a) entry.sample.counts[a] = counts[a];
    entry.sample.interval_us = interval_us;
    entry.sample.sequence = next_sequence_++;
    ++size_;
    return true;
  }

  PulseKind kind_;
  std::array<Entry, Capacity> entries_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::uint32_t next_sequence_ = 0;
};

}  // namespace psocal::hal
