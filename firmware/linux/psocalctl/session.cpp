#include "session.hpp"

#include "psocal/status.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <iostream>

#include <poll.h>
#include <signal.h>
#include <unistd.h>

namespace psocal::linux_board {
namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

}  // namespace

std::uint64_t now_ms() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                        std::chrono::steady_clock::now().time_since_epoch())
                                        .count());
}

void stop_on_signals() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool stop_requested() { return g_stop != 0; }

void report_error(const Options& o, const std::string& message, int code) {
  if (o.json_output) {
    std::cout << nlohmann::json{{"error", message}, {"exit_code", code}}.dump() << "\n";
  } else {
    std::cerr << "psocalctl: " << message << "\n";
  }
}

int refused(const Options& o, const char* what, const protocol::AckFrame& ack) {
  std::string message = std::string(what) + " refused: " + protocol::to_string(ack.code);
  if (ack.detail != 0)
    message += std::string(" (") + to_string(static_cast<Status>(ack.detail)) + ")";
  report_error(o, message, kExitRefused);
  return kExitRefused;
}

// Tags start from the process id, so that two psocalctl runs in a row do not reuse a tag
// whose late ack is still on the bus.
Session::Session(std::unique_ptr<hal::SocketCanLink> link, const Options& options)
    : link_(std::move(link)),
      host_(*link_, static_cast<std::uint8_t>(options.node),
            static_cast<std::uint8_t>(::getpid() + 1)),
      timeout_ms_(static_cast<std::uint64_t>(options.timeout_s * 1000)) {}

void Session::poll_link(std::uint64_t ms) {
  pollfd p{link_->fd(), POLLIN, 0};
  ::poll(&p, 1, static_cast<int>(std::min<std::uint64_t>(ms, 100)));
}

bool Session::next(hal::CanFrame& out, std::uint64_t ms) {
  const std::uint64_t deadline = now_ms() + ms;
  for (;;) {
    if (link_->receive(out)) return true;
    const std::uint64_t now = now_ms();
    if (now >= deadline || g_stop) return false;
    poll_link(deadline - now);
  }
}

bool Session::wait_for(const std::function<bool()>& done, std::uint64_t ms) {
  const std::uint64_t deadline = now_ms() + ms;
  for (;;) {
    link_->flush();  // a frame the client sent while the socket was full goes out first
    host_.tick();
    if (done()) return true;
    const std::uint64_t now = now_ms();
    if (now >= deadline || g_stop) return false;
    poll_link(deadline - now);
  }
}

bool Session::until(const std::function<bool()>& done, const char*) {
  return wait_for(done, timeout_ms_);
}

}  // namespace psocal::linux_board
