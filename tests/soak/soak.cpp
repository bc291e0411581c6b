// The soak: the firmware application through thousands of recalibrations in simulated time,
// with unauthorised commits, write failures and torn writes at commit, power cycles while
// collecting or solving, read failures at boot, reverts and factory resets, on the HAL test
// doubles. Every poll is checked by the application harness of the app fuzz target (counters
// only grow, nothing stored or applied changes without authorisation, one answer per
// command, nothing lost or rolled back across a power cycle); the soak also checks each
// scenario's outcome, that the heap in use does not grow, and prints its figures.
//
// usage: psocal-soak [--cycles N] [--seed S] [--no-read-glitches]
#include "app_harness.hpp"

#include <malloc.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>
#include <string>

namespace psocal::firmware::fuzz_app {
namespace {

constexpr std::uint8_t kNoInput[1] = {0};

std::size_t heap_in_use() { return mallinfo2().uordblks; }

struct Figures {
  std::uint64_t cycles = 0, calibrations = 0, commits = 0, refused_unauthorised = 0;
  std::uint64_t write_faults = 0, torn_writes = 0, read_glitches = 0, power_cycles = 0;
  std::uint64_t reverts = 0, resets = 0, aborts = 0;
};

class Soak {
 public:
  Soak(std::uint32_t seed, bool read_glitches)
      : rng_(seed), read_glitches_(read_glitches), harness_(empty_) {}

  void start() {
    harness_.boot();
    finish_calibration();  // the power-up self-calibration on blank storage
    expect(harness_.app().store().has_active(), "the self-calibration did not commit");
  }

  void cycle() {
    ++figures_.cycles;
    const std::uint32_t kind = static_cast<std::uint32_t>(rng_() % 10);
    if (kind == 9) return power_cycle_scenario();
    if (kind == 8) return revert_or_reset();
    harness_.command(Opcode::kStartCalibration);
    expect(harness_.last_ack() == AckCode::kOk, "start refused");
    if (kind == 7) {  // abort halfway
      poses(6);
      harness_.command(Opcode::kAbort);
      expect(harness_.last_ack() == AckCode::kOk, "abort refused");
      ++figures_.aborts;
      return;
    }
    finish_calibration();
    if (harness_.app().state() != UnitState::kAwaitingCommit) return;  // failed: fine, counted
    ++figures_.calibrations;
    if (kind == 1) {  // an unauthorised commit first
      harness_.io().interlock = false;
      harness_.command(Opcode::kCommit);
      expect(harness_.last_ack() == AckCode::kNotAuthorised,
             "an unauthorised commit was not refused");
      ++figures_.refused_unauthorised;
    }
    if (kind == 2 || kind == 3) {  // the commit's write fails or is torn: nothing lost
      if (kind == 2) {
        harness_.storage().fail_writes = true;
        ++figures_.write_faults;
      } else {
        harness_.storage().tear_at = static_cast<int>(rng_() % kRecordSize);
        ++figures_.torn_writes;
      }
      authorised_commit(AckCode::kStorageError);
      harness_.storage().fail_writes = false;
      harness_.storage().tear_at = -1;
      if (rng_() % 2 == 0) {
        ++figures_.power_cycles;
        harness_.boot();  // the harness checks the old record survived
        return;
      }
    }
    if (kind == 4 && read_glitches_) {  // a read glitch at the next boot, then one commit
      authorised_commit(AckCode::kOk);
      harness_.storage().fail_reads = true;
      ++figures_.read_glitches;
      ++figures_.power_cycles;
      harness_.boot();
      harness_.storage().fail_reads = false;
      // Nothing read: the unit self-calibrates (and commits), or is asked to recalibrate.
      if (harness_.app().state() == UnitState::kCollecting) finish_calibration();
      if (harness_.app().state() == UnitState::kIdle && !harness_.app().store().has_active()) {
        harness_.command(Opcode::kStartCalibration);
        finish_calibration();
        if (harness_.app().state() == UnitState::kAwaitingCommit) authorised_commit(std::nullopt);
      }
      ++figures_.power_cycles;
      harness_.boot();  // the last commit is active, nothing rolled back: checked by the harness
      return;
    }
    authorised_commit(AckCode::kOk);
  }

  void finish() { harness_.drain(); }
  const Figures& figures() const { return figures_; }
  double simulated_hours() { return static_cast<double>(harness_.clock().now) / 3.6e9; }

 private:
  static void expect(bool condition, const char* what) {
    if (condition) return;
    std::fprintf(stderr, "soak: %s\n", what);
    std::abort();
  }

