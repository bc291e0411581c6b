// PulseSource backend for I/F converters wired to GPIO lines: each axis has a "+" line whose
// rising edges count up and a "-" line whose rising edges count down. Edges are taken from
// the kernel's edge events, and each is put in the gate interval its kernel timestamp
// (CLOCK_MONOTONIC) falls in, so a late poll never moves a pulse to the wrong gate.
//
// Rates: the kernel keeps 16 events per line between reads, so with the daemon polling every
// millisecond this counts up to about 16 kHz per line without loss. When a read finds a line's
// buffer full, edges may have been lost and the next sample reports PulseRead::kOverrun.
#pragma once

#include "psocal/hal/gpiod/gpio_line.hpp"
#include "psocal/hal/pulse_source.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace psocal::hal {

struct GpioPulseConfig {
  std::string chip;                    ///< As GpioIoConfig::chip.
  std::array<GpioLineConfig, 3> up;    ///< x, y, z "+" lines (required).
  std::array<GpioLineConfig, 3> down;  ///< x, y, z "-" lines (empty name: none).
  std::uint32_t gate_us = 10000;       ///< Gate interval.
  std::uint32_t grace_us = 2000;       ///< Wait past a gate's end for its last events.
  std::size_t queue_capacity = 64;     ///< Finished gates kept for poll().
};

struct GpioPulseCounters {
  std::uint64_t edges = 0;          ///< Rising edges counted.
  std::uint64_t late_edges = 0;     ///< Edges read after their gate was closed (put in the next).
  std::uint32_t buffer_full = 0;    ///< Reads that found a line's kernel buffer full.
  std::uint32_t dropped_gates = 0;  ///< Finished gates lost because poll() was not called.
};

class GpiodPulseSource final : public PulseSource {
 public:
  /// Requests the lines for rising-edge events; nullptr with `error` set on failure.
  static std::unique_ptr<GpiodPulseSource> open(const GpioPulseConfig& config, std::string& error);
  ~GpiodPulseSource();

  /// Reads pending edges, closes finished gates, and returns the oldest finished one.
  PulseRead poll(PulseSample& out) override;
  PulseKind kind() const override { return PulseKind::kAccumulated; }

  /// The lines' event descriptors, for poll(2).
  std::vector<int> fds() const;
  const GpioPulseCounters& counters() const { return counters_; }

 private:
  struct Lines;
  GpiodPulseSource(std::unique_ptr<Lines> lines, const GpioPulseConfig& config);
  void drain_events();
  void close_finished_gates(std::uint64_t now_ns);
  void add_edge(std::uint64_t timestamp_ns, int axis, int sign);

  static constexpr std::size_t kOpenGates = 64;
  std::unique_ptr<Lines> lines_;
  std::uint64_t gate_ns_;
  std::uint64_t grace_ns_;
  std::size_t queue_capacity_;
  std::uint64_t origin_ns_ = 0;
  std::uint64_t first_open_gate_ = 0;
  std::array<std::array<std::int32_t, 3>, kOpenGates> open_counts_{};
  std::vector<PulseSample> finished_;
  bool overrun_pending_ = false;
  GpioPulseCounters counters_{};
};

}  // namespace psocal::hal
