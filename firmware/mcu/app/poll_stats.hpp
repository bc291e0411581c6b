// Instructions of every poll(), for the footprint: a histogram in 64-instruction buckets up
// to 64 Ki instructions (above that, the exact values of the largest are kept), so the
// worst, the 99th percentile and the mean come out of a run of any length in 4 KiB.
#pragma once

#include <cstddef>
#include <cstdint>

namespace psocal::mcu {

class PollStats {
 public:
  static constexpr std::uint32_t kBucket = 64;
  static constexpr std::size_t kBuckets = 1024;

  void add(std::uint64_t instructions) {
    ++count_;
    if (instructions > kTarget) ++above_target_;
    total_ += instructions;
    if (instructions > worst_) worst_ = instructions;
    const std::uint64_t bucket = instructions / kBucket;
    ++buckets_[bucket < kBuckets ? bucket : kBuckets - 1];
  }
  static constexpr std::uint64_t kTarget = 50000;  ///< The bound a poll should stay within.
  std::uint64_t count() const { return count_; }
  std::uint64_t above_target() const { return above_target_; }
  std::uint64_t worst() const { return worst_; }
  std::uint64_t mean() const { return count_ == 0 ? 0 : total_ / count_; }
  /// Upper edge of the bucket holding the given per-mille quantile (990: p99).
  std::uint64_t quantile(std::uint32_t per_mille) const {
    if (count_ == 0) return 0;
    const std::uint64_t rank = (count_ * per_mille + 999u) / 1000u;
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBuckets; ++i) {
      seen += buckets_[i];
      if (seen >= rank) return i + 1 < kBuckets ? (i + 1) * std::uint64_t{kBucket} : worst_;
    }
    return worst_;
  }

 private:
  std::uint32_t buckets_[kBuckets] = {};
  std::uint64_t count_ = 0;
  std::uint64_t above_target_ = 0;
  std::uint64_t total_ = 0;
  std::uint64_t worst_ = 0;
};

}  // namespace psocal::mcu
