#include "service_notify.hpp"

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <cstring>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

namespace psocal::linux_board {
namespace {

bool parse_u64(const char* text, std::uint64_t& out) {
  if (text == nullptr || *text < '0' || *text > '9') return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (errno != 0 || *end != '\0') return false;
  out = v;
  return true;
}

}  // namespace

std::uint64_t watchdog_interval_us(const char* usec, const char* pid, long own_pid) {
  std::uint64_t interval = 0;
  if (!parse_u64(usec, interval)) return 0;
  if (pid != nullptr) {
    std::uint64_t for_pid = 0;
    if (!parse_u64(pid, for_pid) || for_pid != static_cast<std::uint64_t>(own_pid)) return 0;
  }
  return interval;
}

ServiceNotifier::ServiceNotifier() {
  watchdog_us_ = watchdog_interval_us(std::getenv("WATCHDOG_USEC"), std::getenv("WATCHDOG_PID"),
                                      static_cast<long>(::getpid()));
  const char* socket_name = std::getenv("NOTIFY_SOCKET");
  if (socket_name == nullptr || (socket_name[0] != '/' && socket_name[0] != '@')) return;
  address_ = socket_name;
  if (address_.size() >= sizeof(sockaddr_un{}.sun_path)) return;
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
}

ServiceNotifier::~ServiceNotifier() {
  if (fd_ >= 0) ::close(fd_);
}

bool ServiceNotifier::send(const char* state) {
  if (address_.empty()) return true;
  if (fd_ < 0) return false;
  sockaddr_un to{};
  to.sun_family = AF_UNIX;
  std::memcpy(to.sun_path, address_.data(), address_.size());
  if (to.sun_path[0] == '@') to.sun_path[0] = '\0';  // abstract namespace
  const auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + address_.size());
  const std::size_t size = std::strlen(state);
  ssize_t sent;
  do {
    sent = ::sendto(fd_, state, size, MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&to), length);
  } while (sent < 0 && errno == EINTR);
  return sent == static_cast<ssize_t>(size);
}

}  // namespace psocal::linux_board
