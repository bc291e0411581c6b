// Non-volatile storage of calibration records in two independent slots.
//
// The two-slot discipline is the firmware's: it writes the slot that does not hold the
// newest good record, so that a write torn at any byte leaves the other slot intact. A
// backend only promises that a write to one slot never disturbs the other.
//
// A write is incremental, so that a poll loop never waits for a flash erase: begin_write()
// starts it, step_write() advances it with bounded work until it reports the outcome. A
// backend whose writes are quick (a file, memory) derives from ImmediateStorage and does the
// whole write in begin_write().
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
  /// length; kIoError when the medium fails; kBusy while a write is running. An erased slot
  /// reads as 0xFF bytes.
  virtual Result read(std::size_t slot, std::uint8_t* data, std::size_t length) = 0;
  /// Starts replacing the start of slot `slot` with `length` bytes, with bounded work.
  /// `data` must stay valid and unchanged until step_write() reports the outcome. kOk:
  /// started; kBusy: a write is running already; kInvalidArgument as read(); kIoError: the
  /// medium failed at once (the slot's content is unknown).
  virtual Result begin_write(std::size_t slot, const std::uint8_t* data, std::size_t length) = 0;
  /// Advances the running write with bounded work; it never waits for the medium. kBusy while
  /// the write runs, then its outcome once: kOk, or kIoError (the slot's content is unknown).
  /// kInvalidArgument when no write is running.
  virtual Result step_write() = 0;

  /// A whole write, stepped to its end. It blocks for as long as the medium takes: for
  /// tools and tests, never for a poll loop.
  Result write(std::size_t slot, const std::uint8_t* data, std::size_t length) {
    Result result = begin_write(slot, data, length);
    while (result == Result::kOk) {
      result = step_write();
      if (result != Result::kBusy) return result;
      result = Result::kOk;
    }
    return result;
  }

 protected:
  ~Storage() = default;
};

/// Base of a backend whose write is done in one bounded call: begin_write() writes, the
/// next step_write() reports that it is done.
class ImmediateStorage : public Storage {
 public:
  Result begin_write(std::size_t slot, const std::uint8_t* data, std::size_t length) final {
    if (written_) return Result::kBusy;
    const Result result = write_now(slot, data, length);
    written_ = result == Result::kOk;
    return result;
  }
  Result step_write() final {
    if (!written_) return Result::kInvalidArgument;
    written_ = false;
    return Result::kOk;
  }

 protected:
  /// The whole write, as begin_write() specifies (kOk once the bytes are stored).
  virtual Result write_now(std::size_t slot, const std::uint8_t* data, std::size_t length) = 0;
  ~ImmediateStorage() = default;

 private:
  bool written_ = false;
};

}  // namespace psocal::hal
