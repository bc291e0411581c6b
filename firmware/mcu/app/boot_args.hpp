// The image's boot arguments (QEMU: -semihosting-config ...,arg=WORD,...), `key=value` words:
//   flash=PATH      the NOR flash image file (created erased when missing); default
//                   psocal-flash.bin
//   key=PATH        the device key, hex text as psocald's key file; none: challenge-response
//                   off
//   temperature=PATH the chip temperature, a host file of millidegrees C (hal/mps2
//                   HostTemperature, re-read at each reading); none: the unit has no sensor
//   node=N          CAN node id, 0..15 (default 3)
//   strap=0|1       calibrate strap at boot;  interlock=0|1  service interlock (stand-ins)
//   gate=US         the front-end's pulse gate, microseconds (default 10000); window=N the
//                   static detector's window, samples (default the detector's): a longer gate
//                   with a shorter window needs fewer pulse frames per pose (the slow rig line)
//   powerloss=N     power lost after the N-th flash operation (erase part or program unit)
//   flashfail=1     every erase fails (a worn-out flash)
// The parsing is the composition root's: firmware logic never sees it.
#pragma once

#include <cstddef>
#include <cstdint>

namespace psocal::mcu {

struct BootArgs {
  char flash[128] = "psocal-flash.bin";
  char key[128] = "";
  char temperature[128] = "";
  std::uint32_t node = 3;
  bool strap = false;
  bool interlock = false;
  std::uint32_t gate_us = 10000;
  std::uint32_t window = 0;  ///< 0: the detector's default.
  std::uint32_t power_loss_after = 0;
  bool flash_fails = false;
  std::uint32_t unknown = 0;  ///< Words not understood (reported, ignored).
};

/// Parses a space-separated command line (its first word, the program name, is skipped).
BootArgs parse_boot_args(const char* line);

/// Decodes hex text (whitespace ignored) into `key`; the length, 0 when not 1..capacity
/// bytes of hex pairs.
std::size_t decode_hex_key(const char* text, std::size_t text_length, std::uint8_t* key,
                           std::size_t capacity);

}  // namespace psocal::mcu
