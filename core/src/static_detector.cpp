#include "psocal/static_detector.hpp"

namespace psocal {

template <typename Scalar>
Status validate(const DetectorConfig<Scalar>& config) {
  if (!all_finite(config.scale) || !std::isfinite(config.enter_ug) ||
      !std::isfinite(config.exit_ug) || !std::isfinite(config.min_dwell_s) ||
      !std::isfinite(config.max_dwell_s)) {
    return Status::kNonFiniteInput;
  }
  if (!(config.scale.minCoeff() > Scalar(0))) return Status::kZeroNorm;
  if (config.window < 2 || config.window > kMaxDetectorWindow || !(config.enter_ug > Scalar(0)) ||
      config.exit_ug < config.enter_ug || config.min_dwell_s < Scalar(0) ||
      config.max_dwell_s < Scalar(0) ||
      (config.max_dwell_s > Scalar(0) && config.max_dwell_s < config.min_dwell_s)) {
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

template <typename Scalar>
Status StaticDetector<Scalar>::configure(const DetectorConfig<Scalar>& config) {
  const Status status = validate(config);
  if (status != Status::kOk) return status;
  config_ = config;
  gaps_ = 0;
  rejected_ = 0;
  short_intervals_ = 0;
  have_sequence_ = false;
  reset();
  return Status::kOk;
}

template <typename Scalar>
void StaticDetector<Scalar>::reset() {
  head_ = 0;
  filled_ = 0;
  static_ = false;
  dispersion_ug_ = Scalar(0);
  count_ = 0;
  sum_.setZero();
  sum_squares_.setZero();
  seconds_ = Scalar(0);
}

template <typename Scalar>
void StaticDetector<Scalar>::add_to_interval(const Entry& e) {
  if (count_ == 0) {
    reference_ = e.value;
    first_sequence_ = e.sequence;
  }
  const Vec3<Scalar> d = e.value - reference_;
  sum_ += d;
  sum_squares_ += d.cwiseProduct(d);
  seconds_ += e.seconds;
  ++count_;
}

template <typename Scalar>
DetectorEvent StaticDetector<Scalar>::end_interval() {
  DetectorEvent event = DetectorEvent::kNone;
  if (count_ >= 2 && seconds_ >= config_.min_dwell_s) {
    const Scalar n = static_cast<Scalar>(count_);
    const Vec3<Scalar> mean_offset = sum_ / n;
    Vec3<Scalar> variance =
        (sum_squares_ - sum_.cwiseProduct(mean_offset)) / static_cast<Scalar>(count_ - 1);
    variance = variance.cwiseMax(Scalar(0));  // rounding can leave -0
    pose_.mean = reference_ + mean_offset;
    pose_.standard_error = (variance / n).cwiseSqrt();
    pose_.duration_s = seconds_;
    pose_.samples = count_;
    pose_.first_sequence = first_sequence_;
    event = DetectorEvent::kPose;
  } else if (count_ > 0) {
    ++short_intervals_;
  }
  count_ = 0;
  sum_.setZero();
  sum_squares_.setZero();
  seconds_ = Scalar(0);
  return event;
}

template <typename Scalar>
Scalar StaticDetector<Scalar>::window_dispersion() const {
  Vec3<Scalar> mean = Vec3<Scalar>::Zero();
  for (std::uint32_t i = 0; i < filled_; ++i) mean += ring_[i].value;
  mean /= static_cast<Scalar>(filled_);
  Vec3<Scalar> variance = Vec3<Scalar>::Zero();
  for (std::uint32_t i = 0; i < filled_; ++i) {
    const Vec3<Scalar> d = ring_[i].value - mean;
    variance += d.cwiseProduct(d);
  }
  variance /= static_cast<Scalar>(filled_ - 1);
  const Vec3<Scalar> sigma_g = variance.cwiseSqrt().cwiseQuotient(config_.scale);
  return sigma_g.maxCoeff() * Scalar(1e6);
}

template <typename Scalar>
DetectorEvent StaticDetector<Scalar>::push(const CountSample& sample) {
  if (sample.interval_us == 0) {
    ++rejected_;
    return DetectorEvent::kRejected;
  }
  const Scalar seconds = static_cast<Scalar>(sample.interval_us) * Scalar(1e-6);
  Vec3<Scalar> value(static_cast<Scalar>(sample.counts[0]), static_cast<Scalar>(sample.counts[1]),
                     static_cast<Scalar>(sample.counts[2]));
  if (config_.kind == SampleKind::kAccumulated) value /= seconds;
  if (!all_finite(value)) {
    ++rejected_;
    return DetectorEvent::kRejected;
  }

  DetectorEvent event = DetectorEvent::kNone;
  if (have_sequence_ && sample.sequence != last_sequence_ + 1u) {
    // What happened during the gap is unknown: end the interval without the window's samples.
    ++gaps_;
    event = end_interval();
    if (event == DetectorEvent::kNone) event = DetectorEvent::kGap;
    reset();
  }
  have_sequence_ = true;
  last_sequence_ = sample.sequence;

  const Entry entry{value, seconds, sample.sequence};
  if (filled_ == config_.window) {
    if (static_) {
      add_to_interval(ring_[head_]);  // the oldest sample leaves the window
      if (config_.max_dwell_s > Scalar(0) && seconds_ >= config_.max_dwell_s) {
        const DetectorEvent ended = end_interval();
        if (ended == DetectorEvent::kPose) event = ended;
      }
    }
    ring_[head_] = entry;
    head_ = (head_ + 1) % config_.window;
  } else {
    ring_[filled_++] = entry;
  }
  if (filled_ < config_.window) return event;

  dispersion_ug_ = window_dispersion();
  if (!static_ && dispersion_ug_ < config_.enter_ug) {
    static_ = true;
  } else if (static_ && dispersion_ug_ > config_.exit_ug) {
    static_ = false;
    const DetectorEvent ended = end_interval();
    if (ended == DetectorEvent::kPose) event = ended;
  }
  return event;
}

template <typename Scalar>
DetectorEvent StaticDetector<Scalar>::flush() {
  // At the end of a recording no motion followed, so the window's samples count too.
  if (static_) {
    for (std::uint32_t i = 0; i < filled_; ++i) add_to_interval(ring_[(head_ + i) % filled_]);
  }
  const DetectorEvent event = end_interval();
  reset();
  return event;
}

template Status validate(const DetectorConfig<float>&);
template Status validate(const DetectorConfig<double>&);
template class StaticDetector<float>;
template class StaticDetector<double>;

}  // namespace psocal
