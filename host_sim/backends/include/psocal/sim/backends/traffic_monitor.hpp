// A bus monitor beside candump's formatting: candump lines with a decoded comment on a
// screen (pulse frames, and status and heartbeat frames that say nothing new, summarised) and
// a candump -l log of every frame. Host only (streams).
#pragma once

#include "psocal/hal/can_link.hpp"
#include "psocal/protocol/any_frame.hpp"
#include "psocal/protocol/hal_frames.hpp"
#include "psocal/sim/backends/candump.hpp"

#include <array>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <ostream>
#include <string>

namespace psocal::sim {

class TrafficMonitor {
 public:
  TrafficMonitor(std::ostream* screen, std::ofstream* log, bool all_frames, bool quiet_pulses,
                 std::uint64_t epoch_us)
      : screen_(screen),
        log_(log),
        all_frames_(all_frames),
        quiet_pulses_(quiet_pulses),
        epoch_us_(epoch_us) {}

  void on_frame(const hal::CanFrame& frame) {
    ++total_;
    const std::uint8_t function = protocol::function_of(frame.id);
    ++by_function_[function];
    if (log_) *log_ << candump_log_line(frame, frame.timestamp_us - epoch_us_) << '\n';
    if (!screen_) return;
    if (!all_frames_ && suppressed(frame)) return;
    flush_summary();
    *screen_ << candump_line(frame) << "   # " << seconds(frame.timestamp_us) << ' '
             << describe_frame(frame) << '\n';
  }

  /// A comment line of the narrative.
  void note(const std::string& line) {
    if (!screen_) return;
    flush_summary();
    *screen_ << "# " << line << '\n';
  }

  void finish() { flush_summary(); }

  /// Shows the next status and heartbeat whatever they say (after a power cycle).
  void forget_periodic() {
    last_status_.fill(0xFF);
    last_heartbeat_ = {{0xFFFFFFFFu, 0, 0}};
  }

  std::uint64_t total() const { return total_; }
  std::uint64_t count(protocol::Function f) const {
    return by_function_[static_cast<std::uint8_t>(f)];
  }
  std::uint64_t results() const {
    std::uint64_t n = 0;
    for (std::uint8_t i = 0; i < protocol::kResultItems; ++i) {
      n += by_function_[static_cast<std::uint8_t>(protocol::Function::kResult) + i];
    }
    return n;
  }

 private:
  std::string seconds(std::uint64_t timestamp_us) const {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.3f",
                  static_cast<double>(timestamp_us - epoch_us_) * 1e-6);
    return buffer;
  }

  // Pulse frames (100 a second) are summarised; status and heartbeat frames are shown when
  // what they say changes (state, poses, next pose, flags, error, record), not every period.
  bool suppressed(const hal::CanFrame& frame) {
    protocol::AnyFrame any;
    if (protocol::decode_any(protocol::to_protocol(frame), any) != protocol::DecodeError::kOk) {
      return false;
    }
    if (any.function == protocol::Function::kPulse) {
      if (pulses_ == 0) first_sequence_ = any.pulse.sequence;
      last_sequence_ = any.pulse.sequence;
      ++pulses_;
      return true;
    }
    if (any.function == protocol::Function::kStatus) {
      const protocol::StatusFrame& status = any.status;
      const std::array<std::uint8_t, 5> key{static_cast<std::uint8_t>(status.state),
                                            status.poses_accepted, status.next_pose, status.flags,
                                            status.last_error};
      if (key == last_status_) return ++periodic_, true;
      last_status_ = key;
      return false;
    }
    if (any.function == protocol::Function::kHeartbeat) {
      const protocol::HeartbeatFrame& heartbeat = any.heartbeat;
      const std::array<std::uint32_t, 3> key{static_cast<std::uint32_t>(heartbeat.state),
                                             heartbeat.flags, heartbeat.record_counter};
      if (key == last_heartbeat_) return ++periodic_, true;
      last_heartbeat_ = key;
      return false;
    }
    return false;
  }

  void flush_summary() {
    std::string line;
    if (pulses_ > 0 && !quiet_pulses_) {
      line = std::to_string(pulses_) + " pulse frames (seq " + std::to_string(first_sequence_) +
             ".." + std::to_string(last_sequence_) + ")";
    }
    if (periodic_ > 0) {
      if (!line.empty()) line += ", ";
      line += std::to_string(periodic_) + " unchanged status/heartbeat frames";
    }
    if (!line.empty()) *screen_ << "  # ... not shown: " << line << '\n';
    pulses_ = 0;
    periodic_ = 0;
  }

  std::ostream* screen_;
  std::ofstream* log_;
  bool all_frames_;
  bool quiet_pulses_;
  std::uint64_t epoch_us_;
  std::uint64_t total_ = 0;
  std::array<std::uint64_t, 128> by_function_{};
  std::uint64_t pulses_ = 0;
  unsigned first_sequence_ = 0;
  unsigned last_sequence_ = 0;
  std::uint64_t periodic_ = 0;
  std::array<std::uint8_t, 5> last_status_{{0xFF, 0xFF, 0xFF, 0xFF, 0xFF}};
  std::array<std::uint32_t, 3> last_heartbeat_{{0xFFFFFFFFu, 0, 0}};
};

}  // namespace psocal::sim
