#pragma once
// What one WebSocket client has waiting to be sent, and when it takes the next
// telemetry frame. Pure logic (no I/O, no locks): each session owns one and
// uses it only on its strand.
//
// Policy (docs/websocket.md, "Backpressure"):
//  - replies (hello, ack, error, pong) are never dropped; they are bounded by
//    count and bytes, and overflowing them closes the client (1008);
//  - telemetry is newest-wins: one slot, an unsent frame is replaced by the
//    next and counted as dropped;
//  - the frames are shared const strings, serialised once per tick for all clients.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

namespace mecanumd::server::ws {

using Frame = std::shared_ptr<const std::string>;

/// Hard caps of a client's reply queue (a client that sends requests faster
/// than it reads the answers hits them and is closed).
inline constexpr std::size_t kMaxQueuedReplies = 256;
inline constexpr std::size_t kMaxQueuedReplyBytes = 1 << 20;  // 1 MiB

class Outbox {
 public:
  enum class Push { kQueued, kOverflow };

  /// Queues a reply; kOverflow (nothing queued) past either cap.
  [[nodiscard]] Push PushReply(Frame frame);
  /// Puts the newest telemetry frame in the slot; true if it replaced an unsent one (a drop).
  bool PushTelemetry(Frame frame);
  /// The next frame to write: replies first (in order), then the telemetry slot; null when empty.
  [[nodiscard]] Frame Pop();
  /// True if the popped frame was a telemetry frame (for the sent counter).
  [[nodiscard]] bool last_pop_was_telemetry() const { return last_pop_telemetry_; }
  void DropTelemetry() { telemetry_.reset(); }

  [[nodiscard]] bool empty() const { return replies_.empty() && !telemetry_; }
  [[nodiscard]] std::size_t queued_bytes() const { return reply_bytes_ + (telemetry_ ? telemetry_->size() : 0); }

 private:
  std::deque<Frame> replies_;
  std::size_t reply_bytes_{0};
  Frame telemetry_;
  bool last_pop_telemetry_{false};
};

/// Decides, at each tick of the shared telemetry timer, whether this client
/// takes the frame, so that it averages `rate_hz` whatever the tick rate
/// (which is the highest subscribed rate, so never below this client's).
class RateSchedule {
 public:
  using Clock = std::chrono::steady_clock;

  void Start(double rate_hz);  ///< the next tick is taken
  void Stop() { rate_hz_ = 0.0; }
  [[nodiscard]] bool active() const { return rate_hz_ > 0.0; }
  [[nodiscard]] double rate_hz() const { return rate_hz_; }
  /// Called once per tick; true if this client takes the tick's frame.
  [[nodiscard]] bool Take(Clock::time_point tick);

 private:
  double rate_hz_{0.0};
  double credit_{0.0};  ///< frames owed; one is spent per frame taken
  std::optional<Clock::time_point> last_tick_;
};

}  // namespace mecanumd::server::ws
