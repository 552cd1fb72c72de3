#include "core/loop/event_logger.hpp"

#include "core/loop/names.hpp"

#include <spdlog/spdlog.h>

namespace mecanumd {

EventLogger::EventLogger(ControlLoop& loop, std::shared_ptr<spdlog::logger> logger)
    : EventLogger(loop, std::move(logger), Options{}) {}

EventLogger::EventLogger(ControlLoop& loop, std::shared_ptr<spdlog::logger> logger, Options options)
    : loop_(loop), logger_(logger ? std::move(logger) : spdlog::default_logger()), options_(options) {
  thread_ = std::thread([this] { Run(); });
}

EventLogger::~EventLogger() { Stop(); }

void EventLogger::Stop() {
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

void EventLogger::Run() {
  while (!stop_.load(std::memory_order_acquire)) {
    Drain(std::chrono::steady_clock::now());
    std::this_thread::sleep_for(options_.poll_period);
  }
  const auto now = std::chrono::steady_clock::now();
  Drain(now);
  FlushOverruns(now, true);
}

void EventLogger::Drain(std::chrono::steady_clock::time_point now) {
  while (const auto event = loop_.TryPopEvent()) {
    events_seen_.fetch_add(1, std::memory_order_relaxed);
    const LoopEvent& e = *event;
    switch (e.kind) {
      case LoopEventKind::kOverrun:
        ++pending_overruns_;
        pending_worst_late_us_ = std::max(pending_worst_late_us_, e.value);
        break;
      case LoopEventKind::kDriveFault:
        logger_->error("loop t={:.3f}s: drive fault on wheel {} ({}); wheels commanded to zero, "
                       "motion resumes after a fault clear",
                       e.time_s, static_cast<int>(e.wheel), DriveFaultName(e.fault).empty() ? std::string_view("none") : DriveFaultName(e.fault));
        break;
      case LoopEventKind::kWatchdogFired:
        logger_->warn("loop t={:.3f}s: watchdog fired (no command in time); ramping to zero", e.time_s);
        break;
      case LoopEventKind::kEStopLatched:
        logger_->warn("loop t={:.3f}s: e-stop latched", e.time_s);
        break;
      case LoopEventKind::kEStopCleared:
        logger_->info("loop t={:.3f}s: e-stop cleared; waiting for a new command", e.time_s);
        break;
      case LoopEventKind::kFaultCleared:
        logger_->info("loop t={:.3f}s: drive fault cleared", e.time_s);
        break;
      case LoopEventKind::kCommandRejected:
        logger_->warn("loop t={:.3f}s: command rejected (kind {}; e-stop, fault, shutdown or invalid)", e.time_s,
                      static_cast<int>(e.value));
        break;
      case LoopEventKind::kCommanderLost:
        logger_->warn("loop t={:.3f}s: commanding client {} disconnected; stopping", e.time_s,
                      static_cast<unsigned long long>(e.value));
        break;
      case LoopEventKind::kPlanStarted:
        logger_->info("loop t={:.3f}s: plan {} started", e.time_s, static_cast<unsigned long long>(e.value));
        break;
      case LoopEventKind::kPlanEnded: {
        const std::string_view reason = ReasonName(static_cast<Reason>(e.wheel));
        logger_->info("loop t={:.3f}s: plan {} ended ({})", e.time_s, static_cast<unsigned long long>(e.value),
                      reason.empty() ? std::string_view("replaced") : reason);
        break;
      }
    }
  }
  FlushOverruns(now, false);
  const std::uint64_t dropped = loop_.dropped_events();
  if (dropped != dropped_reported_) {
    logger_->warn("loop event ring full: {} events dropped ({} in total)", dropped - dropped_reported_, dropped);
    dropped_reported_ = dropped;
  }
}

void EventLogger::FlushOverruns(std::chrono::steady_clock::time_point now, bool force) {
  if (pending_overruns_ == 0) return;
  if (!force && now - last_overrun_log_ < options_.overrun_log_period) return;
  logger_->warn("loop overrun: {} deadline miss event(s) since the last report, worst {:.0f} us late",
                pending_overruns_, pending_worst_late_us_);
  pending_overruns_ = 0;
  pending_worst_late_us_ = 0.0;
  last_overrun_log_ = now;
}

}  // namespace mecanumd
