// psocalctl calibrate: starts a guided calibration, shows its progress and the poses it asks
// for, and reports the result and its verdict.
#include "commands.hpp"
#include "output.hpp"

#include "psocal/linux/protocol_text.hpp"
#include "psocal/schedule.hpp"
#include "psocal/status.hpp"

#include <cstdio>
#include <iostream>

namespace psocal::linux_board {
namespace {

using nlohmann::json;
using protocol::AckCode;
using protocol::Function;
using protocol::Opcode;
using protocol::UnitState;

// Whether the unit still progresses (a pose accepted, or a state other than collecting,
// within the stall time), and what the operator sees of it.
class Progress {
 public:
  Progress(const Options& o, double stall_s)
      : show_(!o.json_output), stall_ms_(static_cast<std::uint64_t>(stall_s * 1000)) {}

  bool stalled() const { return now_ms() - last_progress_ms_ > stall_ms_; }

  void on_status(const protocol::StatusFrame& status) {
    if (status.poses_accepted != last_accepted_ || status.state != UnitState::kCollecting) {
      last_accepted_ = status.poses_accepted;
      last_progress_ms_ = now_ms();
    }
    if (!show_ || stalled()) return;
    if (status.state == UnitState::kCollecting && status.next_pose != last_pose_) {
      last_pose_ = status.next_pose;
      if (status.next_pose != 0xFF) {
        std::fprintf(stderr, "\nturn the unit: %s\n", schedule_pose_name(status.next_pose));
      }
    }
    draw_progress(status);
  }

 private:
  bool show_;
  std::uint64_t stall_ms_;
  std::uint64_t last_progress_ms_ = now_ms();
  std::uint8_t last_accepted_ = 0;
  std::uint8_t last_pose_ = 0xFE;
};

// Sends start_calibration, authorised when a key file is given (an auto-commit, or a start
// that replaces a pending result); kExitOk once the unit accepted it.
int start(Session& session, const Options& o, bool auto_commit, const std::string& key_file) {
  const auto flags = static_cast<std::uint8_t>(auto_commit ? protocol::kStartAutoCommit : 0);
  session.host().clear_results();  // the results to report are the ones this run sends
  std::optional<protocol::AckFrame> ack;
  if (key_file.empty()) {
    ack = session.host().command(session, Opcode::kStartCalibration, {flags, 0, 0, 0, 0, 0});
  } else {
    int rc = kExitOk;
    ack = authorised(session, o, Opcode::kStartCalibration, flags, key_file, rc);
    if (!ack && rc != kExitTimeout) return rc;
  }
  if (!ack) return report_error(o, "no answer to start_calibration", kExitTimeout), kExitTimeout;
  if (ack->code != AckCode::kOk) return refused(o, "start_calibration", *ack);
  if (!o.json_output) std::fprintf(stderr, "calibration started on node %u\n", session.node());
  return kExitOk;
}

// Follows the unit until it awaits a commit, or is idle again (a heartbeat: the calibration
// was stored, failed or aborted); false when it stalled or a signal came. `status` is the
// unit's last word.
bool follow(Session& session, Progress& progress, protocol::StatusFrame& status) {
  hal::CanFrame frame;
  while (!stop_requested()) {
    if (!session.next(frame, 500)) {
      if (progress.stalled()) return false;
      continue;
    }
    const auto any = session.host().take(frame);
    if (!any) continue;
    if (any->function == Function::kHeartbeat) {
      status.state = any->heartbeat.state;
      status.flags = any->heartbeat.flags;
      return true;
    }
    if (any->function != Function::kStatus) continue;
    status = any->status;
    progress.on_status(status);
    if (progress.stalled()) return false;
    if (status.state == UnitState::kAwaitingCommit) return true;
  }
  return false;
}

// The unit's status once the calibration ended (its last error tells whether an ended
// calibration failed): the first status after a status_request's ack, else one that came
// with the ack, else `last`.
protocol::StatusFrame final_status(Session& session, const protocol::StatusFrame& last) {
  host::HostClient& host = session.host();
  const std::uint32_t before_request = host.statuses_received();
  const auto ack = host.command(session, Opcode::kStatusRequest);
  if (!ack || ack->code != AckCode::kOk) return last;
  const std::uint32_t with_ack = host.statuses_received();
  if (session.wait_for([&] { return host.statuses_received() > with_ack; }, session.timeout_ms()) ||
      with_ack > before_request) {
    return *host.status();
  }
  return last;
}

int report(const Options& o, const protocol::StatusFrame& status, const host::ResultSet& results) {
  const bool have_results = results.complete();
  const bool pass =
      have_results &&
      results.items[static_cast<std::size_t>(protocol::ResultItem::kQuality)]->verdict == 0 &&
      (status.state == UnitState::kAwaitingCommit ||
       (status.flags & protocol::kFlagCalibrationValid));
  json out{{"state", protocol::to_string(status.state)},
           {"last_error", to_string(static_cast<Status>(status.last_error))},
           {"flags", flags_text(status.flags)},
           {"pass", pass}};
  if (have_results) out["result"] = results_json(results);
  if (o.json_output) {
    std::cout << out.dump() << "\n";
  } else {
    std::printf("calibration ended: %s, last error %s\n", protocol::to_string(status.state),
                out["last_error"].get<std::string>().c_str());
    if (have_results) print_results(out["result"]);
    std::printf(
        "verdict: %s%s\n", pass ? "pass" : "FAIL",
        status.state == UnitState::kAwaitingCommit ? " (awaiting commit: psocalctl commit)" : "");
  }
  return pass ? kExitOk : kExitCalibrationFailed;
}

}  // namespace

int cmd_calibrate(Session& session, const Options& o, bool auto_commit, double stall_s,
                  const std::string& key_file) {
  if (const int rc = start(session, o, auto_commit, key_file); rc != kExitOk) return rc;
  Progress progress(o, stall_s);
  protocol::StatusFrame status;
  const bool ended = follow(session, progress, status);
  if (!o.json_output) std::fprintf(stderr, "\n");
  if (!ended) {
    report_error(o,
                 stop_requested() ? "interrupted"
                                  : "calibration stalled (no progress, unit or front-end silent)",
                 kExitTimeout);
    return kExitTimeout;
  }
  // Result frames may arrive right after the last status.
  host::HostClient& host = session.host();
  session.wait_for([&] { return host.results().complete(); }, session.timeout_ms());
  const host::ResultSet results = host.results();
  return report(o, final_status(session, status), results);
}

}  // namespace psocal::linux_board
