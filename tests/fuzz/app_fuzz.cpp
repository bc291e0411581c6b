// The whole firmware application through its CAN input: any sequence of frames (pulse frames
// of a simulated sensor at the schedule poses, commands, raw frames of any identifier), clock
// steps, interlock changes, authorisations, storage faults and power cycles, on the HAL test
// doubles. A small configuration (short windows and dwell, a short swarm) lets one input
// reach a finished calibration. After every poll:
// - the counters never decrease, and no poll exceeds its work bound (frames read, frames
//   sent, consecutive solving polls);
// - what is stored and what is applied change only by an authorised commit, revert or
//   factory reset (the unit is configured for interlock-only authorisation, so: interlock
//   asserted), or by the power-up self-calibration's own commit; no ack says ok to an
//   unauthorised change;
// - every command gets exactly one answer, in order, with its opcode and tag;
// - after a power cycle the unit loads the last record it reported stored (nothing lost or
//   rolled back), and what it applies is finite and within the nominal sensor's bounds.
#include "app_harness.hpp"

// The firmware under test allocates nothing (tests/alloc counts it); only the harness's
// containers use the heap. ASan's large quarantine and its fill of every allocation then
// cost page faults and memset per input and check nothing of the firmware's.
extern "C" const char* __asan_default_options() {
  return "quarantine_size_mb=16:max_malloc_fill_size=0";
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  psocal::fuzz::ByteReader in(data, size);
  psocal::firmware::fuzz_app::Harness harness(in);
  harness.fill_slots();
  harness.boot();
  harness.run();
  return 0;
}
