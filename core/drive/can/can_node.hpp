#pragma once
// The host's view of one drive node on the bus: its lifecycle phase, its
// latched fault and its feedback, advanced only by received frames
// (OnFrame) and by one Tick per CAN cycle that queues this cycle's frames.
// Pure and RT-safe (no allocation, no I/O, no clock: time comes in as now_s).
// OdriveNode and Cia402Node implement the two protocols.

#include "core/drive/can/can_frame.hpp"
#include "core/drive/can/wheel_scale.hpp"
#include "core/drive/drive.hpp"

#include <cmath>
#include <cstdint>

namespace mecanumd::can {

enum class NodePhase : std::uint8_t {
  kOff,          ///< nothing sent yet
  kConfiguring,  ///< parameters (modes, PDO mapping, drive-side watchdog); no motion
  kDisabled,     ///< configured, power stage off
  kEnabling,     ///< enable sequence running (start-up or fault reset)
  kEnabled,      ///< closed loop / operation enabled: follows the command
  kDisabling,    ///< disable sequence running
  kFault,        ///< latched until a reset completes
};

enum class NodeFault : std::uint8_t {
  kNone,
  kHeartbeatLost,       ///< no heartbeat for heartbeat_lost_periods periods
  kDriveError,          ///< the drive reports an error (axis error, statusword fault)
  kEmcy,                ///< CiA 301 emergency message
  kStaleFeedback,       ///< no velocity/position feedback for stale_feedback_cycles CAN cycles
  kImpossibleFeedback,  ///< non-finite or far beyond the wheel's limit
  kEnableTimeout,       ///< the enable sequence did not finish in time
  kEnableRefused,       ///< the drive answered the enable request with an error
  kConfigRefused,       ///< an SDO write was aborted by the drive
  kConfigTimeout,       ///< no reply to a configuration step
  kLeftOperational,     ///< NMT state or axis state changed under us
  kBusOff,              ///< the CAN controller went bus-off
  kBusError,            ///< error frames: no ACK, TX timeout, error passive
  kTxFailed,            ///< frames could not be queued for too many consecutive CAN cycles
  kRebooted,            ///< the drive sent its boot-up message: its configuration is gone
};

[[nodiscard]] const char* NodeFaultName(NodeFault f);
[[nodiscard]] const char* NodePhaseName(NodePhase p);
/// The coarse fault the loop and the API know.
[[nodiscard]] DriveFault ToDriveFault(NodeFault f);

struct NodeTiming {
  double can_period_s{0.01};
  double heartbeat_period_s{0.1};   ///< the drive's heartbeat producer period
  int heartbeat_lost_periods{3};
  int stale_feedback_cycles{3};
  double step_timeout_s{0.2};       ///< one configuration step (SDO reply)
  double impossible_speed_rad_s{1e3};  ///< |wheel speed| beyond this is impossible feedback
};

/// Enough for one node's frames in one CAN cycle.
inline constexpr std::size_t kMaxFramesPerNode = 4;
using NodeFrames = FrameList<kMaxFramesPerNode>;

class CanNode {
 public:
  CanNode(std::uint8_t node_id, const WheelScale& scale, const NodeTiming& timing)
      : node_id_(node_id), scale_(scale), timing_(timing) {}
  virtual ~CanNode() = default;
  CanNode(const CanNode&) = delete;
  CanNode& operator=(const CanNode&) = delete;

  /// Every received standard data frame; the node ignores frames not its own.
  virtual void OnFrame(const Frame& f, double now_s) = 0;
  /// Once per CAN cycle: checks timeouts and queues this cycle's frames.
  /// `command_rad_s` is the wheel speed to follow when enabled.
  void Tick(double now_s, double command_rad_s, NodeFrames& out);

  void BeginConfigure(double now_s);
  void BeginEnable(double now_s);
  void BeginDisable(double now_s);
  /// From kFault: clears the drive's error and re-runs the enable sequence.
  /// Completes (kEnabled) only after a heartbeat received after this call.
  void BeginReset(double now_s);
  /// A fault found outside the node (bus-off, TX failures, a timeout).
  void ForceFault(NodeFault fault, double now_s, std::uint32_t code = 0);
  /// Heartbeat and feedback timeouts (the drive calls it after draining the
  /// received frames each loop cycle; Tick calls it too).
  void CheckTimeouts(double now_s);

  [[nodiscard]] std::uint8_t node_id() const { return node_id_; }
  [[nodiscard]] NodePhase phase() const { return phase_; }
  [[nodiscard]] NodeFault fault() const { return fault_; }
  [[nodiscard]] std::uint32_t fault_code() const { return fault_code_; }
  [[nodiscard]] double phase_since_s() const { return phase_since_s_; }
  [[nodiscard]] bool has_feedback() const { return has_feedback_; }
  [[nodiscard]] double speed_rad_s() const { return speed_rad_s_; }
  [[nodiscard]] double position_rad() const { return position_rad_; }
  [[nodiscard]] bool heartbeat_seen() const { return heard_; }
  /// Times this node's heartbeat was declared lost since start.
  [[nodiscard]] std::uint64_t heartbeat_timeouts() const { return heartbeat_timeouts_; }
  /// The protocol's own state as last reported (ODrive axis state; CiA 402
  /// statusword) and its name, for start-up messages and the logs.
  [[nodiscard]] virtual std::uint32_t reported_state() const = 0;
  [[nodiscard]] virtual const char* reported_state_name() const = 0;

 protected:
  virtual void TickPhase(double now_s, double command_rad_s, NodeFrames& out) = 0;
  virtual void OnBeginConfigure(double /*now_s*/) {}
  virtual void OnBeginEnable(double /*now_s*/) {}
  virtual void OnBeginDisable(double /*now_s*/) {}
  virtual void OnBeginReset(double /*now_s*/) {}

  void SetPhase(NodePhase p, double now_s) {
    phase_ = p;
    phase_since_s_ = now_s;
  }
  void Fault(NodeFault f, double now_s, std::uint32_t code = 0);
  void NoteHeartbeat(double now_s) {
    last_heartbeat_s_ = now_s;
    heard_ = true;
  }
  /// A new feedback sample in motor units; position may be absent.
  void NoteSpeed(double wheel_rad_s, double now_s);
  void NotePosition(double wheel_rad_delta, double now_s);
  /// The first position sample: the wheel angle starts at the encoder's.
  void StartPosition(double wheel_rad) { position_rad_ = std::isfinite(wheel_rad) ? wheel_rad : 0.0; }
  [[nodiscard]] bool HeartbeatSince(double t) const { return last_heartbeat_s_ >= t; }

  const std::uint8_t node_id_;
  const WheelScale scale_;
  const NodeTiming timing_;
  double last_heartbeat_s_{-1.0};

 private:
  bool heard_{false};
  std::uint64_t heartbeat_timeouts_{0};
  NodePhase phase_{NodePhase::kOff};
  double phase_since_s_{0.0};
  NodeFault fault_{NodeFault::kNone};
  std::uint32_t fault_code_{0};
  bool has_feedback_{false};
  double last_feedback_s_{-1.0};
  double speed_rad_s_{0.0};
  double position_rad_{0.0};
};

}  // namespace mecanumd::can
