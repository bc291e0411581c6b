// psocalctl monitor: live traffic, decoded, one line (or JSON document) per frame.
#include "commands.hpp"
#include "output.hpp"

#include <cstdio>
#include <iostream>
#include <string>

namespace psocal::linux_board {

int cmd_monitor(Session& session, const Options& o, bool all_nodes, long max_frames,
                double seconds) {
  long shown = 0;
  const std::uint64_t end = seconds > 0 ? now_ms() + static_cast<std::uint64_t>(seconds * 1000) : 0;
  hal::CanFrame frame;
  while (!stop_requested() && (max_frames <= 0 || shown < max_frames) &&
         (end == 0 || now_ms() < end)) {
    if (!session.next(frame, 200)) continue;
    if (!all_nodes && protocol::node_of(frame.id) != session.node()) continue;
    nlohmann::json j = frame_json(frame);
    j["timestamp_us"] = frame.timestamp_us;
    if (o.json_output) {
      std::cout << j.dump() << std::endl;
    } else {
      std::string line;
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (it.key() == "type" || it.key() == "timestamp_us") continue;
        line += " " + it.key() + "=" + (it->is_string() ? it->get<std::string>() : it->dump());
      }
      std::printf("%.6f %03X %-10s%s\n", static_cast<double>(frame.timestamp_us) * 1e-6, frame.id,
                  j["type"].get<std::string>().c_str(), line.c_str());
      std::fflush(stdout);
    }
    ++shown;
  }
  return kExitOk;
}

}  // namespace psocal::linux_board
