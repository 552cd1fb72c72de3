// libFuzzer target: the CAN frame decoders of both protocols (ODrive CAN
// Simple 0.5.x/0.6.x, CANopen CiA 402) and the host's node state machines
// (OdriveNode, Cia402Node) fed the frames, ticks and lifecycle steps the
// SocketCAN drive gives them, on a simulated clock.
//
// Input: one header byte, then 16-byte records (see Record below). Header:
// bits 0-1 protocol (0 ODrive 0.6, 1 ODrive 0.5, 2 CiA 402, 3 ODrive 0.6 with
// RTR encoder requests), bit 4 a mirrored motor, bit 5 a 10:1 gear.
//
// Asserts: every decoder accepts only its own standard data frame of at least
// its length, and what it decodes re-encodes to the same bytes; the node never
// reports non-finite or impossible feedback; it queues at most its per-cycle
// frame budget, every frame addressed to itself; a node not enabled is sent
// zero, an enabled one exactly its command; it becomes enabled only from
// enabling, on the protocol's confirmation (ODrive: a heartbeat in closed
// loop without error after the request; CiA 402: operation enabled, NMT
// operational, a heartbeat since the enable began), after a reset only with a
// heartbeat received after the reset; an enabled node has had valid feedback
// and a heartbeat recently (a stale node is never followed); a fault latches
// until a reset and always names its reason; feedback beyond the limit or
// non-finite while enabling or enabled faults the node.

#include "core/drive/can/cia402_node.hpp"
#include "core/drive/can/cia402_protocol.hpp"
#include "core/drive/can/odrive_node.hpp"
#include "core/drive/can/odrive_protocol.hpp"
#include "tests/fuzz/fuzz_support.hpp"

#include <algorithm>
#include <cstring>
#include <memory>

namespace {

namespace can = mecanumd::can;
namespace odrive = mecanumd::can::odrive;
namespace cia402 = mecanumd::can::cia402;
using can::Frame;
using can::NodePhase;

constexpr std::uint8_t kOdriveNode = 3;  // the node of the byte examples
constexpr std::uint8_t kCiaNode = 5;
constexpr double kImpossibleRadS = 1e3;
constexpr double kCommandLimitRadS = 100.0;  // the drive passes what the loop clamped

// One record: what happens next on the bus or to the node.
//   [0] op: 0-3 a frame arrives, 4 a CAN cycle (Tick; the command is the
//       float32 in data[0..3]), 5 a lifecycle step (data[0] % 3: enable,
//       reset, disable), 6 the drive's timeout check, 7 a fault found
//       outside the node (data[0] % 14)
//   [1] milliseconds that pass before it
//   [2..5] can_id (little-endian, flags included)  [6] len (% 9)
//   [7..14] data  [15] unused
constexpr std::size_t kRecord = 16;

Frame FrameOf(const std::uint8_t* r) {
  Frame f{};
  f.can_id = static_cast<std::uint32_t>(r[2]) | (static_cast<std::uint32_t>(r[3]) << 8) |
             (static_cast<std::uint32_t>(r[4]) << 16) | (static_cast<std::uint32_t>(r[5]) << 24);
  f.len = static_cast<std::uint8_t>(r[6] % 9);
  std::memcpy(f.data, r + 7, 8);  // bytes beyond len stay as sent: decoders must not read them
  return f;
}

bool SameBytes(const Frame& a, const Frame& b, std::size_t n) { return std::memcmp(a.data, b.data, n) == 0; }

std::string Hex(const Frame& f) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "id %08x len %u data %02x %02x %02x %02x %02x %02x %02x %02x", f.can_id, f.len, f.data[0],
                f.data[1], f.data[2], f.data[3], f.data[4], f.data[5], f.data[6], f.data[7]);
  return buf;
}

