// The psocal unit on the MPS2 AN386 board (QEMU mps2-an386, Cortex-M4F): the composition root
// of firmware::Application<float>, the same application psocald runs on a Linux board, on
// the board's backends: SysTick clock, SLCAN over UART0 (the host attaches slcand to the
// UART's pty and sees an ordinary SocketCAN interface), the STM32F4-like NOR flash stand-in,
// the FPGA LED and boot-argument lines, the host's entropy, HMAC-SHA-256 from mbedTLS, and
// the chip temperature from a host file (boot argument temperature=PATH; without it the unit
// has no sensor and sends no temperature frame).
//
// It also measures itself for docs/footprint.md: under QEMU's -icount shift=0 every
// instruction advances virtual time by 1 ns, so SysTick ticks around each poll() count its
// instructions; the image times a spin loop of known length at boot to convert. Reports go
// to the semihosting console as `key value` lines (read by the tests and footprint.py):
//   boot ...            after start(): state, active record, ticks of power-up to here
//   first_output ...    ticks of power-up to the first poll that applies a valid record
//   calibration ...     when a calibration ends: its polls and instructions
//   polls ...           every second: count, worst, p99, mean instructions of poll()
//   slow ...            each poll above 50,000 instructions: its states, frames, commands, poses
//   slcan ..., flash ... counters
#include "../board.h"
#include "../text_line.hpp"
#include "boot_args.hpp"
#include "poll_stats.hpp"

#include "psocal/firmware/application.hpp"
#include "psocal/hal/mbedtls/hmac_authenticator.hpp"
#include "psocal/hal/mps2/board_lines.hpp"
#include "psocal/hal/mps2/cmsdk_uart.hpp"
#include "psocal/hal/mps2/emulated_nor_flash.hpp"
#include "psocal/hal/mps2/flash_layout.hpp"
#include "psocal/hal/mps2/host_entropy.hpp"
#include "psocal/hal/mps2/host_temperature.hpp"
#include "psocal/hal/mps2/nor_flash_storage.hpp"
#include "psocal/hal/mps2/semihosting.hpp"
#include "psocal/hal/mps2/systick_clock.hpp"
#include "psocal/hal/slcan/slcan_link.hpp"

#include <cstdint>
#include <cstring>

namespace {

using namespace psocal;
namespace semihosting = hal::mps2::semihosting;

constexpr std::uint32_t kCpuHz = 25000000;  // the AN386 FPGA image's SYSCLK
constexpr std::uintptr_t kUart0 = 0x40004000u;
constexpr std::uint32_t kBaud = 115200;
constexpr std::uint32_t kSpinIterations = 100000;
constexpr std::uintptr_t kNvicIser0 = 0xE000E100u;
constexpr std::uint32_t kUart0RxIrq = 0, kUart0TxIrq = 1, kUartOverrunIrq = 12;

// The interrupt handlers reach these; everything else gets them by reference.
hal::mps2::SysTickClock g_clock(kCpuHz);
hal::mps2::CmsdkUart g_uart(kUart0, kCpuHz, kBaud);

class Report : public mcu::TextLine<Report, 256> {
 public:
  void print() {
    text("\n");
    semihosting::write0(c_str());
    clear();
  }
};

void on_power_lost(std::uint32_t operation, bool erasing) {
  Report r;
  r.text("powerloss").field("operation", operation).text(erasing ? " erasing" : " programming");
  r.print();
  semihosting::exit(9);
}

std::uint64_t ticks_of_spin(std::uint32_t iterations) {
  const std::uint64_t start = g_clock.ticks();
  register std::uint32_t r0 __asm__("r0") = iterations;
  __asm__ volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(r0)
      :
      : "cc");
  return g_clock.ticks() - start;
}

std::size_t load_key(const char* path, std::uint8_t* key, std::size_t capacity) {
  if (path[0] == '\0') return 0;
  const int file = semihosting::open(path, semihosting::OpenMode::kReadBinary);
  if (file < 0) return 0;
  char text[200];
  const std::size_t length = semihosting::read(file, text, sizeof text);
  semihosting::close(file);
  const std::size_t bytes = mcu::decode_hex_key(text, length, key, capacity);
  std::memset(text, 0, sizeof text);
  return bytes;
}

firmware::AppConfig<float> app_config(const mcu::BootArgs& args, std::uint32_t seed) {
  firmware::AppConfig<float> config;
  config.node_id = static_cast<std::uint8_t>(args.node);
  config.can_gate_us = args.gate_us;
  if (args.window != 0) config.detector.window = args.window;  // start() checks its range
  config.nominal.scale = Vec3<float>::Constant(560000.0f);
  config.quality.max_residual_rms_ug = 2000.0f;
  config.detector.max_dwell_s = 2.5f;
  config.pose_timeout_ms = 20000;
  config.calibration_timeout_ms = 120000;
  config.auth.modes = firmware::kAuthInterlock | firmware::kAuthChallenge;
  config.seed = seed;
  return config;
}

