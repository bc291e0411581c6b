// Footprint probe: the smallest firmware image that calibrates an accelerometer with the core.
//
// It holds the mean counts of the twelve schedule poses in flash (the Table 2 sensor, noise
// free), runs Calibrator<float> with its default configuration and stores the calibration in
// a volatile sink so that nothing can be optimised away. Linked with --gc-sections and
// newlib-nano, its text/data/bss minus that of the baseline image (the same program without
// the calibration, PSOCAL_SIZE_PROBE_BASELINE) is what a float calibration really costs.
// The image must not contain malloc, free or operator new; cmake/size.cmake checks that.

#ifndef PSOCAL_SIZE_PROBE_BASELINE
#include "psocal/calibrator.hpp"
#endif

#include <array>
#include <cstddef>

namespace {

// Mean counts (pulses per second) of the twelve poses of twelve_position_schedule(), in its
// order, for the Table 2 sensor: N_j = Ka u_j + Da.
constexpr std::size_t kPoseCount = 12;
constexpr float kPoseCounts[kPoseCount][3] = {
    {-3776.05f, 11455.28f, 573805.5f},  {560836.8f, 11434.05f, 6438.08f},
    {-2390.35f, 11990.72f, -561774.5f}, {-2847.45f, -555257.0f, 6463.32f},
    {-567003.2f, 12011.95f, 5592.92f},  {-3318.95f, 578703.0f, 5567.68f},
    {395501.8f, 412434.1f, 5997.653f},  {-402001.6f, 412842.7f, 5400.034f},
    {395178.5f, 11329.37f, 407802.5f},  {-402324.8f, 11738.01f, 407204.9f},
    {-3739.819f, 412449.1f, 407187.0f}, {-3406.419f, -389381.7f, 407820.3f},
};

// Where the calibration goes: K row-major, then f0. Volatile so the compiler must produce it.
volatile float g_calibration[12];

#ifndef PSOCAL_SIZE_PROBE_BASELINE
// Static, as firmware would hold them: their size shows in .bss rather than on the stack.
psocal::CalibrationProblem<float> g_problem;
psocal::Calibrator<float> g_calibrator;

int calibrate() {
  std::array<psocal::Vec3<float>, kPoseCount> poses;
  for (std::size_t j = 0; j < kPoseCount; ++j) {
    poses[j] = psocal::Vec3<float>(kPoseCounts[j][0], kPoseCounts[j][1], kPoseCounts[j][2]);
  }
  psocal::NominalSensor<float> nominal;
  nominal.scale.setConstant(5.6e5f);
  if (g_problem.set({poses.data(), poses.size()}, nominal) != psocal::Status::kOk) return 1;
  if (g_calibrator.start(g_problem, psocal::CalibratorConfig<float>{}, 1u) != psocal::Status::kOk) {
    return 2;
  }
  if (g_calibrator.run() != psocal::Status::kOk) return 3;
  const psocal::InverseModel<float>& m = g_calibrator.result().inverse;
  for (int i = 0; i < 9; ++i) g_calibration[i] = m.K(i / 3, i % 3);
  for (int i = 0; i < 3; ++i) g_calibration[9 + i] = m.f0(i);
  return 0;
}
#else
// The same program without the calibration: startup code, the pose table and the sink.
int calibrate() {
  for (std::size_t j = 0; j < kPoseCount; ++j) g_calibration[j] = kPoseCounts[j][0];
  return 0;
}
#endif

}  // namespace

// Firmware supplies its own assertion handler; newlib's prints through stdio, which would
// drag in malloc. Only reachable in builds without NDEBUG.
extern "C" [[noreturn]] void __assert_func(const char*, int, const char*, const char*) {
  for (;;) {
  }
}

// Firmware never returns from main, so it never runs exit handlers; newlib-nano's atexit,
// which crt0 calls, would allocate their table on the heap.
extern "C" int atexit(void (*)(void)) { return 0; }

int main() { return calibrate(); }
