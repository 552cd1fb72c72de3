#include "core/drive/socketcan_drive.hpp"

#include "core/drive/can/cia402_node.hpp"
#include "core/drive/can/odrive_node.hpp"

#include <linux/can/error.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace mecanumd {
namespace {

using can::NodeFault;
using can::NodePhase;

double SteadyNowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string Hex(std::uint32_t v) {
  std::ostringstream os;
  os << "0x" << std::hex << v;
  return os.str();
}

}  // namespace

SocketCanDrive::SocketCanDrive(const RobotConfig& config, can::CanSocket socket, OffLoopHooks hooks)
    : settings_(config.drive.socketcan), wheel_count_(config.wheels.size()), socket_(std::move(socket)), hooks_(std::move(hooks)) {
  if (wheel_count_ < 1 || wheel_count_ > kMaxWheels || settings_.wheels.size() != wheel_count_) {
    throw std::invalid_argument("SocketCanDrive: /drive/socketcan/wheels must list one entry per wheel (" +
                                std::to_string(wheel_count_) + ")");
  }
  const double ratio = config.loop.rate_hz / settings_.can_rate_hz;
  divider_ = static_cast<int>(std::lround(ratio));
  if (divider_ < 1 || std::abs(ratio - divider_) > 1e-9) {
    throw std::invalid_argument("SocketCanDrive: loop.rate_hz / can_rate_hz must be a whole number");
  }
  can_period_s_ = 1.0 / settings_.can_rate_hz;
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    const CanWheelSettings& w = settings_.wheels[i];
    wheel_names_.push_back(config.wheels[i].name);
    can::WheelScale scale{w.gear_ratio, w.direction, w.velocity_units_per_turn_s, w.counts_per_turn};
    can::NodeTiming timing;
    timing.can_period_s = can_period_s_;
    timing.heartbeat_period_s = settings_.heartbeat_period_s;
    timing.heartbeat_lost_periods = settings_.heartbeat_lost_periods;
    timing.stale_feedback_cycles = settings_.stale_feedback_cycles;
    timing.step_timeout_s = std::max(0.2, 5 * can_period_s_);
    // Twice the wheel's limit (plus a margin at low limits) cannot be a real measurement.
    timing.impossible_speed_rad_s = 2.0 * config.wheels[i].max_wheel_speed_rad_s + 10.0;
    const auto id = static_cast<std::uint8_t>(w.node_id);
    if (settings_.protocol == CanProtocol::kOdrive) {
      can::OdriveNodeSettings o;
      o.firmware = settings_.odrive_firmware == OdriveFirmware::k05 ? can::odrive::Firmware::k05 : can::odrive::Firmware::k06;
      o.input_mode = settings_.odrive_vel_ramp ? can::odrive::kVelRamp : can::odrive::kPassthrough;
      o.request_encoder_estimates = settings_.odrive_request_encoder;
      nodes_[i] = std::make_unique<can::OdriveNode>(id, scale, timing, o);
    } else {
      can::Cia402NodeSettings c;
      c.controller_node_id = static_cast<std::uint8_t>(settings_.controller_node_id);
      c.heartbeat_producer_ms = static_cast<std::uint16_t>(std::lround(settings_.heartbeat_period_s * 1000.0));
      c.consumer_timeout_ms = static_cast<std::uint16_t>(std::lround(settings_.drive_watchdog_s * 1000.0));
      nodes_[i] = std::make_unique<can::Cia402Node>(id, scale, timing, c);
    }
  }
  if (!hooks_.now_s) hooks_.now_s = SteadyNowS;
}

SocketCanDrive::~SocketCanDrive() = default;

double SocketCanDrive::OffLoopNow() const { return std::max(hooks_.now_s(), last_now_s_); }

void SocketCanDrive::OffLoopWait(double now_s) {
  if (hooks_.wait) return hooks_.wait(now_s);
  // Off the loop only: sleep to the next CAN period, woken by a frame.
  const double until = now_s + can_period_s_;
  for (;;) {
    const double left = until - OffLoopNow();
    if (left <= 0.0) return;
    const int ms = std::max(1, static_cast<int>(left * 1000.0));
    if (socket_.WaitReadable(ms)) Drain(OffLoopNow());
  }
}

bool SocketCanDrive::AllIn(NodePhase phase) const {
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    if (nodes_[i]->phase() != phase) return false;
  }
  return true;
}

