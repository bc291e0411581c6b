#include "psocal/hal/socketcan/socketcan_link.hpp"

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

namespace psocal::hal {
namespace {

std::string describe(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

std::unique_ptr<SocketCanLink> SocketCanLink::open(const SocketCanConfig& config,
                                                   std::string& error) {
  if (config.interface.empty() || config.interface.size() >= IFNAMSIZ) {
    error = "bad CAN interface name '" + config.interface + "'";
    return nullptr;
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    error = describe("socket(PF_CAN)");
    return nullptr;
  }
  auto fail = [&](const char* what) {
    error = describe(what);
    ::close(fd);
    return nullptr;
  };

  ifreq request{};
  std::strncpy(request.ifr_name, config.interface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd, SIOCGIFINDEX, &request) < 0)
    return fail(("interface " + config.interface).c_str());
  const int index = request.ifr_ifindex;
  bool fd_enabled = false;
  if (config.fd_frames && ::ioctl(fd, SIOCGIFMTU, &request) == 0 &&
      request.ifr_mtu == static_cast<int>(CANFD_MTU)) {
    const int on = 1;
    fd_enabled = ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) == 0;
  }

  // Standard data frames only: extended and remote frames are not the protocol's.
  std::vector<can_filter> filters;
  for (const CanFilter& f : config.filters) {
    filters.push_back({f.id & CAN_SFF_MASK, (f.mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG});
  }
  if (config.filters.empty()) filters.push_back({0, CAN_EFF_FLAG | CAN_RTR_FLAG});
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                   static_cast<socklen_t>(filters.size() * sizeof(can_filter))) < 0) {
    return fail("CAN_RAW_FILTER");
  }
  const can_err_mask_t error_mask =
      CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_RESTARTED | CAN_ERR_TX_TIMEOUT;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof error_mask) < 0) {
    return fail("CAN_RAW_ERR_FILTER");
  }
  const int own = config.receive_own ? 1 : 0;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) < 0) {
    return fail("CAN_RAW_RECV_OWN_MSGS");
  }
  const int on = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) < 0) return fail("SO_TIMESTAMP");
  if (config.receive_buffer_bytes > 0) {
    // A burst of frames waits here while the application is busy; FORCE passes rmem_max
    // when the daemon may (CAP_NET_ADMIN), plain SO_RCVBUF otherwise.
    const int bytes = config.receive_buffer_bytes;
    if (::setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof bytes) < 0 &&
        ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes) < 0) {
      return fail("SO_RCVBUF");
    }
  }
  // Not essential: the kernel's count of frames dropped for this socket, when it has one.
  (void)::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);

  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = index;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) < 0) {
    return fail(("bind to " + config.interface).c_str());
  }
  const std::size_t capacity = config.queue_capacity == 0 ? 1 : config.queue_capacity;
  return std::unique_ptr<SocketCanLink>(new SocketCanLink(fd, capacity, fd_enabled));
}

SocketCanLink::~SocketCanLink() { ::close(fd_); }

SocketCanLink::Write SocketCanLink::write_frame(const CanFrame& frame) {
  can_frame out{};
  out.can_id = frame.id & CAN_SFF_MASK;
  out.len = frame.length > 8 ? 8 : frame.length;
  std::memcpy(out.data, frame.data, out.len);
  for (;;) {
    const ssize_t n = ::write(fd_, &out, sizeof out);
    if (n == static_cast<ssize_t>(sizeof out)) return Write::kDone;
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) return Write::kBusy;
    if (n < 0 && errno == ENETDOWN) ++counters_.link_down;
    return Write::kFailed;
  }
}

CanSend SocketCanLink::send(const CanFrame& frame) {
  // Frames already waiting go first, so the bus sees them in the order they were sent.
  if (!queue_.empty()) flush();
  if (queue_.empty()) {
    switch (write_frame(frame)) {
      case Write::kDone: return CanSend::kSent;
      case Write::kFailed: ++errors_.dropped; return CanSend::kDropped;
      case Write::kBusy: break;
    }
  }
  if (queue_.size() >= queue_capacity_) {
    ++errors_.dropped;
    return CanSend::kDropped;
  }
  queue_.push_back(frame);
  ++errors_.retried;
  return CanSend::kQueued;
}

void SocketCanLink::flush() {
  while (!queue_.empty()) {
    const Write result = write_frame(queue_.front());
    if (result == Write::kBusy) return;  // still no room: try again next loop
    if (result == Write::kFailed) ++errors_.dropped;
    queue_.pop_front();
  }
}

void SocketCanLink::handle_error_frame(std::uint32_t can_id, const std::uint8_t* data) {
  ++counters_.error_frames;
  if (can_id & CAN_ERR_BUSOFF) {
    ++errors_.bus_off;
    state_ = BusState::kBusOff;
  }
  if (can_id & (CAN_ERR_CRTL | CAN_ERR_TX_TIMEOUT)) {
    ++errors_.controller;
    const std::uint8_t controller = data[1];
    if (controller & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
      state_ = BusState::kPassive;
    } else if (controller & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) {
      state_ = BusState::kWarning;
    } else if (controller & CAN_ERR_CRTL_ACTIVE) {
      state_ = BusState::kActive;
    }
  }
  if (can_id & CAN_ERR_RESTARTED) {
    ++errors_.restarted;
    state_ = BusState::kActive;
  }
}

bool SocketCanLink::receive(CanFrame& out) {
  for (;;) {
    canfd_frame in{};
    iovec vector{&in, sizeof in};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr message{};
    message.msg_iov = &vector;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &message, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == ENETDOWN) ++counters_.link_down;  // the socket stays bound: it resumes on up
      return false;
    }
    std::uint64_t timestamp_us = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMP) {
        timeval tv{};
        std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
        timestamp_us = static_cast<std::uint64_t>(tv.tv_sec) * 1000000u +
                       static_cast<std::uint64_t>(tv.tv_usec);
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t dropped = 0;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
        if (dropped != last_drop_count_) {
          counters_.lost_in_kernel += dropped - last_drop_count_;
          last_drop_count_ = dropped;
        }
      }
    }
    if (in.can_id & CAN_ERR_FLAG) {
      handle_error_frame(in.can_id, in.data);
      continue;
    }
    const bool classic = n == static_cast<ssize_t>(CAN_MTU);
    const bool small_fd = n == static_cast<ssize_t>(CANFD_MTU) && in.len <= 8;
    if ((!classic && !small_fd) || (in.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) || in.len > 8) {
      ++errors_.malformed;
      continue;
    }
    out = CanFrame{};
    out.id = in.can_id & CAN_SFF_MASK;
    out.length = in.len;
    std::memcpy(out.data, in.data, in.len);
    out.timestamp_us = timestamp_us;
    return true;
  }
}

}  // namespace psocal::hal
