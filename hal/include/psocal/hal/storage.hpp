// Non-volatile storage of calibration records in two independent slots.
//
// The two-slot discipline is the firmware's: it writes the slot that does not hold the
// newest good record, so that a write torn at any byte leaves the other slot intact. A
// backend only promises that a write to one slot never disturbs the other.
#pragma once

#include "psocal/hal/interface.hpp"
#include "psocal/hal/result.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal::hal {

constexpr std::size_t kStorageSlots = 2;

class Storage : public Interface {
 public:
  /// Bytes one slot holds.
  virtual std::size_t slot_size() const = 0;
  /// Reads `length` bytes from the start of slot `slot`. kInvalidArgument for a bad slot or
  /// length; kIoError when the medium fails. An erased slot reads as 0xFF bytes.
  virtual Result read(std::size_t slot, std::uint8_t* data, std::size_t length) = 0;
  /// Replaces the start of slot `slot` with `length` bytes. Same errors as read().
  virtual Result write(std::size_t slot, const std::uint8_t* data, std::size_t length) = 0;

 protected:
  ~Storage() = default;
};

}  // namespace psocal::hal