bool SocketCanDrive::AnyFault() const {
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    if (nodes_[i]->phase() == NodePhase::kFault) return true;
  }
  return false;
}

std::string SocketCanDrive::Describe(std::size_t i) const {
  const can::CanNode& n = *nodes_[i];
  std::string s = "wheel \"" + wheel_names_[i] + "\" (node " + std::to_string(n.node_id()) + "): phase " +
                  can::NodePhaseName(n.phase());
  if (!n.heartbeat_seen()) {
    s += ", never heard from (no heartbeat)";
  } else if (settings_.protocol == CanProtocol::kOdrive) {
    s += ", last axis state " + std::to_string(n.reported_state()) + " (" + n.reported_state_name() + ")";
  } else {
    s += std::string(", last state ") + n.reported_state_name() + " (statusword " + Hex(n.reported_state()) + ")";
  }
  if (n.fault() != NodeFault::kNone) {
    s += std::string(", fault ") + can::NodeFaultName(n.fault());
    if (n.fault_code() != 0) s += " (code " + Hex(n.fault_code()) + ")";
  }
  return s;
}

std::size_t SocketCanDrive::FirstNotIn(can::NodePhase phase) const {
  // A faulted node is the cause (start-up stops at the first fault); the
  // others may just not have finished yet.
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    if (nodes_[i]->phase() == NodePhase::kFault) return i;
  }
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    if (nodes_[i]->phase() != phase) return i;
  }
  return 0;
}

std::string SocketCanDrive::FaultSummary() const {
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    if (nodes_[i]->fault() != NodeFault::kNone) return Describe(i);
  }
  return "";
}

bool SocketCanDrive::RunOffLoopUntil(const std::function<bool()>& done, double timeout_s, bool stop_on_fault) {
  const double start = OffLoopNow();
  for (;;) {
    const double now = OffLoopNow();
    Drain(now);
    if (done()) return true;
    if (stop_on_fault && AnyFault()) return false;
    if (now - start >= timeout_s) return false;
    RunCanCycle(now, nullptr);
    OffLoopWait(now);
  }
}

void SocketCanDrive::Configure() {
  if (!socket_.is_open()) socket_ = can::CanSocket::OpenInterface(settings_.interface);
  const double now = OffLoopNow();
  for (std::size_t i = 0; i < wheel_count_; ++i) nodes_[i]->BeginConfigure(now);
  const bool ok = RunOffLoopUntil([this] { return AllIn(NodePhase::kDisabled); }, settings_.startup_timeout_s, true);
  if (ok) {
    lifecycle_.store(DriveLifecycle::kInactive, std::memory_order_release);
    return;
  }
  throw std::runtime_error("SocketCAN (" + settings_.interface + "): " + Describe(FirstNotIn(NodePhase::kDisabled)) +
                           "; not configured within " + std::to_string(settings_.startup_timeout_s) + " s");
}

void SocketCanDrive::Activate() {
  const double now = OffLoopNow();
  for (std::size_t i = 0; i < wheel_count_; ++i) nodes_[i]->BeginEnable(now);
  const bool ok = RunOffLoopUntil([this] { return AllIn(NodePhase::kEnabled); }, settings_.startup_timeout_s, true);
  if (ok) {
    active_ = true;
    time_base_s_ = OffLoopNow();
    last_now_s_ = time_base_s_;
    lifecycle_.store(DriveLifecycle::kActive, std::memory_order_release);
    return;
  }
  const std::string message = Describe(FirstNotIn(NodePhase::kEnabled));
  // Leave nothing powered: disable the drives that did come up.
  const double t = OffLoopNow();
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    if (nodes_[i]->phase() == NodePhase::kEnabled || nodes_[i]->phase() == NodePhase::kEnabling) nodes_[i]->BeginDisable(t);
  }
  (void)RunOffLoopUntil(
      [this] {
        for (std::size_t i = 0; i < wheel_count_; ++i) {
          if (nodes_[i]->phase() == NodePhase::kDisabling) return false;
        }
        return true;
      },
      0.5, false);
  throw std::runtime_error("SocketCAN (" + settings_.interface + "): " + message + "; not enabled within " +
                           std::to_string(settings_.startup_timeout_s) + " s");
}