// Every decoder on any frame: accepted only when it is the decoder's own frame, and
// what it decoded re-encodes to the bytes it came from.
void CheckDecoders(const Frame& f) {
  const bool std_data = can::IsStandardData(f);
  const std::uint32_t id = can::StandardId(f);
  for (auto fw : {odrive::Firmware::k05, odrive::Firmware::k06}) {
    if (const auto hb = odrive::DecodeHeartbeat(f, fw)) {
      FUZZ_CHECK(std_data && odrive::CmdOf(id) == odrive::kHeartbeat && f.len >= 5, "odrive heartbeat accepted: " + Hex(f));
      const Frame back = odrive::EncodeHeartbeat(odrive::NodeOf(id), *hb, fw);
      FUZZ_CHECK(back.can_id == id && SameBytes(back, f, 5), "odrive heartbeat round trip: " + Hex(f));
      FUZZ_CHECK(hb->any_error() == (hb->axis_error != 0 || hb->motor_error || hb->encoder_error || hb->controller_error), "any_error");
    }
    if (const auto e = odrive::DecodeError(f, fw)) {
      FUZZ_CHECK(fw == odrive::Firmware::k06 && std_data && odrive::CmdOf(id) == odrive::kGetError && f.len >= 8, "get_error accepted: " + Hex(f));
      FUZZ_CHECK(SameBytes(odrive::EncodeError(odrive::NodeOf(id), *e), f, 8), "get_error round trip: " + Hex(f));
    }
  }
  if (const auto e = odrive::DecodeEncoderEstimates(f)) {
    FUZZ_CHECK(std_data && odrive::CmdOf(id) == odrive::kGetEncoderEstimates && f.len >= 8, "encoder estimates accepted: " + Hex(f));
    const Frame back = odrive::EncodeEncoderEstimates(odrive::NodeOf(id), *e);
    FUZZ_CHECK(back.can_id == id && SameBytes(back, f, 8), "encoder estimates round trip (NaN payloads too): " + Hex(f));
  }

  const auto node = static_cast<std::uint8_t>(id & 0x7F);
  for (std::uint8_t n : {node, kCiaNode}) {
    if (const auto r = cia402::DecodeSdoReply(f, n)) {
      FUZZ_CHECK(std_data && id == cia402::kSdoTxBase + n && f.len >= 8, "sdo reply accepted: " + Hex(f));
      if (r->ok) {
        FUZZ_CHECK(f.data[0] == 0x60 && SameBytes(cia402::SdoAck(n, r->index, r->subindex), f, 4), "sdo ack round trip: " + Hex(f));
      } else {
        FUZZ_CHECK(SameBytes(cia402::SdoAbort(n, r->index, r->subindex, r->abort_code), f, 8), "sdo abort round trip: " + Hex(f));
      }
    }
    if (const auto t = cia402::DecodeTpdo1(f, n)) {
      FUZZ_CHECK(std_data && id == cia402::kTpdo1Base + n && f.len >= 6, "tpdo1 accepted: " + Hex(f));
      FUZZ_CHECK(SameBytes(cia402::EncodeTpdo1(n, *t), f, 6), "tpdo1 round trip: " + Hex(f));
    }
    if (const auto p = cia402::DecodeTpdo2(f, n)) {
      FUZZ_CHECK(std_data && id == cia402::kTpdo2Base + n && f.len >= 4, "tpdo2 accepted: " + Hex(f));
      FUZZ_CHECK(SameBytes(cia402::EncodeTpdo2(n, *p), f, 4), "tpdo2 round trip: " + Hex(f));
    }
    if (const auto hb = cia402::DecodeHeartbeat(f, n)) {
      FUZZ_CHECK(std_data && id == cia402::kHeartbeatBase + n && f.len >= 1, "cia heartbeat accepted: " + Hex(f));
      FUZZ_CHECK(static_cast<std::uint8_t>(*hb) == (f.data[0] & 0x7F), "cia heartbeat state: " + Hex(f));
    }
    if (const auto e = cia402::DecodeEmcy(f, n)) {
      FUZZ_CHECK(n != 0 && std_data && id == cia402::kEmcyBase + n && f.len >= 3, "emcy accepted: " + Hex(f));
      FUZZ_CHECK(SameBytes(cia402::EncodeEmcy(n, *e), f, 3), "emcy round trip: " + Hex(f));
    }
    if (const auto w = cia402::DecodeSdoWrite(f, n)) {
      FUZZ_CHECK(std_data && id == cia402::kSdoRxBase + n && f.len >= 8, "sdo write accepted: " + Hex(f));
      FUZZ_CHECK(w->size_bytes >= 1 && w->size_bytes <= 4, "sdo write size");
      const Frame back = cia402::SdoWrite(n, w->index, w->subindex, w->value, w->size_bytes);
      FUZZ_CHECK(SameBytes(back, f, 4 + w->size_bytes), "sdo write round trip: " + Hex(f));
    }
  }
  // The statusword decode is total, and each named state's canonical word decodes to it.
  const std::uint16_t sw = can::GetU16(f, 0);
  const cia402::State402 s = cia402::DecodeStatusword(sw);
  if (s != cia402::State402::kUnknown) FUZZ_CHECK(cia402::DecodeStatusword(cia402::StatuswordFor(s)) == s, "statusword");
  FUZZ_CHECK(cia402::State402Name(s)[0] != '\0', "state name");
}

