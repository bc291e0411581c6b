// The ARM CMSDK APB UART of the MPS2 boards (UART0 at 0x40004000 on the AN385/AN386) as a
// hal::SerialPort: receive and transmit interrupt-driven through fixed rings.
//
// Interrupt context: on_receive_interrupt(), on_transmit_interrupt(), on_overrun_interrupt()
// are called from the board's handlers (the UART's RX, TX and combined overrun IRQs) and
// only touch their own ring ends. Everything else runs in thread context and never blocks.
#pragma once

#include "psocal/hal/slcan/serial_port.hpp"

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace psocal::hal::mps2 {

class CmsdkUart final : public SerialPort {
 public:
  /// Bytes: 186 frame lines, 0.36 s of the line at 115200 baud, far more than arrives during
  /// the longest poll (storage writes are stepped, so no poll waits for a flash erase).
  static constexpr std::size_t kRxRing = 4096;
  static constexpr std::size_t kTxRing = 512;  ///< Bytes: 23 frame lines.

  /// `base`: the UART's registers; `clock_hz`, `baud`: its APB clock and line rate.
  CmsdkUart(std::uintptr_t base, std::uint32_t clock_hz, std::uint32_t baud);
  /// Enables receive, transmit and their interrupts (the NVIC lines are the board's).
  void start();

  std::size_t read(std::uint8_t* data, std::size_t capacity) override;
  std::size_t writable() const override;
  std::size_t write(const std::uint8_t* data, std::size_t length) override;
  const SerialErrors& errors() const override { return errors_; }
  /// Bytes received and not read yet.
  std::size_t received() const {
    return rx_head_.load(std::memory_order_acquire) - rx_tail_.load(std::memory_order_relaxed);
  }

  void on_receive_interrupt();
  void on_transmit_interrupt();
  void on_overrun_interrupt();

 private:
  volatile std::uint32_t& reg(std::uintptr_t offset) const {
    return *reinterpret_cast<volatile std::uint32_t*>(base_ + offset);
  }
  void transmit_some();  // moves bytes from the ring to the UART while it takes them

  std::uintptr_t base_;
  std::uint32_t divider_;
  std::uint8_t rx_[kRxRing] = {};
  std::atomic<std::uint32_t> rx_head_{0};  // written by the RX interrupt
  std::atomic<std::uint32_t> rx_tail_{0};  // written by read()
  std::uint8_t tx_[kTxRing] = {};
  std::atomic<std::uint32_t> tx_head_{0};  // written by write()
  std::atomic<std::uint32_t> tx_tail_{0};  // written by transmit_some()
  SerialErrors errors_{};
};

}  // namespace psocal::hal::mps2
