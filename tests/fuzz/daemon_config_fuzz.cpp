// psocald's configuration parser: any file. It never throws; what it accepts names a node
// 0..15 and a positive gate, and the application starts with it (what psocald would do next).
#include "fuzz_support.hpp"

#include "daemon_config.hpp"
#include "psocal/hal/doubles/can_link_spy.hpp"
#include "psocal/hal/doubles/clock_stub.hpp"
#include "psocal/hal/doubles/digital_io_stub.hpp"
#include "psocal/hal/doubles/storage_fake.hpp"

#include <unistd.h>
#include <fstream>
#include <string>

namespace {

// The parser reads a file, so each input is written to one first: in memory (/dev/shm) where
// the machine has it, since a disk-backed file's writes were a third of an input's time.
const std::string& scratch_path() {
  static const std::string path = std::string(access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp") +
                                  "/psocal-fuzz-config-" +
                                  std::to_string(static_cast<long>(getpid())) + ".json";
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace psocal;
  {
    std::ofstream out(scratch_path(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  linux_board::DaemonConfig config;
  std::string error;
  bool ok = false;
  try {
    ok = linux_board::load_daemon_config(scratch_path(), config, error);
  } catch (...) {
    PSOCAL_FUZZ_CHECK(false, "load_daemon_config threw instead of naming the error");
  }
  if (!ok) {
    PSOCAL_FUZZ_CHECK(!error.empty(), "a refused configuration without a message");
    return 0;
  }
  PSOCAL_FUZZ_CHECK(config.app.node_id <= 15, "accepted a node id above 15");
  PSOCAL_FUZZ_CHECK(config.app.can_gate_us > 0, "accepted a zero gate");
  if (config.app.pulse_input == firmware::PulseInput::kCanFrames) {
    hal::ClockStub clock;
    hal::CanLinkSpy can;
    hal::DigitalIoStub io;
    hal::StorageFake storage;
    firmware::Application<double> app(
        firmware::Platform{clock, can, io, storage, nullptr, nullptr});
    PSOCAL_FUZZ_CHECK(app.start(config.app) == Status::kOk,
                      "the application refuses a configuration the parser accepted");
  }
  return 0;
}
