#pragma once
// Host side of one CiA 402 drive in profile velocity mode.
//   configure: NMT enter pre-operational; SDO writes, each confirmed before the next:
//              0x6060 = 3 (profile velocity), 0x1017 heartbeat producer, 0x1016:01
//              heartbeat consumer of the controller's heartbeat (the drive-side
//              watchdog), 0x6007 = 3 (quick stop on connection loss), the lean PDO
//              mapping; then NMT start; configured at a heartbeat "operational"
//   enable:    RPDO1 controlword each cycle, stepping shutdown -> switch on ->
//              enable operation from the statusword in TPDO1 (fault: 0x00 then 0x80)
//   each cycle: RPDO1 (controlword 0x000F, target velocity); the drive adds SYNC
//   disable:   target 0 with controlword 0x0006; then NMT enter pre-operational
//   reset:     NMT start if needed, the enable sequence from fault reset; done only
//              with a heartbeat "operational" received after the reset began
//   reboot:    a boot-up message (0x700+id, 0x00) or a heartbeat "pre-operational"
//              means the drive lost (or may have lost) its configuration: a fault
//              (drive_rebooted / left_operational), and the reset runs the whole
//              configure sequence again (SDO writes, NMT start) before enabling

#include "core/drive/can/can_node.hpp"
#include "core/drive/can/cia402_protocol.hpp"

#include <array>
#include <initializer_list>

namespace mecanumd::can {

struct Cia402NodeSettings {
  std::uint8_t controller_node_id{0x7F};   ///< the host's heartbeat COB-ID is 0x700 + this
  std::uint16_t heartbeat_producer_ms{100};
  std::uint16_t consumer_timeout_ms{300};  ///< the drive stops when the controller is silent this long
};

struct SdoStep {
  std::uint16_t index{0};
  std::uint8_t subindex{0};
  std::uint32_t value{0};
  std::uint8_t size_bytes{0};
};

class Cia402Node final : public CanNode {
 public:
  static constexpr std::size_t kMaxSdoSteps = 32;

  Cia402Node(std::uint8_t node_id, const WheelScale& scale, const NodeTiming& timing, const Cia402NodeSettings& settings);

  void OnFrame(const Frame& f, double now_s) override;
  [[nodiscard]] std::uint32_t reported_state() const override { return statusword_; }
  [[nodiscard]] const char* reported_state_name() const override;
  [[nodiscard]] cia402::NmtState nmt_state() const { return nmt_state_; }
  /// The configuration writes, in order (tests check them frame by frame).
  [[nodiscard]] std::size_t sdo_step_count() const { return sdo_count_; }
  /// The next reset re-runs the configuration first (the drive rebooted).
  [[nodiscard]] bool needs_setup() const { return needs_setup_; }
  [[nodiscard]] const SdoStep& sdo_step(std::size_t i) const { return sdo_[i]; }

 protected:
  void TickPhase(double now_s, double command_rad_s, NodeFrames& out) override;
  void OnBeginConfigure(double now_s) override;
  void OnBeginEnable(double now_s) override;
  void OnBeginDisable(double now_s) override;
  void OnBeginReset(double now_s) override;

 private:
  void AddSdo(std::uint16_t index, std::uint8_t subindex, std::uint32_t value, std::uint8_t size);
  void MapPdo(std::uint16_t comm_index, std::uint16_t map_index, std::uint32_t cob_id, std::initializer_list<std::uint32_t> entries);
  [[nodiscard]] cia402::State402 state() const { return cia402::DecodeStatusword(statusword_); }

  Cia402NodeSettings settings_;
  std::array<SdoStep, kMaxSdoSteps> sdo_{};
  std::size_t sdo_count_{0};

  // Configuration progress.
  bool sent_preop_{false};
  std::size_t sdo_next_{0};   // next step to send
  bool sdo_waiting_{false};   // step sdo_next_ sent, reply pending
  double sdo_sent_s_{0.0};
  bool sent_start_{false};
  double start_sent_s_{0.0};

  bool needs_setup_{false};      // rebooted / left pre-operational: configure again before enabling
  bool enable_after_setup_{false};  // a reset's re-configuration goes on to the enable sequence
  bool have_statusword_{false};
  std::uint16_t statusword_{0};
  std::uint16_t last_controlword_{0};
  cia402::NmtState nmt_state_{cia402::NmtState::kBootUp};
  double enable_began_s_{0.0};
  bool sent_preop_on_disable_{false};
  bool have_position_{false};
  std::int32_t last_position_{0};
};

}  // namespace mecanumd::can