void SocketCanDrive::BeginActivate() {
  // Loop time 0 is now; the loop's Read/Write run the enable sequence.
  time_base_s_ = OffLoopNow();
  last_now_s_ = time_base_s_;
  for (std::size_t i = 0; i < wheel_count_; ++i) nodes_[i]->BeginEnable(time_base_s_);
  activate_started_s_ = time_base_s_;
  activating_ = true;
  active_ = true;
  lifecycle_.store(DriveLifecycle::kActivating, std::memory_order_release);
}

void SocketCanDrive::ReadBusCounters(DriveBusCounters& out) const {
  out.present = true;
  out.tx_frames = counters_.tx_frames.load(std::memory_order_relaxed);
  out.rx_frames = counters_.rx_frames.load(std::memory_order_relaxed);
  out.tx_queue_full = counters_.tx_queue_full.load(std::memory_order_relaxed);
  out.tx_errors = counters_.tx_errors.load(std::memory_order_relaxed);
  out.rx_errors = counters_.rx_errors.load(std::memory_order_relaxed);
  out.error_frames = counters_.error_frames.load(std::memory_order_relaxed);
  out.bus_off = counters_.bus_off.load(std::memory_order_relaxed);
  out.bus_cycles = counters_.can_cycles.load(std::memory_order_relaxed);
  for (std::size_t i = 0; i < kMaxWheels; ++i) out.heartbeat_timeouts[i] = i < wheel_count_ ? nodes_[i]->heartbeat_timeouts() : 0;
}

bool SocketCanDrive::SendFrame(const can::Frame& f) {
  switch (socket_.TrySend(f)) {
    case can::SendResult::kOk:
      counters_.tx_frames.fetch_add(1, std::memory_order_relaxed);
      return true;
    case can::SendResult::kQueueFull:
      counters_.tx_queue_full.fetch_add(1, std::memory_order_relaxed);
      return false;
    case can::SendResult::kError:
      counters_.tx_errors.fetch_add(1, std::memory_order_relaxed);
      return false;
  }
  return false;
}

void SocketCanDrive::RunCanCycle(double now_s, const double* command_rad_s) {
  counters_.can_cycles.fetch_add(1, std::memory_order_relaxed);
  cycle_tx_failed_ = false;
  // Any faulty wheel stops every wheel, whatever the loop asks, from this cycle on.
  const bool zero_all = AnyFault() || command_rad_s == nullptr;
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    can::NodeFrames frames;
    nodes_[i]->Tick(now_s, zero_all ? 0.0 : command_rad_s[i], frames);
    for (std::size_t k = 0; k < frames.size; ++k) cycle_tx_failed_ = !SendFrame(frames.frames[k]) || cycle_tx_failed_;
  }
  if (settings_.protocol == CanProtocol::kCia402) {
    cycle_tx_failed_ = !SendFrame(can::cia402::Sync()) || cycle_tx_failed_;
    if (now_s >= next_controller_heartbeat_s_) {
      next_controller_heartbeat_s_ = now_s + settings_.controller_heartbeat_s;
      cycle_tx_failed_ =
          !SendFrame(can::cia402::HeartbeatFrame(static_cast<std::uint8_t>(settings_.controller_node_id),
                                                  can::cia402::NmtState::kOperational)) ||
          cycle_tx_failed_;
    }
  }
  tx_failure_cycles_ = cycle_tx_failed_ ? tx_failure_cycles_ + 1 : 0;
  if (tx_failure_cycles_ > settings_.max_tx_failure_cycles) ForceAll(NodeFault::kTxFailed, now_s);
}

void SocketCanDrive::ForceAll(NodeFault fault, double now_s) {
  for (std::size_t i = 0; i < wheel_count_; ++i) nodes_[i]->ForceFault(fault, now_s);
}

