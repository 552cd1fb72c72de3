#pragma once
// The simulated bus end: simulated nodes behind one CanSocket (a socketpair
// end in tests, a real interface in mecanumd-cansim). Process(now) drains the
// socket, lets each node answer, advances the nodes and sends what they
// produced. Either the caller steps it (deterministic tests) or RunThread()
// does, on the steady clock. Thread-safe (one mutex; this is not the RT side).

#include "core/drive/can/can_socket.hpp"
#include "core/drive/can/sim/sim_nodes.hpp"

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace mecanumd::can::sim {

struct LoggedFrame {
  double time_s{0.0};
  Frame frame{};
};

class SimBus {
 public:
  explicit SimBus(CanSocket socket) : socket_(std::move(socket)) {}
  ~SimBus();
  SimBus(const SimBus&) = delete;
  SimBus& operator=(const SimBus&) = delete;

  /// Adds a node (before any Process). Returns it for fault injection.
  SimNode& Add(std::unique_ptr<SimNode> node);

  /// One step at time `now_s` (non-decreasing).
  void Process(double now_s);

  /// Runs Process on its own thread every `period_s` (steady clock, time 0 at the call).
  void RunThread(double period_s);
  void StopThread();

  /// Any thread: `fn` runs with the bus locked (inject faults, read node state).
  void With(const std::function<void(SimBus&)>& fn);
  /// Sends a frame from the bus side now (e.g. a CAN error frame).
  void Inject(const Frame& f);

  [[nodiscard]] SimNode& node(std::size_t i) { return *nodes_[i]; }
  [[nodiscard]] std::size_t node_count() const { return nodes_.size(); }
  /// Every frame received from the host, in order (tests read it with With()).
  [[nodiscard]] const std::vector<LoggedFrame>& received() const { return received_; }
  void ClearLog() { received_.clear(); }
  /// Stops reading from the socket (the host's TX queue fills up).
  bool paused{false};
  /// Frames the simulator could not send (its peer's queue was full).
  std::uint64_t send_failures{0};
  [[nodiscard]] double now_s() const { return now_s_; }

 private:
  void ProcessLocked(double now_s);

  CanSocket socket_;
  std::vector<std::unique_ptr<SimNode>> nodes_;
  std::vector<LoggedFrame> received_;
  Outbox out_;
  double now_s_{0.0};
  std::mutex mutex_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace mecanumd::can::sim
