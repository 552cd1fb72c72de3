#include "server/ws/ws_outbox.hpp"

#include <algorithm>
#include <utility>

namespace mecanumd::server::ws {

namespace {
// A tick arriving this late (the I/O thread stalled) does not earn more than
// this many frames: after a stall the client resumes its rate, it is not burst.
constexpr double kMaxCredit = 1.5;
constexpr double kMaxTickGap_s = 1.0;
}  // namespace

Outbox::Push Outbox::PushReply(Frame frame) {
  if (replies_.size() >= kMaxQueuedReplies || reply_bytes_ + frame->size() > kMaxQueuedReplyBytes) return Push::kOverflow;
  reply_bytes_ += frame->size();
  replies_.push_back(std::move(frame));
  return Push::kQueued;
}

bool Outbox::PushTelemetry(Frame frame) {
  const bool dropped = static_cast<bool>(telemetry_);
  telemetry_ = std::move(frame);
  return dropped;
}

Frame Outbox::Pop() {
  if (!replies_.empty()) {
    Frame f = std::move(replies_.front());
    replies_.pop_front();
    reply_bytes_ -= f->size();
    last_pop_telemetry_ = false;
    return f;
  }
  last_pop_telemetry_ = static_cast<bool>(telemetry_);
  return std::exchange(telemetry_, nullptr);
}

void RateSchedule::Start(double rate_hz) {
  rate_hz_ = rate_hz;
  credit_ = 1.0;
  last_tick_.reset();
}

bool RateSchedule::Take(Clock::time_point tick) {
  if (!active()) return false;
  double increment = 1.0;  // the first tick after Start is taken
  if (last_tick_) {
    const double gap_s = std::clamp(std::chrono::duration<double>(tick - *last_tick_).count(), 0.0, kMaxTickGap_s);
    increment = rate_hz_ * gap_s;
    credit_ = std::min(credit_ + increment, kMaxCredit);
  }
  last_tick_ = tick;
  // Half an increment of tolerance: when the tick rate equals this client's
  // rate, a tick a little early still counts, so timer jitter does not make
  // it skip one frame and take the next.
  if (credit_ >= 1.0 - 0.5 * std::min(increment, 1.0)) {
    credit_ -= 1.0;
    return true;
  }
  return false;
}

}  // namespace mecanumd::server::ws
