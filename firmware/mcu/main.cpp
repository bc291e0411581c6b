// The Cortex-M4F image: one complete Calibrator<float> calibration of the seed paper's
// Table 2 scenario (twelve noise-free poses held in flash), then the robust fit of the same
// poses with one corrupted, the canonical result of the first printed over
// semihosting, and QEMU's exit status saying whether it succeeded.
//
// Output, one `key value` pair per line, read by check_table2.py and footprint.py:
//   status ok|<status number>
//   ka11 .. ka33, da1 .. da3   canonical Ka (upper triangle) and Da: the float's bits in hex,
//                              then a decimal rendering (for people; the bits are exact)
//   cost, swarm_iterations, polish_iterations, evaluations
//   ticks_spin <ticks of 2 * spin_iterations instructions>, spin_iterations
//   ticks_setup, ticks_swarm, ticks_polish   SysTick ticks of each phase of the default
//                              (guided) pipeline; ticks_polish is all local work: the closed
//                              form, polish and certificate (also printed apart:
//                              ticks_closed_form, ticks_polish_only, ticks_certify)
//   ticks_step_max, step_max_phase   the longest single Calibrator::step() (one poll's work)
//                              and the CalibrationPhase it started in
//   certified, region_sigma    the guided result's certificate
//   robust_*, ticks_robust, ticks_robust_step_max, robust_step_max_phase
//                              the robust fit of the same poses with pose 3 given a 10 mg
//                              norm error: status, rejected-pose mask
//   stack_used, stack_size     bytes
// Under QEMU's -icount shift=0 every instruction advances virtual time by the same amount, so
// ticks_spin turns ticks into instructions. Exit status: 0 for a calibration with status kOk,
// 1 otherwise (3 for a fault).

#include "board.h"
#include "table2_poses.hpp"
#include "text_line.hpp"

#ifndef PSOCAL_MCU_BASELINE
#include "psocal/calibrator.hpp"
#ifdef PSOCAL_MCU_THERMAL_REFIT
#include "psocal/firmware/thermal_record.hpp"
#include "psocal/firmware/thermal_store.hpp"
#endif
#endif

#include <array>
#include <cstdint>
#include <cstring>

namespace {

using psocal::mcu::kTable2PoseCount;
using psocal::mcu::kTable2Poses;

constexpr std::uint32_t kSpinIterations = 1000000u;

// ---- Output without stdio (newlib's printf would bring in the heap). ----

class Line : public psocal::mcu::TextLine<Line, 96> {
 public:
  Line& hex32(std::uint32_t value) {
    char out[11] = "0x";
    for (int i = 0; i < 8; ++i) {
      const unsigned nibble = (value >> (28 - 4 * i)) & 0xFu;
      out[2 + i] = static_cast<char>(nibble < 10u ? '0' + nibble : 'a' + nibble - 10u);
    }
    out[10] = '\0';
    return text(out);
  }
  // Decimal with eight significant digits, computed in float: for reading, not for parsing.
  Line& approximate(float value) {
    if (value != value) return text("nan");
    if (value < 0.0f) {
      text("-");
      value = -value;
    }
    int exponent = 0;
    if (value != 0.0f) {
      while (value >= 10.0f) {
        value /= 10.0f;
        ++exponent;
      }
      while (value < 1.0f) {
        value *= 10.0f;
        --exponent;
      }
    }
    char out[16];
    int n = 0;
    for (int digit = 0; digit < 8; ++digit) {
      int d = static_cast<int>(value);
      if (d > 9) d = 9;
      out[n++] = static_cast<char>('0' + d);
      if (digit == 0) out[n++] = '.';
      value = (value - static_cast<float>(d)) * 10.0f;
    }
    out[n] = '\0';
    text(out).text("e");
    if (exponent < 0) {
      text("-");
      exponent = -exponent;
    } else {
      text("+");
    }
    return unsigned_decimal(static_cast<std::uint64_t>(exponent));
  }
  Line& real(float value) {
    std::uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    return hex32(bits).text(" ").approximate(value);
  }
  void emit() {
    text("\n");
    board_write(c_str());
    clear();
  }
};

void print_count(const char* key, std::uint64_t value) {
  Line line;
  line.text(key).text(" ").unsigned_decimal(value).emit();
}

void print_real(const char* key, float value) {
  Line line;
  line.text(key).text(" ").real(value).emit();
}

#if defined(PSOCAL_MCU_THERMAL_REFIT)
// The thermal model's refit of a commit (firmware::extend: a calibration added to a stored
// model of seven, the model fitted again to the eight, in double), timed on its own: once
// in one call (extend()), then as the unit runs it, stepped by ThermalStore::step_refit()
// (a step a poll), with its longest step and its total; the two models compared bit for bit.
psocal::firmware::ThermalRecord g_record;

// A model area in RAM: the store's medium, writes done at once (the fit writes nothing).
class RamStorage final : public psocal::hal::ImmediateStorage {
 public:
  RamStorage() { std::memset(slots_, 0xFF, sizeof slots_); }  // erased, as a medium starts
  std::size_t slot_size() const override { return sizeof slots_[0]; }
  psocal::hal::Result read(std::size_t slot, std::uint8_t* data, std::size_t length) override {
    if (slot >= psocal::hal::kStorageSlots || length > slot_size()) {
      return psocal::hal::Result::kInvalidArgument;
    }
    std::memcpy(data, slots_[slot], length);
    return psocal::hal::Result::kOk;
  }

