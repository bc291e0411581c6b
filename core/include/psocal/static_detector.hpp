// Finds static intervals in a stream of count samples and turns each into a pose observation.
//
// A window of recent samples is static while its per-axis dispersion stays below a threshold,
// with hysteresis (enter below `enter_ug`, leave above `exit_ug`). Samples join the running
// interval only once they have left the window, so the samples that were in the window when
// motion was noticed (possibly already moving) are discarded. A sequence gap ends the interval
// the same way. O(window) work per sample, no heap.
#pragma once

#include "psocal/count_sample.hpp"
#include "psocal/status.hpp"
#include "psocal/types.hpp"

#include <array>
#include <cstdint>

namespace psocal {

/// Most samples in the dispersion window.
constexpr std::uint32_t kMaxDetectorWindow = 64;

/// The detector's thresholds: what a user tunes, apart from what the sensor fixes.
template <typename Scalar>
struct DetectorTuning {
  std::uint32_t window = 25;       ///< Samples in the dispersion window, 2..kMaxDetectorWindow.
  Scalar enter_ug = Scalar(3000);  ///< Dispersion below which the window is static, micro-g.
  Scalar exit_ug = Scalar(6000);   ///< Dispersion above which it is moving again, >= enter_ug.
  Scalar min_dwell_s = Scalar(1);  ///< Shortest static interval reported as a pose, seconds.
  /// Report a pose once its interval is this long, without waiting for motion (a new interval
  /// then begins); 0 waits for motion. Lets an operator see a pose taken while still.
  Scalar max_dwell_s = Scalar(0);
};

/// The detector's whole configuration: the tuning and what the sensor fixes.
template <typename Scalar>
struct DetectorConfig : DetectorTuning<Scalar> {
  SampleKind kind = SampleKind::kAccumulated;  ///< How to read counts.
  Vec3<Scalar> scale = Vec3<Scalar>::Ones();   ///< Nominal counts (per second) per g, > 0.
};

/// One static interval, summarised.
template <typename Scalar>
struct PoseObservation {
  Vec3<Scalar> mean = Vec3<Scalar>::Zero();            ///< Counts per second (or counts).
  Vec3<Scalar> standard_error = Vec3<Scalar>::Zero();  ///< Of the mean, same unit.
  Scalar duration_s = Scalar(0);     ///< Summed gate intervals of the samples averaged.
  std::uint32_t samples = 0;         ///< Samples averaged.
  std::uint32_t first_sequence = 0;  ///< Sequence number of the first sample averaged.
};

/// What one push() found.
enum class DetectorEvent : std::uint8_t {
  kNone,      ///< Nothing to report.
  kPose,      ///< A static interval ended; pose() holds it.
  kGap,       ///< A sequence gap ended (or restarted) the window; no pose.
  kRejected,  ///< The sample was invalid (zero interval, overflowing rate); nothing changed.
};

/// The checks configure() applies: kOk, or its refusal (below) for `config`.
template <typename Scalar>
Status validate(const DetectorConfig<Scalar>& config);

template <typename Scalar>
class StaticDetector {
 public:
  /// Checks and takes the configuration, then resets. kInvalidArgument for a window out of
  /// range, exit below enter or non-positive thresholds; kZeroNorm for a non-positive scale;
  /// kNonFiniteInput for NaN.
  Status configure(const DetectorConfig<Scalar>& config);
  /// Forgets the window and any running interval.
  void reset();
  /// Feeds one sample.
  DetectorEvent push(const CountSample& sample);
  /// Ends a running interval now (end of a recording); kPose when it was long enough.
  DetectorEvent flush();

  /// The pose of the last kPose event.
  const PoseObservation<Scalar>& pose() const { return pose_; }
  /// True while the window is static.
  bool is_static() const { return static_; }
  /// Dispersion of the current window (largest axis standard deviation), micro-g.
  Scalar dispersion_ug() const { return dispersion_ug_; }
  /// Gaps seen since configure(); only grows.
  std::uint32_t gaps() const { return gaps_; }
  /// Samples rejected since configure(); only grows.
  std::uint32_t rejected() const { return rejected_; }
  /// Static intervals dropped for being shorter than min_dwell_s; only grows.
  std::uint32_t short_intervals() const { return short_intervals_; }

 private:
  struct Entry {
    Vec3<Scalar> value;
    Scalar seconds;
    std::uint32_t sequence;
  };
  void add_to_interval(const Entry& e);
  DetectorEvent end_interval();
  Scalar window_dispersion() const;

  DetectorConfig<Scalar> config_{};
  std::array<Entry, kMaxDetectorWindow> ring_{};
  std::uint32_t head_ = 0;  // index of the oldest entry
  std::uint32_t filled_ = 0;
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  bool static_ = false;
  Scalar dispersion_ug_ = Scalar(0);
  // Running interval, summed relative to its first value so float keeps its precision.
  Vec3<Scalar> reference_ = Vec3<Scalar>::Zero();
  Vec3<Scalar> sum_ = Vec3<Scalar>::Zero();
  Vec3<Scalar> sum_squares_ = Vec3<Scalar>::Zero();
  Scalar seconds_ = Scalar(0);
  std::uint32_t count_ = 0;
  std::uint32_t first_sequence_ = 0;
  PoseObservation<Scalar> pose_{};
  std::uint32_t gaps_ = 0;
  std::uint32_t rejected_ = 0;
  std::uint32_t short_intervals_ = 0;
};

}  // namespace psocal
