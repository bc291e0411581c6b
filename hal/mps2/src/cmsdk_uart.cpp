#include "psocal/hal/mps2/cmsdk_uart.hpp"

#include "interrupts.hpp"

namespace psocal::hal::mps2 {
namespace {

// Registers (ARM CoreLink SDK, APB UART).
constexpr std::uintptr_t kData = 0x00;
constexpr std::uintptr_t kState = 0x04;
constexpr std::uintptr_t kCtrl = 0x08;
constexpr std::uintptr_t kIntStatus = 0x0C;  // write: INTCLEAR
constexpr std::uintptr_t kBaudDiv = 0x10;

constexpr std::uint32_t kStateTxFull = 1u << 0;
constexpr std::uint32_t kStateRxFull = 1u << 1;
constexpr std::uint32_t kStateTxOverrun = 1u << 2;
constexpr std::uint32_t kStateRxOverrun = 1u << 3;

constexpr std::uint32_t kCtrlTxEnable = 1u << 0;
constexpr std::uint32_t kCtrlRxEnable = 1u << 1;
constexpr std::uint32_t kCtrlTxInt = 1u << 2;
constexpr std::uint32_t kCtrlRxInt = 1u << 3;
constexpr std::uint32_t kCtrlRxOverrunInt = 1u << 5;

constexpr std::uint32_t kIntTx = 1u << 0;
constexpr std::uint32_t kIntRx = 1u << 1;
constexpr std::uint32_t kIntTxOverrun = 1u << 2;
constexpr std::uint32_t kIntRxOverrun = 1u << 3;

static_assert((CmsdkUart::kRxRing & (CmsdkUart::kRxRing - 1)) == 0, "power of two");
static_assert((CmsdkUart::kTxRing & (CmsdkUart::kTxRing - 1)) == 0, "power of two");

}  // namespace

CmsdkUart::CmsdkUart(std::uintptr_t base, std::uint32_t clock_hz, std::uint32_t baud)
    : base_(base), divider_(baud == 0 ? 16u : clock_hz / baud) {
  if (divider_ < 16u) divider_ = 16u;  // the UART's minimum
}

void CmsdkUart::start() {
  reg(kCtrl) = 0;
  reg(kBaudDiv) = divider_;
  reg(kIntStatus) = kIntTx | kIntRx | kIntTxOverrun | kIntRxOverrun;
  reg(kState) = kStateTxOverrun | kStateRxOverrun;
  reg(kCtrl) = kCtrlTxEnable | kCtrlRxEnable | kCtrlTxInt | kCtrlRxInt | kCtrlRxOverrunInt;
}

std::size_t CmsdkUart::read(std::uint8_t* data, std::size_t capacity) {
  const std::uint32_t head = rx_head_.load(std::memory_order_acquire);
  std::uint32_t tail = rx_tail_.load(std::memory_order_relaxed);
  std::size_t n = 0;
  while (n < capacity && tail != head) {
    data[n++] = rx_[tail & (kRxRing - 1)];
    ++tail;
  }
  rx_tail_.store(tail, std::memory_order_release);
  return n;
}

std::size_t CmsdkUart::writable() const {
  return kTxRing -
         (tx_head_.load(std::memory_order_relaxed) - tx_tail_.load(std::memory_order_acquire));
}

std::size_t CmsdkUart::write(const std::uint8_t* data, std::size_t length) {
  std::uint32_t head = tx_head_.load(std::memory_order_relaxed);
  const std::size_t room = writable();
  const std::size_t n = length < room ? length : room;
  for (std::size_t i = 0; i < n; ++i) tx_[(head++) & (kTxRing - 1)] = data[i];
  tx_head_.store(head, std::memory_order_release);
  // The TX interrupt only fires when a byte has gone: start the line if it is idle.
  const InterruptLock lock;
  transmit_some();
  return n;
}

void CmsdkUart::transmit_some() {
  std::uint32_t tail = tx_tail_.load(std::memory_order_relaxed);
  const std::uint32_t head = tx_head_.load(std::memory_order_acquire);
  while (tail != head && (reg(kState) & kStateTxFull) == 0u) {
    reg(kData) = tx_[tail & (kTxRing - 1)];
    ++tail;
  }
  tx_tail_.store(tail, std::memory_order_release);
}

void CmsdkUart::on_receive_interrupt() {
  reg(kIntStatus) = kIntRx;
  std::uint32_t head = rx_head_.load(std::memory_order_relaxed);
  const std::uint32_t tail = rx_tail_.load(std::memory_order_acquire);
  while ((reg(kState) & kStateRxFull) != 0u) {
    const std::uint8_t byte = static_cast<std::uint8_t>(reg(kData));
    if (head - tail == kRxRing) {
      ++errors_.overruns;  // ring full: this byte is dropped, the ring stays intact
    } else {
      rx_[(head++) & (kRxRing - 1)] = byte;
    }
  }
  rx_head_.store(head, std::memory_order_release);
}

void CmsdkUart::on_transmit_interrupt() {
  reg(kIntStatus) = kIntTx;
  transmit_some();
}

void CmsdkUart::on_overrun_interrupt() {
  const std::uint32_t state = reg(kState);
  if ((state & kStateRxOverrun) != 0u) ++errors_.overruns;  // a byte lost in the UART itself
  reg(kState) = state & (kStateTxOverrun | kStateRxOverrun);
  reg(kIntStatus) = kIntTxOverrun | kIntRxOverrun;
}

}  // namespace psocal::hal::mps2
