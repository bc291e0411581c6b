#include "psocal/sim/acquisition.hpp"

#include "psocal/schedule.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

namespace psocal::sim {
namespace {

bool failed(AcquisitionReport& report, Status status, const std::string& stage) {
  if (status == Status::kOk) return false;
  report.status = status;
  report.error = stage + ": " + to_string(status);
  return true;
}

// Time stamp of the sample with `sequence` (sequences increase through the recording).
double time_of(const Recording& r, std::uint32_t sequence) {
  const auto it = std::lower_bound(
      r.samples.begin(), r.samples.end(), sequence,
      [](const CountSample& s, std::uint32_t value) { return s.sequence < value; });
  const std::size_t i = it == r.samples.end() ? r.samples.size() - 1
                                              : static_cast<std::size_t>(it - r.samples.begin());
  return r.time_s[i];
}

// Offers `pose` to the set and notes which held pose it became or was merged into.
void record(AcquisitionReport& report, const Recording& recording, const NominalSensor<double>& n,
            PoseSet<double>& set, const PoseObservation<double>& pose) {
  DetectedInterval interval;
  interval.pose = pose;
  interval.start_s = time_of(recording, pose.first_sequence);
  // Intervals never span a gap, so the last sample is samples - 1 sequence steps on.
  interval.end_s = time_of(recording, pose.first_sequence + pose.samples - 1);
  if (set.add(pose, &interval.outcome) != Status::kOk) {
    // A pose at zero specific force, or a full set: noted, the others still count.
    interval.outcome = PoseAdded::kKeptExisting;
    interval.held = set.size();
    report.intervals.push_back(interval);
    return;
  }
  const Vec3<double> u = (pose.mean - n.zero_g).cwiseQuotient(n.scale).normalized();
  double nearest = -2.0;
  for (std::size_t i = 0; i < set.size(); ++i) {
    const double c = (set.pose(i).mean - n.zero_g).cwiseQuotient(n.scale).normalized().dot(u);
    if (c > nearest) {
      nearest = c;
      interval.held = i;
    }
  }
  report.intervals.push_back(interval);
}

}  // namespace

AcquisitionReport acquire_and_calibrate(const Recording& recording,
                                        const AcquisitionSettings& settings) {
  AcquisitionReport report;
  const NominalSensor<double>& nominal = settings.nominal;

  DetectorConfig<double> detector_config;
  static_cast<DetectorTuning<double>&>(detector_config) = settings.detector;
  detector_config.kind = settings.sample_kind;
  detector_config.scale = nominal.scale;
  StaticDetector<double> detector;
  if (failed(report, detector.configure(detector_config), "detector configuration")) return report;

  PoseSetConfig<double> set_config;
  static_cast<PoseSetTuning<double>&>(set_config) = settings.pose_set;
  set_config.scale = nominal.scale;
  set_config.zero_g = nominal.zero_g;
  set_config.gravity = nominal.gravity;
  PoseSet<double> set;
  if (failed(report, set.configure(set_config), "pose set configuration")) return report;

  for (const CountSample& sample : recording.samples) {
    if (detector.push(sample) == DetectorEvent::kPose)
      record(report, recording, nominal, set, detector.pose());
  }
  if (detector.flush() == DetectorEvent::kPose)
    record(report, recording, nominal, set, detector.pose());
  report.gaps = detector.gaps();
  report.short_intervals = detector.short_intervals();
  report.rejected = detector.rejected();
  for (std::size_t i = 0; i < set.size(); ++i) {
    report.poses.push_back(set.pose(i));
    report.pose_start_s.push_back(time_of(recording, set.pose(i).first_sequence));
  }
  report.covered = set.covered_count();
  report.sufficient = set.sufficient();

  CalibrationProblem<double> problem;
  if (failed(report, problem.set(set.means(), nominal), "calibration problem")) return report;
  // The calibrator holds its swarm inline; keep it off the stack.
  auto calibrator = std::make_unique<Calibrator<double>>();
  if (failed(report, calibrator->start(problem, settings.calibrator, settings.seed),
             "calibrator")) {
    return report;
  }
  if (failed(report, calibrator->run(), "calibration")) return report;
  report.result = calibrator->result();
  if (failed(report, assess(problem, report.result, settings.quality, report.quality),
             "assessment")) {
    return report;
  }

  if (settings.fixture_sigma_rad) {
    // The fixture's up-direction of each pose: the schedule pose it was meant to be.
    const auto schedule = twelve_position_schedule<double>();
    const double within = std::cos(set_config.coverage_deg * 3.14159265358979323846 / 180.0);
    std::vector<Vec3<double>> up;
    for (std::size_t i = 0; i < problem.pose_count(); ++i) {
      const Vec3<double> u = problem.normalised_pose(i).normalized();
      std::size_t best = 0;
      for (std::size_t k = 1; k < schedule.size(); ++k) {
        if (schedule[k].dot(u) > schedule[best].dot(u)) best = k;
      }
      if (!(schedule[best].dot(u) > within)) {
        report.status = Status::kInvalidArgument;
        report.error = "fixture alignment: pose " + std::to_string(i) +
                       " is not near any schedule pose: invalid_argument";
        return report;
      }
      report.fixture_schedule_index.push_back(best);
      up.push_back(schedule[best]);
    }
    FixtureAlignment<double> alignment;
    if (failed(report,
               align_to_fixture(problem, report.result, report.quality,
                                Span<Vec3<double>>{up.data(), up.size()},
                                *settings.fixture_sigma_rad, alignment),
               "fixture alignment")) {
      return report;
    }
    report.fixture = alignment;
  }
  report.status = Status::kOk;
  return report;
}

}  // namespace psocal::sim
