// Host reference for the Cortex-M4F image: the same calibration in double.
//
// Checks first that the image's pose table (table2_poses.hpp) is the Table 2 sensor in the
// twelve schedule poses, N_j = Ka u_j + Da rounded to float, then runs Calibrator<double> on
// exactly those float counts (widened) with the image's seed and configuration, and prints
// the canonical Ka (upper triangle) and Da, `key value` per line, as the image does.
// Exit status 0, or 1 with a message on stderr.

#include "table2_poses.hpp"

#include "psocal/calibrator.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/table2.hpp"

#include <array>
#include <cmath>
#include <cstdio>

namespace {

using namespace psocal;
using Poses = std::array<Vec3<double>, mcu::kTable2PoseCount>;

// The image's pose table widened to double, after checking that it is the Table 2 sensor in
// the twelve schedule poses rounded to float; false, with a message, when it is not.
bool held_poses(Poses& poses) {
  const ForwardModel<double> truth = sim::table2_truth();
  const auto schedule = twelve_position_schedule<double>();
  for (std::size_t j = 0; j < mcu::kTable2PoseCount; ++j) {
    const Vec3<double> exact = truth.Ka * schedule[j] + truth.Da;
    for (int i = 0; i < 3; ++i) {
      const float held = mcu::kTable2Poses[j][i];
      if (held != static_cast<float>(exact(i))) {
        std::fprintf(stderr, "table2_poses.hpp: pose %zu axis %d is %.9g, expected %.9g\n", j, i,
                     static_cast<double>(held), static_cast<double>(static_cast<float>(exact(i))));
        return false;
      }
      poses[j](i) = static_cast<double>(held);
    }
  }
  return true;
}

void print_result(const CalibrationResult<double>& result) {
  std::printf("status ok\n");
  const char* const ka_keys[3][3] = {
      {"ka11", "ka12", "ka13"}, {nullptr, "ka22", "ka23"}, {nullptr, nullptr, "ka33"}};
  for (int i = 0; i < 3; ++i) {
    for (int k = i; k < 3; ++k) std::printf("%s %.17g\n", ka_keys[i][k], result.forward.Ka(i, k));
  }
  for (int i = 0; i < 3; ++i) std::printf("da%d %.17g\n", i + 1, result.forward.Da(i));
  std::printf("cost %.17g\n", result.cost);
  std::printf("swarm_iterations %u\n", result.swarm_iterations);
  std::printf("polish_iterations %u\n", result.polish_iterations);
  std::printf("evaluations %u\n", result.evaluations);
}

}  // namespace

int main() {
  Poses poses;
  if (!held_poses(poses)) return 1;
  CalibrationProblem<double> problem;
  NominalSensor<double> nominal;
  nominal.scale.setConstant(5.6e5);
  static Calibrator<double> calibrator;
  if (problem.set({poses.data(), poses.size()}, nominal) != Status::kOk ||
      calibrator.start(problem, CalibratorConfig<double>{}, mcu::kTable2Seed) != Status::kOk ||
      calibrator.run() != Status::kOk) {
    std::fprintf(stderr, "the double calibration failed\n");
    return 1;
  }
  print_result(calibrator.result());
  return 0;
}