bool calibrating(protocol::UnitState state) {
  return state == protocol::UnitState::kCollecting || state == protocol::UnitState::kSolving;
}

void report_counters(const hal::SlcanLink& can, const hal::mps2::NorFlashStorage& storage,
                     const firmware::AppCounters& app) {
  const hal::SlcanCounters& s = can.counters();
  Report r;
  r.text("slcan")
      .field("lines", s.lines)
      .field("frames", s.frames)
      .field("commands", s.commands)
      .field("refused", s.refused)
      .field("bad_syntax", s.bad_syntax)
      .field("unknown", s.unknown)
      .field("overlong", s.overlong)
      .field("while_closed", s.while_closed)
      .field("unsupported", s.unsupported)
      .field("rx_full", s.rx_full)
      .field("replies_lost", s.replies_lost)
      .field("uart_overruns", g_uart.errors().overruns)
      .field("uart_framing", g_uart.errors().framing)
      .field("tx_dropped", can.errors().dropped)
      .field("open", can.open() ? 1u : 0u);
  r.print();
  r.text("flash")
      .field("erases", storage.counters().erases)
      .field("programs", storage.counters().programs)
      .field("failures", storage.counters().failures)
      .field("storage_failures", app.storage_failures);
  r.print();
}

std::uint32_t seed_from(hal::mps2::HostEntropy& entropy) {
  std::uint32_t seed = 0;
  entropy.fill(reinterpret_cast<std::uint8_t*>(&seed), sizeof seed);
  return seed;
}

hal::mps2::EmulatedNorFlashConfig flash_config(const mcu::BootArgs& args) {
  hal::mps2::EmulatedNorFlashConfig config;
  config.power_loss_after = args.power_loss_after;
  config.refuse_erase = args.flash_fails;
  config.power_lost = on_power_lost;
  config.sectors = hal::mps2::kLayoutSectors;
  return config;
}

// The UART and its receive, transmit and overrun interrupts: from here bytes from the host
// arrive.
void start_uart() {
  g_uart.start();
  volatile std::uint32_t& iser0 = *reinterpret_cast<volatile std::uint32_t*>(kNvicIser0);
  iser0 = (1u << kUart0RxIrq) | (1u << kUart0TxIrq) | (1u << kUartOverrunIrq);
}

// The spin loop runs two instructions a turn (subs, bne); rounded to the nearest whole.
std::uint64_t instructions_per_tick(std::uint64_t spin_ticks) {
  return spin_ticks == 0 ? 1 : (2u * kSpinIterations + spin_ticks / 2) / spin_ticks;
}

using App = firmware::Application<float>;

// What the boot report says: what the unit found at power-up and what start() took.
struct Boot {
  bool entropy = false;
  bool flash = false;
  std::size_t key = 0;  // the device key's bytes; 0: none
  bool temperature = false;
  std::uint64_t spin_ticks = 0;
  std::uint64_t instructions_per_tick = 1;
  Status started = Status::kOk;
  std::uint64_t start_began = 0;  // ticks since power-up
  std::uint64_t start_ended = 0;
};

void report_boot(const App& app, const Boot& boot, const mcu::BootArgs& args) {
  Report r;
  r.text("boot")
      .field("status", static_cast<unsigned>(boot.started))
      .field("state", static_cast<unsigned>(app.state()))
      .field("record", app.store().has_active() ? app.store().active().write_counter : 0u)
      .field("previous", app.store().has_previous() ? app.store().previous().write_counter : 0u)
      .field("calibrated", app.calibrated() ? 1u : 0u)
      .field("last_error", static_cast<unsigned>(app.last_error()))
      .field("flash", boot.flash ? 1u : 0u)
      .field("key", boot.key)
      .field("entropy", boot.entropy ? 1u : 0u)
      .field("temperature", boot.temperature ? 1u : 0u)
      .field("unknown_args", args.unknown)
      .field("ticks_spin", boot.spin_ticks)
      .field("spin_iterations", kSpinIterations)
      .field("instructions_per_tick", boot.instructions_per_tick)
      .field("ticks_start", boot.start_ended - boot.start_began)
      .field("ticks_to_start", boot.start_ended);
  r.print();
}

// One poll() timed, with the states it went between and what it did: the loop's reports are
// made of these.
struct Poll {
  std::uint64_t before = 0;  // ticks since power-up
  std::uint64_t after = 0;
  std::uint64_t instructions = 0;
  protocol::UnitState from = protocol::UnitState::kBoot;
  protocol::UnitState to = protocol::UnitState::kBoot;
  std::uint32_t frames = 0;    // received
  std::uint32_t commands = 0;  // answered
  std::uint32_t poses = 0;     // found
};