// What the harness saw, to judge the node by.
struct Seen {
  double last_heartbeat_s{-1.0};     // a heartbeat of our node that the decoder accepts
  std::size_t last_heartbeat_record{0};
  double last_feedback_s{-1.0};      // a valid velocity sample of our node
  bool reset_pending{false};
  std::size_t reset_record{0};
  double reset_s{0.0};
  bool ticked_in_enabling{false};    // the enable request went out
  double enable_request_s{0.0};
  double enable_began_s{0.0};
};

struct Harness {
  Harness(std::uint8_t header) {
    protocol = header & 0x3;
    scale.direction = (header & 0x10) != 0 ? -1 : 1;
    scale.gear_ratio = (header & 0x20) != 0 ? 10.0 : 1.0;
    timing.can_period_s = 0.01;
    timing.heartbeat_period_s = 0.1;
    timing.impossible_speed_rad_s = kImpossibleRadS;
    if (protocol == 2) {
      scale.velocity_units_per_turn_s = 1000.0;  // milli-turns per second
      scale.counts_per_turn = 4096.0;
      node = std::make_unique<can::Cia402Node>(kCiaNode, scale, timing, can::Cia402NodeSettings{});
    } else {
      settings.firmware = protocol == 1 ? odrive::Firmware::k05 : odrive::Firmware::k06;
      settings.request_encoder_estimates = protocol == 3;
      node = std::make_unique<can::OdriveNode>(kOdriveNode, scale, timing, settings);
    }
    node->BeginConfigure(now_s);  // the drive's first step
  }

  [[nodiscard]] bool is_odrive() const { return protocol != 2; }

  // A valid velocity sample of our node in this frame (what NoteSpeed accepts).
  [[nodiscard]] bool ValidFeedback(const Frame& f) const {
    double rad_s = 0.0;
    if (is_odrive()) {
      if (!can::IsStandardData(f) || odrive::NodeOf(can::StandardId(f)) != kOdriveNode) return false;
      const auto e = odrive::DecodeEncoderEstimates(f);
      if (!e) return false;
      rad_s = scale.MotorTurnsToWheelRad(e->vel_turns_s);
    } else {
      const auto t = cia402::DecodeTpdo1(f, kCiaNode);
      if (!t) return false;
      rad_s = scale.DeviceVelocityToWheelRadS(t->velocity);
    }
    return std::isfinite(rad_s) && std::abs(rad_s) <= kImpossibleRadS;
  }
  [[nodiscard]] bool ImpossibleFeedback(const Frame& f) const {
    if (is_odrive()) {
      if (!can::IsStandardData(f) || odrive::NodeOf(can::StandardId(f)) != kOdriveNode) return false;
      const auto e = odrive::DecodeEncoderEstimates(f);
      if (!e) return false;
      const double rad_s = scale.MotorTurnsToWheelRad(e->vel_turns_s);
      return !std::isfinite(rad_s) || std::abs(rad_s) > kImpossibleRadS;
    }
    const auto t = cia402::DecodeTpdo1(f, kCiaNode);
    return t && std::abs(scale.DeviceVelocityToWheelRadS(t->velocity)) > kImpossibleRadS;
  }
  [[nodiscard]] bool OwnHeartbeat(const Frame& f) const {
    if (is_odrive()) {
      return can::IsStandardData(f) && odrive::NodeOf(can::StandardId(f)) == kOdriveNode &&
             odrive::DecodeHeartbeat(f, settings.firmware).has_value();
    }
    return cia402::DecodeHeartbeat(f, kCiaNode).has_value();
  }

