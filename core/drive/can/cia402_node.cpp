#include "core/drive/can/cia402_node.hpp"

namespace mecanumd::can {

using cia402::NmtCommand;
using cia402::NmtState;
using cia402::State402;

Cia402Node::Cia402Node(std::uint8_t node_id, const WheelScale& scale, const NodeTiming& timing,
                       const Cia402NodeSettings& settings)
    : CanNode(node_id, scale, timing), settings_(settings) {
  const std::uint32_t n = node_id;
  AddSdo(0x6060, 0x00, 3, 1);  // modes of operation: profile velocity
  AddSdo(0x1017, 0x00, settings.heartbeat_producer_ms, 2);
  AddSdo(0x1016, 0x01, (static_cast<std::uint32_t>(settings.controller_node_id) << 16) | settings.consumer_timeout_ms, 4);
  AddSdo(0x6007, 0x00, 3, 2);  // abort connection option: quick stop
  MapPdo(0x1400, 0x1600, cia402::kRpdo1Base + n, {0x60400010, 0x60FF0020});  // RPDO1: controlword + target velocity
  MapPdo(0x1800, 0x1A00, cia402::kTpdo1Base + n, {0x60410010, 0x606C0020});  // TPDO1: statusword + velocity actual
  MapPdo(0x1801, 0x1A01, cia402::kTpdo2Base + n, {0x60640020});              // TPDO2: position actual
}

// CiA 301's order for (re)mapping a PDO: disable it (COB-ID bit 31), clear
// its mapping, write the entries, set their count, make it synchronous (every
// SYNC), then enable it on its COB-ID.
void Cia402Node::MapPdo(std::uint16_t comm_index, std::uint16_t map_index, std::uint32_t cob_id,
                        std::initializer_list<std::uint32_t> entries) {
  AddSdo(comm_index, 0x01, 0x80000000U | cob_id, 4);
  AddSdo(map_index, 0x00, 0, 1);
  std::uint8_t sub = 0;
  for (const std::uint32_t entry : entries) AddSdo(map_index, ++sub, entry, 4);
  AddSdo(map_index, 0x00, sub, 1);
  AddSdo(comm_index, 0x02, 1, 1);
  AddSdo(comm_index, 0x01, cob_id, 4);
}

void Cia402Node::AddSdo(std::uint16_t index, std::uint8_t subindex, std::uint32_t value, std::uint8_t size) {
  if (sdo_count_ < kMaxSdoSteps) sdo_[sdo_count_++] = SdoStep{index, subindex, value, size};
}

const char* Cia402Node::reported_state_name() const {
  if (!have_statusword_) return "no_statusword";
  return cia402::State402Name(state());
}

void Cia402Node::OnBeginConfigure(double) {
  sent_preop_ = false;
  sdo_next_ = 0;
  sdo_waiting_ = false;
  sent_start_ = false;
}

void Cia402Node::OnBeginEnable(double now_s) { enable_began_s_ = now_s; }

void Cia402Node::OnBeginDisable(double) { sent_preop_on_disable_ = false; }

void Cia402Node::OnBeginReset(double now_s) {
  if (needs_setup_) {
    // The drive rebooted: its modes, heartbeat consumer and PDO mapping are
    // the defaults again. Configure it as at start-up, then enable.
    SetPhase(NodePhase::kConfiguring, now_s);
    OnBeginConfigure(now_s);
    enable_after_setup_ = true;
    have_statusword_ = false;
    return;
  }
  enable_began_s_ = now_s;
  // The next statusword decides; an old "enabled" must not complete the reset.
  have_statusword_ = false;
  sent_start_ = false;
}

void Cia402Node::OnFrame(const Frame& f, double now_s) {
  if (!IsStandardData(f)) return;
  if (const auto hb = cia402::DecodeHeartbeat(f, node_id_)) {
    NoteHeartbeat(now_s);
    nmt_state_ = *hb;
    const NodePhase p = phase();
    if (nmt_state_ == NmtState::kBootUp && p != NodePhase::kOff && p != NodePhase::kConfiguring) {
      needs_setup_ = true;
      Fault(NodeFault::kRebooted, now_s);
    } else if (nmt_state_ == NmtState::kPreOperational && (p == NodePhase::kEnabled || p == NodePhase::kFault)) {
      // Pre-operational under us (a reboot whose boot-up message was lost,
      // or an NMT master elsewhere): configure again before enabling.
      needs_setup_ = true;
      Fault(NodeFault::kLeftOperational, now_s, static_cast<std::uint32_t>(nmt_state_));
    } else if (p == NodePhase::kEnabled && nmt_state_ != NmtState::kOperational) {
      Fault(NodeFault::kLeftOperational, now_s, static_cast<std::uint32_t>(nmt_state_));
    }
    return;
  }
  if (const auto t = cia402::DecodeTpdo1(f, node_id_)) {
    statusword_ = t->statusword;
    have_statusword_ = true;
    NoteSpeed(scale_.DeviceVelocityToWheelRadS(t->velocity), now_s);
    const State402 s = state();
    if (phase() == NodePhase::kEnabled && s != State402::kOperationEnabled) {
      Fault(NodeFault::kDriveError, now_s, statusword_);
    } else if (phase() == NodePhase::kEnabling && s == State402::kOperationEnabled &&
               nmt_state_ == NmtState::kOperational && HeartbeatSince(enable_began_s_)) {
      SetPhase(NodePhase::kEnabled, now_s);
    }
    return;
  }
  if (const auto p = cia402::DecodeTpdo2(f, node_id_)) {
    // Wrap-safe: the i32 counter may roll over; the difference is exact.
    if (have_position_) {
      const auto delta = static_cast<std::int32_t>(static_cast<std::uint32_t>(*p) - static_cast<std::uint32_t>(last_position_));
      NotePosition(scale_.DeviceCountsToWheelRad(delta), now_s);
    } else {
      StartPosition(scale_.DeviceCountsToWheelRad(*p));
    }
    last_position_ = *p;
    have_position_ = true;
    return;
  }
  if (const auto e = cia402::DecodeEmcy(f, node_id_)) {
    if (e->error_code != 0 && phase() != NodePhase::kOff && phase() != NodePhase::kDisabled) {
      Fault(NodeFault::kEmcy, now_s, e->error_code);
    }
    return;
  }
  if (const auto r = cia402::DecodeSdoReply(f, node_id_)) {
    if (phase() != NodePhase::kConfiguring || !sdo_waiting_ || sdo_next_ >= sdo_count_) return;
    const SdoStep& step = sdo_[sdo_next_];
    if (r->index != step.index || r->subindex != step.subindex) return;
    if (!r->ok) {
      Fault(NodeFault::kConfigRefused, now_s, (static_cast<std::uint32_t>(step.index) << 8) | step.subindex);
      return;
    }
    sdo_waiting_ = false;
    ++sdo_next_;
  }
}

void Cia402Node::TickPhase(double now_s, double command_rad_s, NodeFrames& out) {
  switch (phase()) {
    case NodePhase::kOff:
    case NodePhase::kDisabled: return;
    case NodePhase::kConfiguring:
      if (!sent_preop_) {
        out.Push(cia402::Nmt(NmtCommand::kEnterPreOperational, node_id_));
        sent_preop_ = true;
        return;
      }
      if (sdo_next_ < sdo_count_) {
        if (sdo_waiting_) {
          if (now_s - sdo_sent_s_ > timing_.step_timeout_s) {
            const SdoStep& step = sdo_[sdo_next_];
            Fault(NodeFault::kConfigTimeout, now_s, (static_cast<std::uint32_t>(step.index) << 8) | step.subindex);
          }
          return;
        }
        const SdoStep& step = sdo_[sdo_next_];
        out.Push(cia402::SdoWrite(node_id_, step.index, step.subindex, step.value, step.size_bytes));
        sdo_waiting_ = true;
        sdo_sent_s_ = now_s;
        return;
      }
      if (!sent_start_) {
        out.Push(cia402::Nmt(NmtCommand::kStart, node_id_));
        sent_start_ = true;
        start_sent_s_ = now_s;
        return;
      }
      if (nmt_state_ == NmtState::kOperational && HeartbeatSince(start_sent_s_)) {
        needs_setup_ = false;
        if (enable_after_setup_) {
          enable_after_setup_ = false;
          SetPhase(NodePhase::kEnabling, now_s);
          OnBeginEnable(now_s);
          sent_start_ = true;  // just started
        } else {
          SetPhase(NodePhase::kDisabled, now_s);
        }
      }
      return;
    case NodePhase::kEnabling: {
      if (nmt_state_ != NmtState::kOperational && !sent_start_) {
        out.Push(cia402::Nmt(NmtCommand::kStart, node_id_));  // e.g. after a heartbeat loss
        sent_start_ = true;
      }
      std::uint16_t cw = cia402::kCwShutdown;
      if (have_statusword_) {
        const State402 s = state();
        cw = s == State402::kFault ? ((last_controlword_ & cia402::kCwFaultReset) != 0 ? cia402::kCwDisableVoltage
                                                                                       : cia402::kCwFaultReset)
                                   : cia402::NextControlwordForEnabling(s);
      }
      // Before the first statusword after a reset: a clean edge for bit 7.
      if (!have_statusword_ && last_controlword_ == cia402::kCwFaultReset) cw = cia402::kCwDisableVoltage;
      last_controlword_ = cw;
      out.Push(cia402::Rpdo1(node_id_, cw, 0));
      return;
    }
    case NodePhase::kEnabled:
      last_controlword_ = cia402::kCwEnableOperation;
      out.Push(cia402::Rpdo1(node_id_, cia402::kCwEnableOperation, scale_.WheelRadSToDeviceVelocity(command_rad_s)));
      return;
    case NodePhase::kDisabling: {
      const State402 s = state();
      if (s == State402::kReadyToSwitchOn || s == State402::kSwitchOnDisabled || s == State402::kFault) {
        if (!sent_preop_on_disable_) {
          out.Push(cia402::Nmt(NmtCommand::kEnterPreOperational, node_id_));
          sent_preop_on_disable_ = true;
        }
        SetPhase(NodePhase::kDisabled, now_s);
        return;
      }
      last_controlword_ = cia402::kCwShutdown;
      out.Push(cia402::Rpdo1(node_id_, cia402::kCwShutdown, 0));
      return;
    }
    case NodePhase::kFault:
      // Target zero with the drive still enabled if it is (stale feedback,
      // bus error): it decelerates instead of coasting.
      out.Push(cia402::Rpdo1(node_id_, last_controlword_ == cia402::kCwEnableOperation ? cia402::kCwEnableOperation
                                                                                           : cia402::kCwShutdown,
                             0));
      return;
  }
}

}  // namespace mecanumd::can