Poll timed_poll(App& app, protocol::UnitState from, std::uint64_t instructions_per_tick) {
  const std::uint32_t poses_before = app.counters().poses;
  const std::uint32_t frames_before = app.counters().frames_received;
  const std::uint32_t commands_before = app.counters().commands;
  Poll p;
  p.from = from;
  p.before = g_clock.ticks();
  app.poll();
  p.after = g_clock.ticks();
  // The flash erases and programs while the loop sleeps: a poll never waits for it.
  p.instructions = (p.after - p.before) * instructions_per_tick;
  p.to = app.state();
  p.frames = app.counters().frames_received - frames_before;
  p.commands = app.counters().commands - commands_before;
  p.poses = app.counters().poses - poses_before;
  return p;
}

// What the poll loop keeps between polls for its reports.
struct Watch {
  std::uint64_t instructions_per_tick = 1;
  std::uint64_t next_report_us = 0;
  bool first_output_reported = false;
  protocol::UnitState last_state = protocol::UnitState::kBoot;
  std::uint64_t calibration_instructions = 0;  // of the calibration under way
  std::uint64_t calibration_polls = 0;
  std::uint64_t longest_poll_ticks = 0;
  // The worst poll so far: its states, whether it found a pose, the frames it read.
  protocol::UnitState worst_from = protocol::UnitState::kBoot;
  protocol::UnitState worst_to = protocol::UnitState::kBoot;
  bool worst_found_pose = false;
  std::uint32_t worst_frames = 0;
};

// Before `stats` takes the poll in: it compares with the worst so far.
void note_worst(Watch& w, const Poll& p, const mcu::PollStats& stats) {
  if (p.instructions > stats.worst()) {
    w.worst_from = p.from;
    w.worst_to = p.to;
    w.worst_found_pose = p.poses != 0;
    w.worst_frames = p.frames;
  }
  if (p.after - p.before > w.longest_poll_ticks) w.longest_poll_ticks = p.after - p.before;
}

// Each poll over the bound, with its context.
void report_slow(const Poll& p) {
  if (p.instructions <= mcu::PollStats::kTarget) return;
  Report r;
  r.text("slow")
      .field("instructions", p.instructions)
      .field("from", static_cast<unsigned>(p.from))
      .field("to", static_cast<unsigned>(p.to))
      .field("frames", p.frames)
      .field("commands", p.commands)
      .field("poses", p.poses);
  r.print();
}

void report_first_output(Watch& w, const App& app, const Poll& p) {
  if (w.first_output_reported || !app.calibrated()) return;
  w.first_output_reported = true;
  Report r;
  r.text("first_output")
      .field("ticks", p.after)
      .field("instructions", p.after * w.instructions_per_tick);
  r.print();
}

// A poll that starts, continues or ends a calibration counts to it.
void count_calibration(Watch& w, const Poll& p) {
  if (calibrating(p.to) || calibrating(p.from)) {
    w.calibration_instructions += p.instructions;
    ++w.calibration_polls;
  }
}

// A change of state, and the calibration's totals when it ends one.
void report_state_change(Watch& w, const App& app, const Poll& p) {
  if (p.to == p.from) return;
  Report r;
  r.text("state")
      .field("from", static_cast<unsigned>(p.from))
      .field("to", static_cast<unsigned>(p.to))
      .field("last_error", static_cast<unsigned>(app.last_error()))
      .field("record", app.store().has_active() ? app.store().active().write_counter : 0u);
  r.print();
  if (calibrating(p.from) && !calibrating(p.to)) {
    r.text("calibration")
        .field("polls", w.calibration_polls)
        .field("instructions", w.calibration_instructions);
    r.print();
    w.calibration_instructions = 0;
    w.calibration_polls = 0;
  }
  w.last_state = p.to;
}

void report_each_second(Watch& w, const App& app, const mcu::PollStats& stats,
                        const hal::SlcanLink& can, const hal::mps2::NorFlashStorage& storage) {
  const std::uint64_t now = g_clock.now_us();
  if (now < w.next_report_us) return;
  w.next_report_us = now + 1000000u;
  Report r;
  r.text("polls")
      .field("count", stats.count())
      .field("worst", stats.worst())
      .field("p99", stats.quantile(990))
      .field("above_50000", stats.above_target())
      .field("p999", stats.quantile(999))
      .field("mean", stats.mean())
      .field("worst_from", static_cast<unsigned>(w.worst_from))
      .field("worst_to", static_cast<unsigned>(w.worst_to))
      .field("worst_found_pose", w.worst_found_pose ? 1u : 0u)
      .field("worst_frames", w.worst_frames)
      .field("longest_us", w.longest_poll_ticks / g_clock.ticks_per_us())
      .field("stack_used", board_stack_used());
  r.print();
  report_counters(can, storage, app.counters());
}