  void Deliver(const Frame& f, std::size_t record) {
    CheckDecoders(f);
    const NodePhase before = node->phase();
    const bool was_enabled_or_enabling = before == NodePhase::kEnabled || before == NodePhase::kEnabling;
    node->OnFrame(f, now_s);
    const NodePhase after = node->phase();
    if (OwnHeartbeat(f)) {
      seen.last_heartbeat_s = now_s;
      seen.last_heartbeat_record = record;
    }
    if (ValidFeedback(f)) seen.last_feedback_s = now_s;

    if (after == NodePhase::kEnabled && before != NodePhase::kEnabled) {
      FUZZ_CHECK(before == NodePhase::kEnabling, std::string("enabled from ") + can::NodePhaseName(before));
      if (is_odrive()) {
        const auto hb = odrive::DecodeHeartbeat(f, settings.firmware);
        FUZZ_CHECK(OwnHeartbeat(f) && hb && hb->axis_state == odrive::kClosedLoopControl && !hb->any_error(),
                   "odrive enabled without a clean closed-loop heartbeat: " + Hex(f));
        FUZZ_CHECK(seen.ticked_in_enabling && now_s > seen.enable_request_s, "odrive enabled before its request went out");
      } else {
        const auto t = cia402::DecodeTpdo1(f, kCiaNode);
        const auto& cia = static_cast<const can::Cia402Node&>(*node);
        FUZZ_CHECK(t && cia402::DecodeStatusword(t->statusword) == cia402::State402::kOperationEnabled,
                   "cia402 enabled without an operation-enabled statusword: " + Hex(f));
        FUZZ_CHECK(cia.nmt_state() == cia402::NmtState::kOperational, "cia402 enabled while not NMT operational");
        FUZZ_CHECK(seen.last_heartbeat_s >= seen.enable_began_s, "cia402 enabled without a heartbeat since the enable began");
      }
      if (seen.reset_pending) {
        FUZZ_CHECK(seen.last_heartbeat_s >= seen.reset_s && seen.last_heartbeat_record > seen.reset_record,
                   "a reset completed without a heartbeat received after it");
        seen.reset_pending = false;
      }
    }
    if (before == NodePhase::kFault) FUZZ_CHECK(after == NodePhase::kFault, "a frame cleared a latched fault: " + Hex(f));
    if (was_enabled_or_enabling && ImpossibleFeedback(f)) {
      FUZZ_CHECK(after == NodePhase::kFault, "impossible feedback accepted while " + std::string(can::NodePhaseName(before)) + ": " + Hex(f));
    }
    if (before == NodePhase::kEnabled && is_odrive() && OwnHeartbeat(f)) {
      const auto hb = odrive::DecodeHeartbeat(f, settings.firmware);
      if (hb->any_error() || hb->axis_state != odrive::kClosedLoopControl) FUZZ_CHECK(after == NodePhase::kFault, "odrive error heartbeat ignored");
    }
    if (before == NodePhase::kEnabled && !is_odrive()) {
      const auto e = cia402::DecodeEmcy(f, kCiaNode);
      if (e && e->error_code != 0) FUZZ_CHECK(after == NodePhase::kFault, "EMCY ignored while enabled");
    }
  }