void SocketCanDrive::HandleErrorFrame(const can::Frame& f, double now_s) {
  counters_.error_frames.fetch_add(1, std::memory_order_relaxed);
  const std::uint32_t cls = f.can_id & CAN_ERR_MASK;
  if ((cls & CAN_ERR_BUSOFF) != 0) {
    counters_.bus_off.fetch_add(1, std::memory_order_relaxed);
    ForceAll(NodeFault::kBusOff, now_s);
    return;
  }
  const bool passive = (cls & CAN_ERR_CRTL) != 0 && (f.data[1] & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
  if ((cls & (CAN_ERR_ACK | CAN_ERR_TX_TIMEOUT)) != 0 || passive) ForceAll(NodeFault::kBusError, now_s);
  // Warnings, overflows, lost arbitration and "restarted" are counted only.
}

void SocketCanDrive::Drain(double now_s) {
  can::Frame f{};
  // Bounded: a babbling bus cannot keep the loop here.
  for (int n = 0; n < 256; ++n) {
    const can::ReceiveResult r = socket_.TryReceive(f);
    if (r == can::ReceiveResult::kEmpty) return;
    if (r == can::ReceiveResult::kError) {
      counters_.rx_errors.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    counters_.rx_frames.fetch_add(1, std::memory_order_relaxed);
    if (can::IsError(f)) {
      HandleErrorFrame(f, now_s);
      continue;
    }
    if (!can::IsStandardData(f)) continue;
    for (std::size_t i = 0; i < wheel_count_; ++i) nodes_[i]->OnFrame(f, now_s);
  }
}

void SocketCanDrive::CheckTimeouts(double now_s) {
  for (std::size_t i = 0; i < wheel_count_; ++i) nodes_[i]->CheckTimeouts(now_s);
}

DriveStatus SocketCanDrive::Read(DriveFeedback& feedback, double time_s, double /*period_s*/) {
  feedback.wheel_count = static_cast<std::uint8_t>(wheel_count_);
  if (!active_) {
    FillInactive(feedback);
    return DriveStatus::kInactive;
  }
  const double now = NodeTime(time_s);
  last_now_s_ = now;
  ++loop_cycle_;
  Drain(now);
  CheckTimeouts(now);  // found here, reported in this cycle's feedback
  if (activating_) {
    // The non-blocking activation: done when every node is enabled, failed
    // at the first fault or at the timeout (reported as this cycle's fault).
    if (AllIn(NodePhase::kEnabled)) {
      activating_ = false;
    } else if (!AnyFault() && now - activate_started_s_ > settings_.startup_timeout_s) {
      for (std::size_t i = 0; i < wheel_count_; ++i) {
        if (nodes_[i]->phase() != NodePhase::kEnabled) nodes_[i]->ForceFault(NodeFault::kEnableTimeout, now);
      }
    }
    if (AnyFault()) activating_ = false;
    if (activating_) {
      lifecycle_.store(DriveLifecycle::kActivating, std::memory_order_release);
      FillInactive(feedback);
      return DriveStatus::kInactive;
    }
  }
  if (reset_pending_.load(std::memory_order_relaxed)) {
    bool enabling = false;
    for (std::size_t i = 0; i < wheel_count_; ++i) {
      const NodePhase p = nodes_[i]->phase();
      enabling = enabling || p == NodePhase::kEnabling || p == NodePhase::kConfiguring;  // configuring: re-setup after a reboot
    }
    if (enabling && now - reset_started_s_ > settings_.reset_timeout_s) {
      for (std::size_t i = 0; i < wheel_count_; ++i) {
        const NodePhase p = nodes_[i]->phase();
        if (p == NodePhase::kEnabling || p == NodePhase::kConfiguring) nodes_[i]->ForceFault(NodeFault::kEnableTimeout, now);
      }
      enabling = false;
    }
    if (!enabling) reset_pending_.store(false, std::memory_order_release);  // completed or failed
  }
  bool fault = false;
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    const can::CanNode& n = *nodes_[i];
    feedback.speed_rad_s[i] = n.speed_rad_s();
    feedback.position_rad[i] = n.position_rad();
    DriveFault f = can::ToDriveFault(n.fault());
    if (f == DriveFault::kNone && n.phase() != NodePhase::kEnabled) f = reset_fault_[i] != DriveFault::kNone ? reset_fault_[i] : DriveFault::kCommTimeout;
    if (f == DriveFault::kNone) reset_fault_[i] = DriveFault::kNone;
    feedback.fault[i] = f;
    feedback.fault_detail[i] = n.fault() != NodeFault::kNone ? can::NodeFaultName(n.fault())
                               : f != DriveFault::kNone       ? "reset_pending"
                                                              : nullptr;
    fault = fault || f != DriveFault::kNone;
  }
  for (std::size_t i = wheel_count_; i < kMaxWheels; ++i) {
    feedback.speed_rad_s[i] = 0.0;
    feedback.position_rad[i] = 0.0;
    feedback.fault[i] = DriveFault::kNone;
    feedback.fault_detail[i] = nullptr;
  }
  lifecycle_.store(reset_pending_.load(std::memory_order_relaxed) ? DriveLifecycle::kResetting
                   : fault                                        ? DriveLifecycle::kError
                                                                  : DriveLifecycle::kActive,
                   std::memory_order_release);
  return fault ? DriveStatus::kFault : DriveStatus::kOk;
}

void SocketCanDrive::FillInactive(DriveFeedback& feedback) const {
  for (std::size_t i = 0; i < kMaxWheels; ++i) {
    feedback.speed_rad_s[i] = i < wheel_count_ ? nodes_[i]->speed_rad_s() : 0.0;
    feedback.position_rad[i] = i < wheel_count_ ? nodes_[i]->position_rad() : 0.0;
    feedback.fault[i] = DriveFault::kNone;
    feedback.fault_detail[i] = nullptr;
  }
}

DriveStatus SocketCanDrive::Write(const WheelVector& command_rad_s, double time_s, double /*period_s*/) {
  if (!active_) return DriveStatus::kInactive;
  const auto n = std::min<std::size_t>(wheel_count_, static_cast<std::size_t>(command_rad_s.size()));
  bool changed = false;
  for (std::size_t i = 0; i < n; ++i) {
    const double v = command_rad_s[static_cast<Eigen::Index>(i)];
    changed = changed || v != command_rad_s_[i];
    command_rad_s_[i] = std::isfinite(v) ? v : 0.0;
  }
  // One CAN cycle per `divider` loop cycles (counted by Read); a second Write
  // in the same loop cycle (the loop zeroing at once on a fault) is sent only
  // if it changes the command.
  const bool can_cycle = (loop_cycle_ % static_cast<std::uint64_t>(divider_)) == 1 % static_cast<std::uint64_t>(divider_);
  if (can_cycle && (sent_cycle_ != loop_cycle_ || changed)) {
    sent_cycle_ = loop_cycle_;
    RunCanCycle(NodeTime(time_s), command_rad_s_.data());
  }
  if (AnyFault()) return DriveStatus::kFault;
  return activating_ ? DriveStatus::kInactive : DriveStatus::kOk;
}

bool SocketCanDrive::ClearFaults() {
  if (!AnyFault()) return !reset_pending_.load(std::memory_order_relaxed) && AllIn(NodePhase::kEnabled);
  const double now = last_now_s_;
  for (std::size_t i = 0; i < wheel_count_; ++i) {
    if (nodes_[i]->phase() == NodePhase::kFault) {
      reset_fault_[i] = can::ToDriveFault(nodes_[i]->fault());
      nodes_[i]->BeginReset(now);
    }
  }
  tx_failure_cycles_ = 0;
  reset_started_s_ = now;
  reset_pending_.store(true, std::memory_order_release);
  lifecycle_.store(DriveLifecycle::kResetting, std::memory_order_release);
  return false;
}

bool SocketCanDrive::Deactivate(std::chrono::milliseconds timeout) {
  if (!active_ && AllIn(NodePhase::kOff)) return true;
  active_ = false;
  activating_ = false;
  const double timeout_s = std::chrono::duration<double>(timeout).count();
  // 1. Zero (RunCanCycle with no command sends zero) until standstill.
  (void)RunOffLoopUntil(
      [this] {
        for (std::size_t i = 0; i < wheel_count_; ++i) {
          if (nodes_[i]->phase() == NodePhase::kEnabled && std::abs(nodes_[i]->speed_rad_s()) > settings_.standstill_rad_s) {
            return false;
          }
        }
        return true;
      },
      timeout_s / 2, false);
  // 2. Disable and wait for each drive to confirm.
  const double now = OffLoopNow();
  for (std::size_t i = 0; i < wheel_count_; ++i) nodes_[i]->BeginDisable(now);
  const bool confirmed = RunOffLoopUntil([this] { return AllIn(NodePhase::kDisabled); }, timeout_s / 2, false);
  if (lifecycle() != DriveLifecycle::kUnconfigured) lifecycle_.store(DriveLifecycle::kInactive, std::memory_order_release);
  return confirmed;
}

}  // namespace mecanumd