// Nothing to do until the next byte or the next millisecond: sleep (the UART and SysTick
// interrupts wake the core). A solve or a model fit keeps the loop busy.
void sleep_unless_busy(const App& app) {
  if (!app.working() && g_uart.received() == 0) {
    __asm__ volatile("dsb\n wfi" : : : "memory");
  }
}

// The unit's life after start(): poll, measure each poll, report.
[[noreturn]] void poll_forever(App& app, const hal::SlcanLink& can,
                               const hal::mps2::NorFlashStorage& storage, mcu::PollStats& stats,
                               std::uint64_t instructions_per_tick) {
  Watch w;
  w.instructions_per_tick = instructions_per_tick;
  w.next_report_us = g_clock.now_us() + 1000000u;
  w.last_state = app.state();
  w.worst_from = w.last_state;
  w.worst_to = w.last_state;
  for (;;) {
    const Poll p = timed_poll(app, w.last_state, instructions_per_tick);
    note_worst(w, p, stats);
    stats.add(p.instructions);
    report_slow(p);
    report_first_output(w, app, p);
    count_calibration(w, p);
    report_state_change(w, app, p);
    report_each_second(w, app, stats, can, storage);
    sleep_unless_busy(app);
  }
}

}  // namespace

// The unit never returns from main: destructors of its static objects never run, so their
// registration is a no-op (newlib's atexit list is not linked).
extern "C" {
void* __dso_handle = nullptr;
int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }
}

extern "C" void SysTick_Handler(void) { g_clock.on_tick(); }
extern "C" void Uart0Rx_Handler(void) { g_uart.on_receive_interrupt(); }
extern "C" void Uart0Tx_Handler(void) { g_uart.on_transmit_interrupt(); }
extern "C" void UartOverrun_Handler(void) { g_uart.on_overrun_interrupt(); }
extern "C" void Unused_Handler(void);

// The AN386's external interrupts this image uses (after the 16 core vectors of startup.c).
using Vector = void (*)(void);
extern "C" __attribute__((section(".vectors.irq"), used)) const Vector g_irq_vectors[16] = {
    Uart0Rx_Handler,     Uart0Tx_Handler, Unused_Handler, Unused_Handler,
    Unused_Handler,      Unused_Handler,  Unused_Handler, Unused_Handler,
    Unused_Handler,      Unused_Handler,  Unused_Handler, Unused_Handler,
    UartOverrun_Handler, Unused_Handler,  Unused_Handler, Unused_Handler,
};

// The unit's composition root. Its backends and the application are static objects here:
// each shows by name in the image's symbols (app_footprint.py reads main::app, main::can and
// the others) and stays alive for good, since main never returns.
int main() {
  g_clock.start();
  char line[512];
  const mcu::BootArgs args =
      mcu::parse_boot_args(semihosting::command_line(line, sizeof line) ? line : "");
  Boot boot;
  static hal::mps2::HostEntropy entropy;
  boot.entropy = entropy.attach();
  const std::uint32_t seed = boot.entropy ? seed_from(entropy) : 0;
  static hal::mps2::EmulatedNorFlash flash(g_clock, flash_config(args));
  boot.flash = flash.attach(args.flash);
  static hal::mps2::NorFlashStorage storage(flash, hal::mps2::kRecordFirstSector);
  static hal::mps2::NorFlashStorage thermal_storage(flash, hal::mps2::kThermalFirstSector);
  std::uint8_t key[hal::HmacAuthenticator::kMaxKey];
  boot.key = load_key(args.key, key, sizeof key);
  static hal::HmacAuthenticator mac(key, boot.key);
  std::memset(key, 0, sizeof key);
  static hal::SlcanLink can(g_uart, g_clock);
  static hal::mps2::BoardLines lines(args.strap, args.interlock);
  // `args` lives as long as the unit (main never returns): the sensor may hold its path.
  boot.temperature = args.temperature[0] != '\0';
  static hal::mps2::HostTemperature temperature(boot.temperature ? args.temperature : nullptr);

  start_uart();
  boot.spin_ticks = ticks_of_spin(kSpinIterations);
  boot.instructions_per_tick = instructions_per_tick(boot.spin_ticks);

  static firmware::Application<float> app(
      firmware::Platform{g_clock, can, lines, storage, nullptr, boot.key > 0 ? &mac : nullptr,
                         boot.entropy ? &entropy : nullptr,
                         boot.temperature ? &temperature : nullptr, &thermal_storage});
  boot.start_began = g_clock.ticks();
  boot.started = app.start(app_config(args, seed));
  boot.start_ended = g_clock.ticks();
  report_boot(app, boot, args);
  static mcu::PollStats stats;
  poll_forever(app, can, storage, stats, boot.instructions_per_tick);
}