  void Tick(float command_f32) {
    double command = std::isfinite(command_f32) ? static_cast<double>(command_f32) : 0.0;
    command = std::clamp(command, -kCommandLimitRadS, kCommandLimitRadS);
    const NodePhase before = node->phase();
    can::NodeFrames out;
    node->Tick(now_s, command, out);
    const NodePhase after = node->phase();
    if (before == NodePhase::kEnabling && after == NodePhase::kEnabling && !seen.ticked_in_enabling) {
      seen.ticked_in_enabling = true;
      seen.enable_request_s = now_s;
    }
    if (before == NodePhase::kFault) FUZZ_CHECK(after == NodePhase::kFault, "a tick cleared a latched fault");
    FUZZ_CHECK(out.size <= can::kMaxFramesPerNode, "frame budget");
    int velocity_frames = 0;
    for (std::size_t i = 0; i < out.size; ++i) {
      const Frame& f = out.frames[i];
      const std::uint32_t id = can::StandardId(f);
      FUZZ_CHECK((f.can_id & (CAN_EFF_FLAG | CAN_ERR_FLAG)) == 0 && f.len <= 8, "sent frame flags: " + Hex(f));
      if (is_odrive()) {
        FUZZ_CHECK(odrive::NodeOf(id) == kOdriveNode, "sent to another node: " + Hex(f));
        if (odrive::CmdOf(id) == odrive::kSetInputVel) {
          ++velocity_frames;
          const float vel = can::GetF32(f, 0);
          if (after == NodePhase::kEnabled) {
            const auto expected = static_cast<float>(scale.WheelRadSToMotorTurnsS(command));
            FUZZ_CHECK(std::memcmp(&vel, &expected, sizeof vel) == 0, "enabled: velocity is not the command");
          } else {
            FUZZ_CHECK(vel == 0.0F && !std::signbit(vel), std::string("not enabled (") + can::NodePhaseName(after) + ") but sent " + std::to_string(vel));
          }
        }
      } else {
        if (id == cia402::kNmtId) {
          FUZZ_CHECK(f.len == 2 && f.data[1] == kCiaNode, "NMT for another node: " + Hex(f));
        } else {
          FUZZ_CHECK((id & 0x7F) == kCiaNode, "sent to another node: " + Hex(f));
        }
        if (id == cia402::kRpdo1Base + kCiaNode) {
          ++velocity_frames;
          const std::int32_t target = can::GetI32(f, 2);
          if (after == NodePhase::kEnabled) {
            FUZZ_CHECK(target == scale.WheelRadSToDeviceVelocity(command) && can::GetU16(f, 0) == cia402::kCwEnableOperation,
                       "enabled: RPDO1 is not the command");
          } else {
            FUZZ_CHECK(target == 0, std::string("not enabled (") + can::NodePhaseName(after) + ") but target " + std::to_string(target));
          }
        }
      }
    }
    // A node that was or is enabled, or sits in a fault, gets its velocity (or
    // zero) every cycle; a fault found by this tick's configuration timeout
    // sends nothing yet (no motion was commanded).
    if (before == NodePhase::kEnabled || after == NodePhase::kEnabled || before == NodePhase::kFault) {
      FUZZ_CHECK(velocity_frames == 1, "one velocity frame per cycle, got " + std::to_string(velocity_frames));
    }
    CheckFresh("tick");
  }

  // An enabled node is never stale: valid feedback and a heartbeat recently.
  void CheckFresh(const char* where) const {
    if (node->phase() != NodePhase::kEnabled) return;
    const double stale_after_s = timing.stale_feedback_cycles * timing.can_period_s + 1e-9;
    const double lost_after_s = timing.heartbeat_lost_periods * timing.heartbeat_period_s + 1e-9;
    FUZZ_CHECK(seen.last_feedback_s >= 0.0 && now_s - seen.last_feedback_s <= stale_after_s,
               std::string(where) + ": enabled on feedback " + std::to_string(now_s - seen.last_feedback_s) + " s old");
    FUZZ_CHECK(seen.last_heartbeat_s >= 0.0 && now_s - seen.last_heartbeat_s <= lost_after_s,
               std::string(where) + ": enabled on a heartbeat " + std::to_string(now_s - seen.last_heartbeat_s) + " s old");
  }

