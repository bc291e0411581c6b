#include "psocal/hal/gpiod/gpiod_pulse_source.hpp"

#include "gpiod_lines.hpp"

#include <chrono>
#include <exception>

#include <time.h>

namespace psocal::hal {
namespace {

// The kernel's per-line event buffer (GPIO uAPI v1, which libgpiod 1.6 uses).
constexpr std::size_t kKernelEventBuffer = 16;

std::uint64_t monotonic_ns() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::uint64_t>(now.tv_sec) * 1000000000u +
         static_cast<std::uint64_t>(now.tv_nsec);
}

}  // namespace

struct GpiodPulseSource::Lines {
  struct Counted {
    gpiod::line line;
    int axis = 0;
    int sign = 1;
  };
  std::vector<Counted> lines;
};

GpiodPulseSource::GpiodPulseSource(std::unique_ptr<Lines> lines, const GpioPulseConfig& config)
    : lines_(std::move(lines)),
      gate_ns_(std::uint64_t{config.gate_us} * 1000u),
      grace_ns_(std::uint64_t{config.grace_us} * 1000u),
      queue_capacity_(config.queue_capacity == 0 ? 1 : config.queue_capacity),
      origin_ns_(monotonic_ns()) {}

GpiodPulseSource::~GpiodPulseSource() = default;

std::unique_ptr<GpiodPulseSource> GpiodPulseSource::open(const GpioPulseConfig& config,
                                                         std::string& error) {
  if (config.gate_us == 0) {
    error = "gate interval must be positive";
    return nullptr;
  }
  auto lines = std::make_unique<Lines>();
  try {
    for (int axis = 0; axis < 3; ++axis) {
      for (int sign : {1, -1}) {
        const GpioLineConfig& line_config = sign > 0 ? config.up[static_cast<std::size_t>(axis)]
                                                     : config.down[static_cast<std::size_t>(axis)];
        if (line_config.name.empty()) {
          if (sign > 0) {
            error = "axis " + std::to_string(axis) + " has no + line";
            return nullptr;
          }
          continue;
        }
        Lines::Counted counted;
        counted.line = detail::find_named_line(config.chip, line_config.name);
        counted.axis = axis;
        counted.sign = sign;
        gpiod::line_request request;
        request.consumer = kGpioConsumer;
        request.request_type = gpiod::line_request::EVENT_RISING_EDGE;
        request.flags = detail::request_flags(line_config);
        counted.line.request(request);
        lines->lines.push_back(std::move(counted));
      }
    }
  } catch (const std::exception& e) {
    error = e.what();
    return nullptr;
  }
  return std::unique_ptr<GpiodPulseSource>(new GpiodPulseSource(std::move(lines), config));
}

std::vector<int> GpiodPulseSource::fds() const {
  std::vector<int> out;
  for (const auto& counted : lines_->lines) out.push_back(counted.line.event_get_fd());
  return out;
}

void GpiodPulseSource::add_edge(std::uint64_t timestamp_ns, int axis, int sign) {
  ++counters_.edges;
  if (timestamp_ns < origin_ns_) return;  // before counting began
  std::uint64_t gate = (timestamp_ns - origin_ns_) / gate_ns_;
  if (gate < first_open_gate_) {
    ++counters_.late_edges;
    gate = first_open_gate_;
  } else if (gate >= first_open_gate_ + kOpenGates) {
    gate = first_open_gate_ + kOpenGates - 1;  // cannot happen with a sane clock
  }
  open_counts_[gate % kOpenGates][static_cast<std::size_t>(axis)] += sign;
}

void GpiodPulseSource::drain_events() {
  for (const auto& counted : lines_->lines) {
    try {
      bool first_read = true;
      while (counted.line.event_wait(std::chrono::nanoseconds(0))) {
        const std::vector<gpiod::line_event> events = counted.line.event_read_multiple();
        if (first_read && events.size() >= kKernelEventBuffer) {
          ++counters_.buffer_full;
          overrun_pending_ = true;
        }
        first_read = false;
        for (const gpiod::line_event& event : events) {
          if (event.event_type != gpiod::line_event::RISING_EDGE) continue;
          add_edge(static_cast<std::uint64_t>(event.timestamp.count()), counted.axis, counted.sign);
        }
        if (events.size() < kKernelEventBuffer) break;
      }
    } catch (const std::exception&) {
      overrun_pending_ = true;  // a failed read loses whatever it held
    }
  }
}

void GpiodPulseSource::close_finished_gates(std::uint64_t now_ns) {
  while (now_ns >= origin_ns_ + (first_open_gate_ + 1) * gate_ns_ + grace_ns_) {
    auto& counts = open_counts_[first_open_gate_ % kOpenGates];
    PulseSample sample;
    for (std::size_t a = 0; a < 3; ++a) sample.counts[a] = counts[a];
    sample.interval_us = static_cast<std::uint32_t>(gate_ns_ / 1000u);
    sample.sequence = static_cast<std::uint32_t>(first_open_gate_);
    counts = {0, 0, 0};
    ++first_open_gate_;
    if (finished_.size() >= queue_capacity_) {
      finished_.erase(finished_.begin());
      ++counters_.dropped_gates;
      overrun_pending_ = true;
    }
    finished_.push_back(sample);
  }
}

PulseRead GpiodPulseSource::poll(PulseSample& out) {
  drain_events();
  close_finished_gates(monotonic_ns());
  if (finished_.empty()) return PulseRead::kNone;
  out = finished_.front();
  finished_.erase(finished_.begin());
  if (overrun_pending_) {
    overrun_pending_ = false;
    return PulseRead::kOverrun;
  }
  return PulseRead::kSample;
}

}  // namespace psocal::hal