  void poses(int count) {
    for (int k = 0; k < count; ++k) {
      for (int g = 0; g < 16; ++g) harness_.gate(static_cast<std::size_t>(k) % kSchedulePoses);
    }
  }
  // The twelve poses (and a move away from the last), then polls until the solve ends.
  void finish_calibration() {
    poses(12);
    for (int g = 0; g < 16; ++g) harness_.gate(0);
    for (int i = 0; i < 400 && (harness_.app().state() == UnitState::kSolving ||
                                harness_.app().state() == UnitState::kCollecting);
         ++i) {
      harness_.poll(10);
    }
  }

  void authorised_commit(std::optional<AckCode> want) {
    const bool interlock = rng_() % 2 == 0;
    if (interlock) {
      harness_.io().interlock = true;
    } else {
      harness_.authorise();
    }
    harness_.command(Opcode::kCommit);
    harness_.io().interlock = false;
    if (want)
      expect(harness_.last_ack() == *want, "an authorised commit did not answer as expected");
    if (harness_.last_ack() == AckCode::kOk) ++figures_.commits;
  }

  void power_cycle_scenario() {
    harness_.command(Opcode::kStartCalibration);
    poses(static_cast<int>(rng_() % 13));
    for (auto i = rng_() % 40; i > 0; --i) harness_.poll(10);  // maybe mid-solve
    ++figures_.power_cycles;
    harness_.boot();
    if (harness_.app().state() == UnitState::kCollecting) finish_calibration();
  }

  void revert_or_reset() {
    const bool reset = rng_() % 4 == 0;
    harness_.io().interlock = true;
    harness_.command(reset ? Opcode::kFactoryReset : Opcode::kRevert);
    harness_.io().interlock = false;
    if (harness_.last_ack() != AckCode::kOk) return;
    if (reset) {
      ++figures_.resets;
      ++figures_.power_cycles;
      harness_.boot();  // blank storage: the self-calibration runs and commits
      finish_calibration();
      // A self-calibration may fail (its solve not converging); the operator starts another.
      for (int retry = 0; retry < 3 && !harness_.app().store().has_active(); ++retry) {
        harness_.command(Opcode::kStartCalibration, protocol::kStartAutoCommit);
        finish_calibration();
        if (harness_.app().state() == UnitState::kAwaitingCommit) authorised_commit(std::nullopt);
      }
      expect(harness_.app().store().has_active(), "no calibration stored after a reset");
    } else {
      ++figures_.reverts;
    }
  }

  std::mt19937 rng_;
  bool read_glitches_;
  fuzz::ByteReader empty_{kNoInput, 0};
  Harness harness_;
  Figures figures_;
};

}  // namespace
}  // namespace psocal::firmware::fuzz_app

int main(int argc, char** argv) {
  std::uint64_t cycles = 1000;
  std::uint32_t seed = 1;
  bool read_glitches = true;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--cycles" && i + 1 < argc) {
      cycles = std::strtoull(argv[++i], nullptr, 10);
    } else if (arg == "--seed" && i + 1 < argc) {
      seed = static_cast<std::uint32_t>(std::strtoul(argv[++i], nullptr, 10));
    } else if (arg == "--no-read-glitches") {
      read_glitches = false;
    } else {
      std::fprintf(stderr, "usage: psocal-soak [--cycles N] [--seed S] [--no-read-glitches]\n");
      return 2;
    }
  }
  using psocal::firmware::fuzz_app::Soak;
  auto soak = std::make_unique<Soak>(seed, read_glitches);
  soak->start();
  soak->cycle();
  const std::size_t heap_start = psocal::firmware::fuzz_app::heap_in_use();
  for (std::uint64_t c = 1; c < cycles; ++c) soak->cycle();
  soak->finish();
  const std::size_t heap_end = psocal::firmware::fuzz_app::heap_in_use();
  const auto& f = soak->figures();
  std::printf(
      "soak: %llu cycles, %.2f h simulated: %llu calibrations, %llu commits, %llu "
      "unauthorised commits refused, %llu write failures and %llu torn writes at "
      "commit, %llu read glitches at boot, %llu power cycles, %llu reverts, %llu "
      "factory resets, %llu aborts; heap in use %zu -> %zu bytes; every invariant held\n",
      static_cast<unsigned long long>(f.cycles), soak->simulated_hours(),
      static_cast<unsigned long long>(f.calibrations), static_cast<unsigned long long>(f.commits),
      static_cast<unsigned long long>(f.refused_unauthorised),
      static_cast<unsigned long long>(f.write_faults),
      static_cast<unsigned long long>(f.torn_writes),
      static_cast<unsigned long long>(f.read_glitches),
      static_cast<unsigned long long>(f.power_cycles), static_cast<unsigned long long>(f.reverts),
      static_cast<unsigned long long>(f.resets), static_cast<unsigned long long>(f.aborts),
      heap_start, heap_end);
  // The deque of expected answers and the link's queues are the only containers; a growing
  // heap would mean something kept history.
  if (heap_end > heap_start + 4096) {
    std::fprintf(stderr, "soak: the heap in use grew\n");
    return 1;
  }
  return 0;
}
