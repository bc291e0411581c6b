// Outcome of a HAL call that can fail.
#pragma once

#include <cstdint>

namespace psocal::hal {

enum class Result : std::uint8_t {
  kOk = 0,               ///< Done.
  kInvalidArgument = 1,  ///< The call's arguments are out of range (bad slot, input role, ...).
  kUnavailable = 2,      ///< The device or line is not there (not configured, unplugged).
  kIoError = 3,          ///< The device failed the operation.
  kBusy = 4,             ///< The operation is still running (or another one is): call again.
};

constexpr const char* to_string(Result r) {
  switch (r) {
    case Result::kOk: return "ok";
    case Result::kInvalidArgument: return "invalid_argument";
    case Result::kUnavailable: return "unavailable";
    case Result::kIoError: return "io_error";
    case Result::kBusy: return "busy";
  }
  return "unknown";
}

}  // namespace psocal::hal
