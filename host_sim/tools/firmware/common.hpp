// What the parts of psocal-sim firmware share: the includes, the demo key, the poll step.
#pragma once

#include "../commands.hpp"
#include "../json_models.hpp"

#include "psocal/firmware/application.hpp"
#include "psocal/gauge.hpp"
#include "psocal/hal/doubles/entropy_stub.hpp"
#include "psocal/hal/mbedtls/hmac_authenticator.hpp"
#include "psocal/host/host_client.hpp"
#include "psocal/protocol/any_frame.hpp"
#include "psocal/protocol/hal_frames.hpp"
#include "psocal/schedule.hpp"
#include "psocal/sim/backends/candump.hpp"
#include "psocal/sim/backends/front_end.hpp"
#include "psocal/sim/backends/pose_fixture.hpp"
#include "psocal/sim/backends/sim_can_bus.hpp"
#include "psocal/sim/backends/sim_clock.hpp"
#include "psocal/sim/backends/sim_digital_io.hpp"
#include "psocal/sim/backends/sim_storage.hpp"
#include "psocal/sim/backends/sim_temperature.hpp"
#include "psocal/sim/table2.hpp"
#include "psocal/sim/thermal.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace psocal::sim::tool::firmware_run {

using host::HostClient;
using host::ResultSet;
using protocol::AckCode;
using protocol::Opcode;
using protocol::UnitState;

// The simulated unit's device key. A DEMO KEY: it is public in this source, so it protects
// nothing. A real unit's key is provisioned per device and never leaves it; the service tool
// that answers challenges holds its own copy.
constexpr char kDemoDeviceKey[] = "psocal-sim demo key, not secret";

constexpr std::uint64_t kStepUs = 1000;  // the unit polls at 1 kHz

inline std::string text(const char* pattern, double value) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, pattern, value);
  return buffer;
}

}  // namespace psocal::sim::tool::firmware_run
