#pragma once
// Logs the control loop's events from a non-real-time thread. The loop only
// pushes small LoopEvent values into its SPSC ring; this thread polls the
// ring every `poll_period` and writes one spdlog line per event. Overrun
// messages are rate-limited (one line per `overrun_log_period`, saying how
// many were folded in), and events the ring had to drop are reported too.

#include "core/loop/control_loop.hpp"
#include "core/loop/telemetry.hpp"

#include <atomic>
#include <chrono>
#include <memory>
#include <string_view>
#include <thread>

namespace spdlog {
class logger;
}

namespace mecanumd {

class EventLogger {
 public:
  struct Options {
    std::chrono::milliseconds poll_period{20};
    std::chrono::milliseconds overrun_log_period{1000};
  };

  /// Starts the polling thread. `logger` null: spdlog's default logger. The
  /// loop must outlive the EventLogger; this must be the loop's only
  /// TryPopEvent caller.
  EventLogger(ControlLoop& loop, std::shared_ptr<spdlog::logger> logger = nullptr);
  EventLogger(ControlLoop& loop, std::shared_ptr<spdlog::logger> logger, Options options);
  ~EventLogger();
  EventLogger(const EventLogger&) = delete;
  EventLogger& operator=(const EventLogger&) = delete;

  /// Drains what is left, logs it and joins the thread. Idempotent.
  void Stop();

  /// Events logged (overruns folded into one line count individually).
  [[nodiscard]] std::uint64_t events_seen() const { return events_seen_.load(std::memory_order_relaxed); }

 private:
  void Run();
  void Drain(std::chrono::steady_clock::time_point now);
  void FlushOverruns(std::chrono::steady_clock::time_point now, bool force);

  ControlLoop& loop_;
  std::shared_ptr<spdlog::logger> logger_;
  Options options_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> events_seen_{0};
  // Logger thread only.
  std::uint64_t pending_overruns_{0};
  double pending_worst_late_us_{0.0};
  std::chrono::steady_clock::time_point last_overrun_log_{};
  std::uint64_t dropped_reported_{0};
  std::thread thread_;
};

}  // namespace mecanumd
