#include "core/drive/can/sim/sim_bus.hpp"

#include <chrono>

namespace mecanumd::can::sim {

SimBus::~SimBus() { StopThread(); }

SimNode& SimBus::Add(std::unique_ptr<SimNode> node) {
  std::lock_guard lock(mutex_);
  nodes_.push_back(std::move(node));
  return *nodes_.back();
}

void SimBus::Process(double now_s) {
  std::lock_guard lock(mutex_);
  ProcessLocked(now_s);
}

void SimBus::ProcessLocked(double now_s) {
  now_s_ = now_s;
  out_.clear();
  Frame f{};
  while (!paused && socket_.TryReceive(f) == ReceiveResult::kFrame) {
    received_.push_back({now_s, f});
    for (auto& node : nodes_) node->OnFrame(f, now_s, out_);
  }
  for (auto& node : nodes_) node->Step(now_s, out_);
  for (const Frame& o : out_) {
    if (socket_.TrySend(o) != SendResult::kOk) ++send_failures;
  }
}

void SimBus::RunThread(double period_s) {
  StopThread();
  running_ = true;
  thread_ = std::thread([this, period_s] {
    const auto origin = std::chrono::steady_clock::now();
    const auto period = std::chrono::duration<double>(period_s);
    auto next = origin;
    while (running_.load()) {
      const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - origin).count();
      Process(now);
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      // Wake early for a frame: replies go out at once, as a drive's would.
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(next - std::chrono::steady_clock::now());
      if (left.count() > 0) socket_.WaitReadable(static_cast<int>(left.count()));
      if (std::chrono::steady_clock::now() < next) {
        const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - origin).count();
        Process(t);
        std::this_thread::sleep_until(next);
      }
    }
  });
}

void SimBus::StopThread() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

void SimBus::With(const std::function<void(SimBus&)>& fn) {
  std::lock_guard lock(mutex_);
  fn(*this);
}

void SimBus::Inject(const Frame& f) {
  std::lock_guard lock(mutex_);
  if (socket_.TrySend(f) != SendResult::kOk) ++send_failures;
}

}  // namespace mecanumd::can::sim
