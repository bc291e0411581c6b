// The core problem and calibrator with hostile poses (NaN, infinities, huge or tiny counts,
// repeated or degenerate poses) and hostile nominal sensors: set() refuses with a status or
// the calibrator runs to an end within its step bound (no hang), and an ok result has finite
// parameters, a finite cost and a positive canonical diagonal.
#include "fuzz_support.hpp"

#include "psocal/calibrator.hpp"
#include "psocal/schedule.hpp"

#include <array>
#include <cmath>

namespace {

double value_from(psocal::fuzz::ByteReader& in, double typical) {
  const std::uint8_t how = in.u8();
  switch (how % 4) {
    case 0: return in.f64();                                                    // any bit pattern
    case 1: return typical * std::ldexp(1.0, static_cast<int>(in.u8()) - 128);  // any scale
    default: return typical * (1.0 + (static_cast<double>(in.u16()) - 32768.0) / 65536.0);
  }
}

bool finite(const psocal::Mat3<double>& m) { return m.allFinite(); }
bool finite(const psocal::Vec3<double>& v) { return v.allFinite(); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace psocal;
  fuzz::ByteReader in(data, size);
  NominalSensor<double> nominal;
  const std::uint8_t flags = in.u8();
  nominal.scale.setConstant(5.6e5);
  if (flags & 1) {
    for (int a = 0; a < 3; ++a) nominal.scale(a) = value_from(in, 5.6e5);
    for (int a = 0; a < 3; ++a) nominal.zero_g(a) = value_from(in, 1000.0);
    nominal.scale_tolerance = value_from(in, 0.15);
    nominal.cross_axis_bound = value_from(in, 0.05);
    nominal.bias_bound = value_from(in, 0.1);
    nominal.gravity = value_from(in, 1.0);
  }
  const std::size_t count = in.u8() % (kMaxPoses + 4);
  std::array<Vec3<double>, kMaxPoses + 4> poses{};
  const auto schedule = twelve_position_schedule<double>();
  for (std::size_t j = 0; j < count; ++j) {
    for (int a = 0; a < 3; ++a) {
      poses[j](a) = (flags & 2) ? value_from(in, 5.6e5 * schedule[j % kSchedulePoses](a) + 1.0)
                                : 5.6e5 * schedule[j % kSchedulePoses](a) +
                                      (static_cast<double>(in.u16()) - 32768.0);
    }
  }
  CalibrationProblem<double> problem;
  if (problem.set(Span<Vec3<double>>{poses.data(), count}, nominal) != Status::kOk) {
    PSOCAL_FUZZ_CHECK(problem.pose_count() == 0, "a refused problem keeps poses");
    return 0;
  }
  CalibratorConfig<double> config;
  config.polish = (flags & 4) == 0;
  config.swarm.max_iterations = 1 + in.u8() % 40u;
  config.swarm.schedule_iterations = config.swarm.max_iterations;
  config.polish_config.max_iterations = 1 + in.u8() % 40u;
  if (flags & 8) config.space = Parameterization::kFull12;
  if (flags & 16) config.search = Search::kSwarm;  // the paper's method, no closed form
  config.robust = (flags & 32) != 0;
  Calibrator<double> calibrator;
  if (calibrator.start(problem, config, in.u32()) != Status::kOk) return 0;
  // Every stage is bounded: the closed form folds a few poses a step, the polish and the swarm
  // have their budgets (a swarm iteration takes up to one step per particle), the certificate
  // three parts, the outlier search a few poses or one row of pairs a step; a fallback or the
  // robust fit's refits repeat them at most once per pose.
  const std::uint32_t stage =
      (config.swarm.max_iterations + 1) * static_cast<std::uint32_t>(kSwarmSize) +
      2 * config.polish_config.max_iterations + 2 * static_cast<std::uint32_t>(kMaxPoses) + 16;
  const std::uint32_t bound = static_cast<std::uint32_t>(kMaxPoses + 3) * stage;
  CalibrationPhase phase = calibrator.phase();
  std::uint32_t steps = 0;
  while (phase != CalibrationPhase::kDone && phase != CalibrationPhase::kFailed) {
    PSOCAL_FUZZ_CHECK(++steps <= bound, "the calibrator did not end within its step bound");
    phase = calibrator.step();
  }
  const CalibrationResult<double>& r = calibrator.result();
  // kDone may carry a warning status (a polish that used its budget); kFailed never ok.
  PSOCAL_FUZZ_CHECK(phase == CalibrationPhase::kDone || r.status != Status::kOk,
                    "failed, yet status ok");
  if (r.status == Status::kOk) {
    PSOCAL_FUZZ_CHECK(
        finite(r.inverse.K) && finite(r.inverse.f0) && finite(r.forward.Ka) && finite(r.forward.Da),
        "ok with non-finite parameters");
    PSOCAL_FUZZ_CHECK(std::isfinite(r.cost) && r.cost >= 0, "ok with a non-finite cost");
    PSOCAL_FUZZ_CHECK(r.inverse.K(0, 0) > 0 && r.inverse.K(1, 1) > 0 && r.inverse.K(2, 2) > 0,
                      "ok with a non-canonical diagonal");
  }
  return 0;
}