  void CheckNode() const {
    FUZZ_CHECK(std::isfinite(node->speed_rad_s()) && std::abs(node->speed_rad_s()) <= kImpossibleRadS, "speed " + std::to_string(node->speed_rad_s()));
    FUZZ_CHECK(std::isfinite(node->position_rad()), "position");
    if (node->phase() == NodePhase::kFault) {
      FUZZ_CHECK(node->fault() != can::NodeFault::kNone && can::NodeFaultName(node->fault())[0] != '\0', "a fault without a reason");
      FUZZ_CHECK(can::ToDriveFault(node->fault()) != mecanumd::DriveFault::kNone, "a fault the loop would not see");
    } else {
      FUZZ_CHECK(node->fault() == can::NodeFault::kNone || disabled_, "a fault reason outside the fault phase");
    }
    FUZZ_CHECK(can::NodePhaseName(node->phase())[0] != '\0', "phase name");
    FUZZ_CHECK(node->reported_state_name() != nullptr && node->reported_state_name()[0] != '\0', "state name");
  }

  void Lifecycle(std::uint8_t which) {
    const NodePhase before = node->phase();
    switch (which % 3) {
      case 0:
        node->BeginEnable(now_s);
        if (before == NodePhase::kFault) {
          FUZZ_CHECK(node->phase() == NodePhase::kFault, "enable cleared a fault without a reset");
        } else {
          seen.ticked_in_enabling = false;
          seen.enable_began_s = now_s;
        }
        break;
      case 1:
        node->BeginReset(now_s);
        if (before == NodePhase::kFault) {
          // A rebooted CiA 402 drive is configured again (SDO set-up) before it enables.
          FUZZ_CHECK((node->phase() == NodePhase::kEnabling || node->phase() == NodePhase::kConfiguring) &&
                         node->fault() == can::NodeFault::kNone,
                     "reset");
          seen.reset_pending = true;
          seen.reset_record = record_;
          seen.reset_s = now_s;
          seen.last_feedback_s = now_s;  // the node restarts its freshness clock (a grace of one stale window)
          seen.ticked_in_enabling = false;
          seen.enable_began_s = now_s;
        } else {
          FUZZ_CHECK(node->phase() == before, "a reset of a node not in fault changed its phase");
        }
        break;
      default:
        node->BeginDisable(now_s);
        disabled_ = true;  // the drive's last step (Stop): the record sequence ends here
        break;
    }
  }

  void Run(const std::uint8_t* data, std::size_t size) {
    // FUZZ_CAN_TRACE=1: print each phase change (reading a crash file).
    static const bool trace = std::getenv("FUZZ_CAN_TRACE") != nullptr;
    for (std::size_t at = 0; at + kRecord <= size && !disabled_; at += kRecord) {
      const std::uint8_t* r = data + at;
      ++record_;
      const NodePhase before = node->phase();
      now_s += r[1] * 1e-3;
      const Frame f = FrameOf(r);
      switch (r[0] % 8) {
        case 4: Tick(can::GetF32(f, 0)); break;
        case 5: Lifecycle(f.data[0]); break;
        case 6:
          node->CheckTimeouts(now_s);
          CheckFresh("timeout check");
          break;
        case 7:
          node->ForceFault(static_cast<can::NodeFault>(1 + f.data[0] % 13), now_s, can::GetU32(f, 4));
          FUZZ_CHECK(node->phase() == NodePhase::kFault, "a forced fault did not latch");
          break;
        default: Deliver(f, record_); break;
      }
      if (trace && node->phase() != before) {
        std::fprintf(stderr, "record %zu (op %d) t=%.3f s: %s -> %s %s\n", record_, r[0] % 8, now_s, can::NodePhaseName(before),
                     can::NodePhaseName(node->phase()), can::NodeFaultName(node->fault()));
      }
      CheckNode();
    }
  }

  int protocol{0};
  can::WheelScale scale{};
  can::NodeTiming timing{};
  can::OdriveNodeSettings settings{};
  std::unique_ptr<can::CanNode> node;
  Seen seen{};
  double now_s{0.0};
  std::size_t record_{0};
  bool disabled_{false};
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  // Bounded: 256 records (2.56 s of CAN cycles at 100 Hz) is deeper than any sequence needs.
  Harness h(data[0]);
  h.Run(data + 1, std::min<std::size_t>(size - 1, 256 * kRecord));
  return 0;
}
