#pragma once
// A non-blocking file descriptor carrying struct can_frame, one frame per
// read/write, exactly as a SocketCAN CAN_RAW socket does. The real interface
// (PF_CAN, SOCK_RAW, CAN_RAW, bound by name) and, for tests and the
// simulator, one end of socketpair(AF_UNIX, SOCK_SEQPACKET) behave the same.
//
// RT rules: TrySend and TryReceive make one non-blocking syscall each and
// never retry or wait. A full TX queue (ENOBUFS from the CAN layer, EAGAIN
// from a non-blocking socket) is reported as kQueueFull and counted by the
// caller.

#include "core/drive/can/can_frame.hpp"

#include <cstdint>
#include <string>
#include <utility>

namespace mecanumd::can {

enum class SendResult : std::uint8_t { kOk, kQueueFull, kError };
enum class ReceiveResult : std::uint8_t { kFrame, kEmpty, kError };

/// Error classes the backend asks the kernel for (CAN_RAW_ERR_FILTER): bus-off,
/// controller state (warning/passive), no ACK, TX timeout, restarted. Not
/// BUSERROR, which may flood.
std::uint32_t DefaultErrorMask();

class CanSocket {
 public:
  CanSocket() = default;
  /// Takes ownership of `fd` and makes it non-blocking. Not RT.
  explicit CanSocket(int fd);
  ~CanSocket();
  CanSocket(CanSocket&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  CanSocket& operator=(CanSocket&& other) noexcept;
  CanSocket(const CanSocket&) = delete;
  CanSocket& operator=(const CanSocket&) = delete;

  /// Opens PF_CAN/SOCK_RAW/CAN_RAW, enables the error classes of
  /// DefaultErrorMask() and binds to `interface` (e.g. "can0", "vcan0").
  /// Throws std::runtime_error naming the interface and the errno text. Not RT.
  static CanSocket OpenInterface(const std::string& interface);
  /// A connected pair of frame sockets (socketpair AF_UNIX SOCK_SEQPACKET),
  /// both non-blocking. Throws std::runtime_error. Not RT.
  static std::pair<CanSocket, CanSocket> Pair();
  /// Takes over an inherited descriptor (mecanumd --can-fd): a bound
  /// PF_CAN/SOCK_RAW socket that a privileged launcher opened, or a frame
  /// socketpair end (AF_UNIX SOCK_SEQPACKET, as the end-to-end tests pass).
  /// Refuses anything else, naming the descriptor and what it is; sets
  /// close-on-exec. Throws std::runtime_error. Not RT.
  static CanSocket Adopt(int fd);

  /// RT-safe: one non-blocking write of one frame.
  [[nodiscard]] SendResult TrySend(const Frame& frame) const;
  /// RT-safe: one non-blocking read; kFrame fills `frame`.
  [[nodiscard]] ReceiveResult TryReceive(Frame& frame) const;
  /// Not RT: waits up to `timeout_ms` for a frame to read (the simulator and
  /// start-up use it; the loop never does).
  bool WaitReadable(int timeout_ms) const;

  [[nodiscard]] int fd() const { return fd_; }
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  /// The errno of the last kError (for messages off the loop).
  [[nodiscard]] int last_errno() const { return last_errno_; }
  void Close();

 private:
  int fd_{-1};
  mutable int last_errno_{0};
};

}  // namespace mecanumd::can
