#include "fleet.hpp"
#include "session.hpp"

#include "psocal/hal/socketcan/socketcan_link.hpp"
#include "psocal/host/host_client.hpp"
#include "psocal/linux/protocol_text.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include <poll.h>

namespace psocal::linux_board {
namespace {

using nlohmann::json;
using protocol::AckCode;
using protocol::Opcode;

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// One unit of the fleet: its client (fed the frames of its node from the shared link) and
// how far it got.
struct UnitProgress {
  UnitProgress(hal::CanLink& link, std::uint8_t unit_node, std::uint8_t first_tag)
      : client(link, unit_node, first_tag), node(unit_node) {}

  host::HostClient client;
  std::uint8_t node = 0;
  std::uint8_t tag = 0;
  std::optional<protocol::AckFrame> ack;
  std::optional<protocol::StatusFrame> status;
  std::uint32_t frames = 0;
  double started_s = 0, progress_s = 0, done_s = 0;
  std::uint8_t last_progress = 0;
  bool stalled = false;

  /// The result frames since the start's ack (none count before it).
  const std::array<std::optional<protocol::ResultFrame>, protocol::kResultItems>& results() const {
    return client.results().items;
  }
  bool results_complete() const { return ack && client.results().complete(); }
  bool finished() const { return stalled || (ack && ack->code != AckCode::kOk) || done_s > 0; }
  bool passed() const {
    const auto& q = results()[static_cast<std::size_t>(protocol::ResultItem::kQuality)];
    return results_complete() && q && q->verdict == 0;
  }
};

void take(UnitProgress& u, const hal::CanFrame& frame, double now) {
  ++u.frames;
  const auto any = u.client.take(frame);
  if (!any) return;
  if (any->function == protocol::Function::kAck) {
    if (any->ack.tag == u.tag && any->ack.opcode == Opcode::kStartCalibration) {
      if (!u.ack) u.client.clear_results();  // results from before the start are not this run's
      u.ack = any->ack;
    }
  } else if (any->function == protocol::Function::kStatus) {
    const protocol::StatusFrame& status = any->status;
    if (!u.status || status.progress != u.last_progress || status.state != u.status->state) {
      u.progress_s = now;
      u.last_progress = status.progress;
    }
    u.status = status;
  } else if (any->function == protocol::Function::kResult && u.ack) {
    u.progress_s = now;
  }
  if (u.done_s == 0 && u.results_complete()) u.done_s = now;
}

json unit_json(const UnitProgress& u) {
  json j{{"node", u.node}, {"frames", u.frames}};
  j["ack"] = u.ack ? protocol::to_string(u.ack->code) : "none";
  j["state"] = u.status ? protocol::to_string(u.status->state) : "unknown";
  j["stalled"] = u.stalled;
  j["pass"] = u.passed();
  if (u.done_s > 0) j["seconds"] = u.done_s - u.started_s;
  json params = json::object();
  for (std::uint8_t i = 0; i < protocol::kResultItems; ++i) {
    const auto& r = u.results()[i];
    if (!r) continue;
    json p{{"value", r->value}};
    if (r->item == protocol::ResultItem::kQuality) {
      p["verdict"] = verdict_text(r->verdict);
      p["poses"] = r->poses;
    } else {
      p["sigma"] = r->sigma;
    }
    params[protocol::to_string(r->item)] = p;
  }
  j["parameters"] = params;
  return j;
}

}  // namespace

bool parse_node_list(const std::string& spec, std::vector<std::uint8_t>& out) {
  out.clear();
  std::size_t at = 0;
  while (at <= spec.size()) {
    const std::size_t comma = std::min(spec.find(',', at), spec.size());
    const std::string part = spec.substr(at, comma - at);
    unsigned first = 0, last = 0;
    char tail = 0;
    if (std::sscanf(part.c_str(), "%u-%u%c", &first, &last, &tail) == 2) {
    } else if (std::sscanf(part.c_str(), "%u%c", &first, &tail) == 1) {
      last = first;
    } else {
      return false;
    }
    if (first > last || last > 15) return false;
    for (unsigned n = first; n <= last; ++n) {
      if (std::find(out.begin(), out.end(), n) != out.end()) return false;
      out.push_back(static_cast<std::uint8_t>(n));
    }
    at = comma + 1;
  }
  return !out.empty();
}

namespace {

using Units = std::array<std::optional<UnitProgress>, 16>;

std::unique_ptr<hal::SocketCanLink> open_fleet_link(const FleetOptions& o) {
  hal::SocketCanConfig config;
  config.interface = o.interface;
  config.queue_capacity = 64;
  // What any unit sends: acks, status and heartbeats, results.
  config.filters.push_back({0x210u, 0x7F0});
  config.filters.push_back({0x300u, 0x7E0});
  config.filters.push_back({0x400u, 0x700});
  config.receive_buffer_bytes = 1 << 20;
  std::string error;
  auto link = hal::SocketCanLink::open(config, error);
  if (!link) std::cerr << "psocalctl: CAN: " << error << "\n";
  return link;
}

// Follows every unit until each has finished or stalled; the frames of one link go to the
// unit of their node.
void follow_units(hal::SocketCanLink& link, Units& units, const FleetOptions& o) {
  for (;;) {
    hal::CanFrame frame;
    const double now = now_s();
    while (link.receive(frame)) {
      auto& u = units[protocol::node_of(frame.id)];
      if (u) take(*u, frame, now);
    }
    bool all = true;
    for (auto& u : units) {
      if (!u || u->finished()) continue;
      if ((!u->ack && now - u->started_s > o.timeout_s) || now - u->progress_s > o.stall_s) {
        u->stalled = true;
        continue;
      }
      all = false;
    }
    if (all) return;
    link.flush();
    pollfd p{link.fd(), POLLIN, 0};
    ::poll(&p, 1, 50);
  }
}

// The exit code a unit's outcome earns: 3 stalled, 4 refused, 5 failed.
int exit_code(const UnitProgress& u) {
  if (u.passed()) return kExitOk;
  if (u.stalled) return kExitTimeout;
  if (u.ack && u.ack->code != AckCode::kOk) return kExitRefused;
  return kExitCalibrationFailed;
}

void print_unit(const UnitProgress& u, const FleetOptions& o) {
  const json j = unit_json(u);
  if (o.json_output) {
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("node %2u: %-8s %s", u.node, u.passed() ? "pass" : "FAIL",
              j["state"].get<std::string>().c_str());
  if (u.results_complete()) {
    std::printf("  Ka11 %.2f  Ka22 %.2f  Ka33 %.2f  residual %.1f ug  in %.1f s",
                u.results()[0]->value, u.results()[3]->value, u.results()[5]->value,
                u.results()[9]->value, u.done_s - u.started_s);
  } else if (u.stalled) {
    std::printf("  no progress for %.0f s", o.stall_s);
  }
  std::printf("\n");
}

}  // namespace

int run_fleet(const FleetOptions& o) {
  auto link = open_fleet_link(o);
  if (!link) return kExitInterface;
  Units units;
  const double t0 = now_s();
  std::uint8_t tag = 0x80;
  const auto flags = static_cast<std::uint8_t>(o.auto_commit ? protocol::kStartAutoCommit : 0);
  for (std::uint8_t node : o.nodes) {
    UnitProgress& u = units[node].emplace(*link, node, ++tag);
    u.started_s = u.progress_s = t0;
    u.tag = u.client.send(Opcode::kStartCalibration, {flags, 0, 0, 0, 0, 0});
  }
  link->flush();
  follow_units(*link, units, o);

  int rc = kExitOk;
  std::size_t passed = 0;
  for (const auto& u : units) {
    if (!u) continue;
    if (u->passed()) ++passed;
    rc = std::max(rc, exit_code(*u));
    print_unit(*u, o);
  }
  const hal::CanErrors& e = link->errors();
  const json total{{"units", o.nodes.size()}, {"passed", passed},
                   {"seconds", now_s() - t0}, {"lost_in_kernel", link->counters().lost_in_kernel},
                   {"dropped", e.dropped},    {"exit_code", rc}};
  if (o.json_output) {
    std::cout << json{{"summary", total}}.dump() << "\n";
  } else {
    std::printf("%zu of %zu units passed in %.1f s; frames lost in the kernel %u, dropped %u\n",
                passed, o.nodes.size(), now_s() - t0, link->counters().lost_in_kernel, e.dropped);
  }
  return rc;
}

}  // namespace psocal::linux_board
