#include "core/drive/can/can_socket.hpp"

#include <fcntl.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#ifndef AF_CAN
#define AF_CAN 29
#endif
#ifndef PF_CAN
#define PF_CAN AF_CAN
#endif

namespace mecanumd::can {
namespace {

std::string Errno(int e) { return std::string(std::strerror(e)) + " (errno " + std::to_string(e) + ")"; }

void MakeNonBlocking(int fd) {
  const int flags = fcntl(fd, F_GETFL, 0);
  if (flags < 0 || fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) {
    const int e = errno;
    throw std::runtime_error("CAN socket: cannot make the descriptor non-blocking: " + Errno(e));
  }
}

}  // namespace

std::uint32_t DefaultErrorMask() {
  return CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_ACK | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED;
}

CanSocket::CanSocket(int fd) : fd_(fd) {
  if (fd_ >= 0) MakeNonBlocking(fd_);
}

CanSocket::~CanSocket() { Close(); }

CanSocket& CanSocket::operator=(CanSocket&& other) noexcept {
  if (this != &other) {
    Close();
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

void CanSocket::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

CanSocket CanSocket::OpenInterface(const std::string& interface) {
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    throw std::runtime_error("CAN interface \"" + interface + "\": the name must have 1 to " +
                             std::to_string(IFNAMSIZ - 1) + " characters");
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    throw std::runtime_error("CAN interface \"" + interface + "\": socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + Errno(e) +
                             (e == EAFNOSUPPORT ? "; this kernel has no SocketCAN (modprobe can can_raw)" : ""));
  }
  CanSocket sock(fd);
  const can_err_mask_t mask = DefaultErrorMask();
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) != 0) {
    const int e = errno;
    throw std::runtime_error("CAN interface \"" + interface + "\": CAN_RAW_ERR_FILTER failed: " + Errno(e));
  }
  const unsigned index = if_nametoindex(interface.c_str());
  if (index == 0) {
    const int e = errno;
    throw std::runtime_error("CAN interface \"" + interface + "\": no such interface: " + Errno(e) +
                             " (for a virtual bus: ip link add dev " + interface + " type vcan && ip link set " +
                             interface + " up)");
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    throw std::runtime_error("CAN interface \"" + interface + "\": bind failed: " + Errno(e));
  }
  return sock;
}

CanSocket CanSocket::Adopt(int fd) {
  const std::string what = "CAN descriptor " + std::to_string(fd);
  if (fd < 0) throw std::runtime_error(what + ": must be a descriptor number >= 0");
  if (::fcntl(fd, F_GETFD) < 0) {
    const int e = errno;
    throw std::runtime_error(what + ": not open in this process: " + Errno(e) + " (the launcher must pass it without close-on-exec)");
  }
  int domain = -1;
  int type = -1;
  socklen_t len = sizeof domain;
  if (::getsockopt(fd, SOL_SOCKET, SO_DOMAIN, &domain, &len) != 0) {
    const int e = errno;
    throw std::runtime_error(what + ": not a socket: " + Errno(e));
  }
  len = sizeof type;
  if (::getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) != 0) {
    const int e = errno;
    throw std::runtime_error(what + ": SO_TYPE failed: " + Errno(e));
  }
  const bool can_raw = domain == PF_CAN && type == SOCK_RAW;
  const bool frame_pair = domain == AF_UNIX && type == SOCK_SEQPACKET;
  if (!can_raw && !frame_pair) {
    throw std::runtime_error(what + ": must be a bound PF_CAN SOCK_RAW socket or an AF_UNIX SOCK_SEQPACKET frame socket (got domain " +
                             std::to_string(domain) + ", type " + std::to_string(type) + ")");
  }
  (void)::fcntl(fd, F_SETFD, FD_CLOEXEC);
  return CanSocket(fd);
}

std::pair<CanSocket, CanSocket> CanSocket::Pair() {
  int fds[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, fds) != 0) {
    const int e = errno;
    throw std::runtime_error("socketpair(AF_UNIX, SOCK_SEQPACKET) failed: " + Errno(e));
  }
  return {CanSocket(fds[0]), CanSocket(fds[1])};
}

SendResult CanSocket::TrySend(const Frame& frame) const {
  const ssize_t n = ::send(fd_, &frame, sizeof frame, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(sizeof frame)) return SendResult::kOk;
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK)) return SendResult::kQueueFull;
  last_errno_ = n < 0 ? errno : EMSGSIZE;
  return SendResult::kError;
}

ReceiveResult CanSocket::TryReceive(Frame& frame) const {
  const ssize_t n = ::recv(fd_, &frame, sizeof frame, MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof frame)) return ReceiveResult::kFrame;
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return ReceiveResult::kEmpty;
  if (n < 0 && errno == EINTR) return ReceiveResult::kEmpty;
  last_errno_ = n < 0 ? errno : (n == 0 ? EPIPE : EMSGSIZE);  // 0: the peer closed
  return ReceiveResult::kError;
}

bool CanSocket::WaitReadable(int timeout_ms) const {
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN) != 0;
}

}  // namespace mecanumd::can
