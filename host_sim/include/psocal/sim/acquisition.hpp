// From a recorded count stream to a judged calibration, as the firmware does it on line:
// StaticDetector finds the static intervals, PoseSet merges repeated directions,
// CalibrationProblem, Calibrator<double> and assess() solve and judge.
#pragma once

#include "psocal/calibrator.hpp"
#include "psocal/fixture_alignment.hpp"
#include "psocal/pose_set.hpp"
#include "psocal/quality.hpp"
#include "psocal/sim/recording.hpp"
#include "psocal/static_detector.hpp"

#include <optional>
#include <string>
#include <vector>

namespace psocal::sim {

struct AcquisitionSettings {
  /// The data sheet. Its scale and zero_g also set the detector's and the pose set's units.
  NominalSensor<double> nominal{};
  /// How the recording's counts read (the detector's kind).
  SampleKind sample_kind = SampleKind::kAccumulated;
  /// Window and thresholds; the detector's scale is the nominal's.
  DetectorTuning<double> detector{};
  /// Merging and sufficiency; the pose set's scale, zero_g and gravity are the nominal's.
  PoseSetTuning<double> pose_set{};
  QualityConfig<double> quality{};
  CalibratorConfig<double> calibrator{};
  std::uint32_t seed = 1;  ///< Seeds the swarm.
  /// When set, align to a fixture whose up-directions are the schedule poses nearest each
  /// held pose, known to this 1-sigma (radians).
  std::optional<double> fixture_sigma_rad;
};

/// One static interval the detector reported, before merging.
struct DetectedInterval {
  PoseObservation<double> pose{};
  double start_s = 0.0;                   ///< Time stamp of its first sample.
  double end_s = 0.0;                     ///< Time stamp of its last sample.
  PoseAdded outcome = PoseAdded::kAdded;  ///< What the pose set did with it.
  std::size_t held = 0;                   ///< Index of the held pose it became or was merged into.
};

struct AcquisitionReport {
  Status status = Status::kBadState;  ///< kOk when a calibration was solved and assessed.
  std::string error;                  ///< What failed, when status is not kOk.
  std::vector<DetectedInterval> intervals;
  std::vector<PoseObservation<double>> poses;  ///< Held by the pose set, in its order.
  std::vector<double> pose_start_s;            ///< Time stamp of each held pose's first sample.
  std::uint32_t covered = 0;                   ///< Schedule poses covered.
  bool sufficient = false;                     ///< PoseSet::sufficient().
  std::uint32_t gaps = 0;                      ///< Detector: sequence gaps.
  std::uint32_t short_intervals = 0;           ///< Detector: static intervals under min_dwell_s.
  std::uint32_t rejected = 0;                  ///< Detector: invalid samples.
  CalibrationResult<double> result{};
  QualityReport<double> quality{};
  std::optional<FixtureAlignment<double>> fixture;
  std::vector<std::size_t> fixture_schedule_index;  ///< Schedule pose matched to each held pose.
};

/// Runs the pipeline on `recording`. Never throws on bad data: the report's status says what
/// stopped it (the detector's, pose set's, problem's, calibrator's or assessment's status).
AcquisitionReport acquire_and_calibrate(const Recording& recording,
                                        const AcquisitionSettings& settings);

}  // namespace psocal::sim