 private:
  psocal::hal::Result write_now(std::size_t slot, const std::uint8_t* data,
                                std::size_t length) override {
    if (slot >= psocal::hal::kStorageSlots || length > slot_size()) {
      return psocal::hal::Result::kInvalidArgument;
    }
    std::memset(slots_[slot], 0xFF, sizeof slots_[slot]);
    std::memcpy(slots_[slot], data, length);
    return psocal::hal::Result::kOk;
  }
  std::uint8_t slots_[psocal::hal::kStorageSlots][psocal::firmware::kThermalRecordSize];
};

RamStorage g_storage;
psocal::firmware::ThermalStore g_store(&g_storage);

psocal::firmware::ThermalRecordPoint point_at(float t_c) {
  // A unit whose scales drift by -120 ppm/K and 0.05 ppm/K^2, biases by 2 counts/K.
  psocal::firmware::ThermalRecordPoint p;
  const double dt = static_cast<double>(t_c) - 25.0;
  const double scale = 5.6e5 * (1.0 - 1.2e-4 * dt + 5e-8 * dt * dt);
  const double v[psocal::kThermalParameters] = {scale,
                                                -500.0,
                                                -270.0,
                                                scale * 1.001,
                                                -700.0,
                                                scale * 1.002,
                                                -3000.0 + 2.0 * dt,
                                                11700.0 - 1.5 * dt,
                                                6000.0 + 0.5 * dt};
  p.temperature_c = t_c;
  for (int k = 0; k < psocal::kThermalParameters; ++k) {
    p.value[k] = v[k];
    p.sigma[k] = k < 6 ? 5.0f : 2.0f;
  }
  return p;
}

// The two models' bits agree (order, range and every coefficient).
bool identical(const psocal::ThermalModel<double>& a, const psocal::ThermalModel<double>& b) {
  return std::memcmp(&a.reference_c, &b.reference_c, sizeof a.reference_c) == 0 &&
         std::memcmp(&a.min_c, &b.min_c, sizeof a.min_c) == 0 &&
         std::memcmp(&a.max_c, &b.max_c, sizeof a.max_c) == 0 &&
         std::memcmp(a.order, b.order, sizeof a.order) == 0 &&
         std::memcmp(a.coefficient, b.coefficient, sizeof a.coefficient) == 0 &&
         a.points == b.points;
}

// The stepped refit's timing: the worst step (and which it was), the total and the count.
struct SteppedRefit {
  psocal::Status status = psocal::Status::kBadState;
  bool same = false;  // the stored model bit for bit the one-shot extend()'s
  std::uint64_t step_max = 0, steps_total = 0, steps = 0, step_max_at = 0;
  void note(std::uint64_t spent, std::uint64_t at) {
    steps_total += spent;
    if (spent > step_max) {
      step_max = spent;
      step_max_at = at;
    }
  }
};

// The unit's way: the point placed in the store's copy of the stored record (in the
// commit's poll: counted as a step), the fit a step a poll, then the model written.
SteppedRefit run_stepped_refit() {
  SteppedRefit r;
  std::uint64_t before = board_ticks();
  r.status = g_store.begin_refit(psocal::firmware::ThermalStore::Edit::kPlace, point_at(85.0f));
  r.note(board_ticks() - before, 0);
  while (r.status == psocal::Status::kOk || r.status == psocal::Status::kBusy) {
    before = board_ticks();
    r.status = g_store.step_refit();
    ++r.steps;
    r.note(board_ticks() - before, r.steps);
    if (r.status == psocal::Status::kOk) break;
  }
  if (r.status != psocal::Status::kOk) return r;
  before = board_ticks();
  r.status = g_store.store_fitted();
  const std::uint64_t spent = board_ticks() - before;
  if (spent > r.step_max) {  // the write's start: a step, not added to the fit's total
    r.step_max = spent;
    r.step_max_at = r.steps + 1;
  }
  // RAM: each write is done at once (a slot left corrupt would be erased first: two steps).
  if (r.status == psocal::Status::kOk) r.status = g_store.step();
  while (r.status == psocal::Status::kBusy) r.status = g_store.step();
  r.same = r.status == psocal::Status::kOk && identical(g_store.active().model, g_record.model);
  return r;
}

int calibrate() {
  board_write("psocal mcu: thermal model refit (firmware::extend), double on FPv4-SP\n");
  board_timer_start();
  const std::uint64_t ticks_spin = board_ticks_of_spin(kSpinIterations);
  constexpr float kStored[] = {-20.0f, -5.0f, 10.0f, 25.0f, 40.0f, 55.0f, 70.0f};
  constexpr std::size_t kCount = sizeof kStored / sizeof kStored[0];
  for (std::size_t i = 0; i < kCount; ++i) g_record.points[i] = point_at(kStored[i]);
  g_record.count = static_cast<std::uint8_t>(kCount);
  psocal::Status status = psocal::firmware::refit(g_record, 25.0, psocal::OrderCriterion::kHeldOut);
  if (status == psocal::Status::kOk && g_store.load() == psocal::Status::kOk) {
    status = g_store.store(g_record);
  }
  const std::uint64_t t0 = board_ticks();
  if (status == psocal::Status::kOk) status = psocal::firmware::extend(g_record, point_at(85.0f));
  const std::uint64_t t1 = board_ticks();
  SteppedRefit stepped;
  if (status == psocal::Status::kOk) stepped = run_stepped_refit();
  print_count("status_code", static_cast<std::uint64_t>(status));
  print_count("points", g_record.count);
  print_count("order_ka11", g_record.model.order[0]);
  print_real("ka11_slope", static_cast<float>(g_record.model.coefficient[0][1]));
  print_count("spin_iterations", kSpinIterations);
  print_count("ticks_spin", ticks_spin);
  print_count("ticks_extend", t1 - t0);
  print_count("stepped_status_code", static_cast<std::uint64_t>(stepped.status));
  print_count("stepped_identical", stepped.same ? 1u : 0u);
  print_count("steps", stepped.steps);
  print_count("ticks_step_max", stepped.step_max);
  print_count("step_max_at", stepped.step_max_at);
  print_count("ticks_steps_total", stepped.steps_total);
  print_count("stack_used", board_stack_used());
  return status == psocal::Status::kOk && stepped.status == psocal::Status::kOk && stepped.same ? 0
                                                                                                : 1;
}
#elif defined(PSOCAL_MCU_BASELINE)
// The same program without the calibration (its footprint baseline): startup, semihosting
// output, the time base, the pose table and the stack measurement.
volatile float g_sink[3];

int calibrate() {
  board_write("psocal mcu: baseline image, no calibration\n");
  board_timer_start();
  print_count("ticks_spin", board_ticks_of_spin(kSpinIterations));
  for (std::size_t j = 0; j < kTable2PoseCount; ++j) {
    for (int i = 0; i < 3; ++i) g_sink[i] = kTable2Poses[j][i];
  }
  print_real("da1", g_sink[0]);
  print_count("stack_used", board_stack_used());
  return 0;
}
#else
// Static, as firmware holds them: their size shows in .bss rather than on the stack.
psocal::CalibrationProblem<float> g_problem;
psocal::Calibrator<float> g_calibrator;
psocal::CalibrationProblem<float> g_robust_problem;

// SysTick ticks of one calibration run step by step, by phase, and the longest step.
struct StepTicks {
  std::uint64_t by_phase[8] = {};
  std::uint64_t longest = 0;
  std::size_t longest_phase = 0;  // the CalibrationPhase the longest step started in
};

StepTicks run_steps() {
  StepTicks t;
  while (g_calibrator.running()) {
    const auto phase = static_cast<std::size_t>(g_calibrator.phase());
    const std::uint64_t before = board_ticks();
    g_calibrator.step();
    const std::uint64_t spent = board_ticks() - before;
    t.by_phase[phase] += spent;
    if (spent > t.longest) {
      t.longest = spent;
      t.longest_phase = phase;
    }
  }
  return t;
}

std::uint64_t ticks_of(const StepTicks& t, psocal::CalibrationPhase phase) {
  return t.by_phase[static_cast<std::size_t>(phase)];
}

using Poses = std::array<psocal::Vec3<float>, kTable2PoseCount>;

// The Table 2 poses as the calibrator takes them.
Poses table2_poses() {
  Poses poses;
  for (std::size_t j = 0; j < kTable2PoseCount; ++j) {
    poses[j] = psocal::Vec3<float>(kTable2Poses[j][0], kTable2Poses[j][1], kTable2Poses[j][2]);
  }
  return poses;
}

psocal::NominalSensor<float> table2_nominal() {
  psocal::NominalSensor<float> nominal;  // the Table 2 data sheet: 5.6e5 pulses/s per g
  nominal.scale.setConstant(5.6e5f);
  return nominal;
}

// The default (guided) calibration: its status, result and the ticks of its phases.
struct GuidedRun {
  psocal::Status status = psocal::Status::kOk;
  std::uint64_t ticks_setup = 0;  // the poses made and set, the calibrator started
  StepTicks steps;
  psocal::CalibrationResult<float> result;
};

// `setup_began`: the ticks before the poses were made, where the setup's time starts.
GuidedRun run_guided(const Poses& poses, const psocal::NominalSensor<float>& nominal,
                     std::uint64_t setup_began) {
  GuidedRun run;
  run.status = g_problem.set({poses.data(), poses.size()}, nominal);
  if (run.status == psocal::Status::kOk) {
    run.status =
        g_calibrator.start(g_problem, psocal::CalibratorConfig<float>{}, psocal::mcu::kTable2Seed);
  }
  run.ticks_setup = board_ticks() - setup_began;
  if (run.status == psocal::Status::kOk) run.steps = run_steps();
  if (run.status == psocal::Status::kOk) run.status = g_calibrator.result().status;
  run.result = g_calibrator.result();
  return run;
}

// The robust fit: its status, its ticks in all and its longest step. Its result stays in
// g_calibrator.
struct RobustRun {
  psocal::Status status = psocal::Status::kOk;
  std::uint64_t ticks = 0;
  StepTicks steps;
};

RobustRun run_robust(const Poses& poses, const psocal::NominalSensor<float>& nominal) {
  psocal::CalibratorConfig<float> robust_config;
  robust_config.robust = true;
  RobustRun run;
  run.status = g_robust_problem.set({poses.data(), poses.size()}, nominal);
  if (run.status == psocal::Status::kOk) {
    run.status = g_calibrator.start(g_robust_problem, robust_config, psocal::mcu::kTable2Seed);
  }
  if (run.status == psocal::Status::kOk) {
    const std::uint64_t r0 = board_ticks();
    run.steps = run_steps();
    run.ticks = board_ticks() - r0;
    run.status = g_calibrator.result().status;
  }
  return run;
}

void print_parameters(const GuidedRun& guided) {
  Line line;
  if (guided.status == psocal::Status::kOk) {
    line.text("status ok").emit();
  } else {
    line.text("status ").unsigned_decimal(static_cast<std::uint64_t>(guided.status)).emit();
  }
  const psocal::CalibrationResult<float>& result = guided.result;
  const char* const ka_keys[3][3] = {
      {"ka11", "ka12", "ka13"}, {nullptr, "ka22", "ka23"}, {nullptr, nullptr, "ka33"}};
  for (int i = 0; i < 3; ++i) {
    for (int k = i; k < 3; ++k) print_real(ka_keys[i][k], result.forward.Ka(i, k));
  }
  print_real("da1", result.forward.Da(0));
  print_real("da2", result.forward.Da(1));
  print_real("da3", result.forward.Da(2));
  print_real("cost", result.cost);
  print_count("swarm_iterations", result.swarm_iterations);
  print_count("polish_iterations", result.polish_iterations);
  print_count("evaluations", result.evaluations);
}

void print_guided_ticks(const GuidedRun& guided, std::uint64_t ticks_spin) {
  // Swarm phase, and the local work (closed form, polish, certificate) of the guided pipeline.
  const std::uint64_t ticks_swarm = ticks_of(guided.steps, psocal::CalibrationPhase::kSwarm);
  const std::uint64_t ticks_closed_form =
      ticks_of(guided.steps, psocal::CalibrationPhase::kClosedForm);
  const std::uint64_t ticks_polish_only = ticks_of(guided.steps, psocal::CalibrationPhase::kPolish);
  const std::uint64_t ticks_certify = ticks_of(guided.steps, psocal::CalibrationPhase::kCertify);
  print_count("spin_iterations", kSpinIterations);
  print_count("ticks_spin", ticks_spin);
  print_count("ticks_setup", guided.ticks_setup);
  print_count("ticks_swarm", ticks_swarm);
  print_count("ticks_polish", ticks_closed_form + ticks_polish_only + ticks_certify);
  print_count("ticks_closed_form", ticks_closed_form);
  print_count("ticks_polish_only", ticks_polish_only);
  print_count("ticks_certify", ticks_certify);
  print_count("ticks_step_max", guided.steps.longest);
  print_count("step_max_phase", guided.steps.longest_phase);
  print_count("certified", guided.result.certificate.certified ? 1u : 0u);
  print_real("region_sigma", guided.result.certificate.region_sigma);
}

void print_robust(const RobustRun& robust) {
  print_count("robust_status", static_cast<std::uint64_t>(robust.status));
  print_count("robust_rejected", g_calibrator.result().rejected_poses);
  print_count("robust_certified", g_calibrator.result().certificate.certified ? 1u : 0u);
  print_count("ticks_robust", robust.ticks);
  print_count("ticks_robust_step_max", robust.steps.longest);
  print_count("robust_step_max_phase", robust.steps.longest_phase);
}

int calibrate() {
  board_write("psocal mcu: Table 2 calibration, Calibrator<float>, Cortex-M4F\n");
  board_timer_start();
  const std::uint64_t ticks_spin = board_ticks_of_spin(kSpinIterations);
  const std::uint64_t setup_began = board_ticks();
  Poses poses = table2_poses();
  const psocal::NominalSensor<float> nominal = table2_nominal();
  const GuidedRun guided = run_guided(poses, nominal, setup_began);
  // The robust fit on the same poses with pose 3 corrupted by a 10 mg norm error.
  poses[3] *= 1.01f;
  const RobustRun robust = run_robust(poses, nominal);
  print_parameters(guided);
  print_guided_ticks(guided, ticks_spin);
  print_robust(robust);
  print_count("stack_used", board_stack_used());
  print_count("stack_size", board_stack_size());
  return guided.status == psocal::Status::kOk ? 0 : 1;
}
#endif

}  // namespace

int main() { return calibrate(); }
