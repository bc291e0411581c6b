// A byte-stream serial port as a UART driver offers it to a protocol above: non-blocking
// reads and writes on bounded buffers, error counters that only grow. Implemented by a board's
// UART driver (hal/mps2: the CMSDK APB UART), used by SlcanLink.
#pragma once

#include "psocal/hal/interface.hpp"

#include <cstddef>
#include <cstdint>

namespace psocal::hal {

/// Counters of a serial port; they only grow.
struct SerialErrors {
  std::uint32_t overruns = 0;  ///< Bytes lost: the receive ring or the UART was full.
  std::uint32_t framing = 0;   ///< Bytes the UART received with a bad stop bit.
};

class SerialPort : public Interface {
 public:
  /// Non-blocking: copies up to `capacity` received bytes into `data`, returns how many.
  virtual std::size_t read(std::uint8_t* data, std::size_t capacity) = 0;
  /// Bytes the transmit side can take now without blocking.
  virtual std::size_t writable() const = 0;
  /// Non-blocking: queues up to `length` bytes for transmission, returns how many it took.
  virtual std::size_t write(const std::uint8_t* data, std::size_t length) = 0;
  virtual const SerialErrors& errors() const = 0;

 protected:
  ~SerialPort() = default;
};

}  // namespace psocal::hal
