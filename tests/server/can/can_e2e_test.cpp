// The real mecanumd binary on the SocketCAN backend, end to end: the test
// holds one end of a frame socketpair with the simulated drive nodes
// (core/drive/can/sim) on their own thread and clock, and hands the other end
// to mecanumd with --can-fd (what a privileged launcher does with a bound
// can0 socket). Everything between the REST/WebSocket request and the CAN
// frames is the production path: the command path, the loop, the CiA 402 or
// ODrive state machines, the unit conversion, the fault handling.
//
// Both shipped presets (config/socketcan_odrive.json, socketcan_cia402.json),
// with the host-side timeouts widened for a shared test machine and the loop
// at normal priority.

#include "core/config/config_json.hpp"
#include "core/drive/can/sim/sim_from_config.hpp"
#include "tests/server/support/mecanumd_process.hpp"
#include "tests/server/ws/ws_test_client.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <thread>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
using mecanumd::test::WsTestClient;

json PresetJson(const std::string& name) {
  json j = json::parse(std::ifstream(SourceDir() + "/config/" + name));
  // Half the presets' 1 kHz, the CAN rate still a divider of it (at normal priority on a shared machine).
  j["loop"]["rate_hz"] = 2 * j["drive"]["socketcan"]["can_rate_hz"].get<int>();
  j["loop"]["realtime"]["enabled"] = false;
  j["drive"]["socketcan"]["heartbeat_lost_periods"] = 10;
  j["drive"]["socketcan"]["stale_feedback_cycles"] = 50;
  j["drive"]["socketcan"]["drive_watchdog_s"] = 0.5;
  j["drive"]["socketcan"]["interface"] = "can-not-opened";  // --can-fd is used instead
  return j;
}

// The drives' side: simulated nodes matching the config on one socketpair end,
// stepped on their own thread every 2 ms; the other end goes to mecanumd.
struct SimulatedBus {
  explicit SimulatedBus(const json& config_json) : config(ConfigFromJson(config_json, "test")) {
    auto [host, drives] = can::CanSocket::Pair();
    host_end = std::move(host);
    bus = std::make_unique<can::sim::SimBus>(std::move(drives));
    can::sim::AddNodesFromConfig(config, *bus);
  }
  ~SimulatedBus() { bus->StopThread(); }
  void Run() { bus->RunThread(0.002); }
  std::vector<std::string> Args() const { return {"--can-fd", std::to_string(host_end.fd())}; }

  // Reads every node under the bus lock.
  template <typename Fn>
  auto Nodes(Fn fn) {
    decltype(fn(*bus)) result{};
    bus->With([&](can::sim::SimBus& b) { result = fn(b); });
    return result;
  }
  bool AllEnabled() {
    return Nodes([](can::sim::SimBus& b) {
      bool all = true;
      for (std::size_t i = 0; i < b.node_count(); ++i) all = all && b.node(i).enabled();
      return all;
    });
  }
  bool AllStoppedAndDisabled() {
    return Nodes([](can::sim::SimBus& b) {
      bool all = true;
      for (std::size_t i = 0; i < b.node_count(); ++i) all = all && !b.node(i).enabled() && b.node(i).velocity_turns_s() == 0.0;
      return all;
    });
  }
  bool AllAtZero() {
    for (double v : VelocitiesTurnsS()) {
      if (v != 0.0) return false;
    }
    return true;
  }
  std::vector<double> VelocitiesTurnsS() {
    return Nodes([](can::sim::SimBus& b) {
      std::vector<double> v;
      for (std::size_t i = 0; i < b.node_count(); ++i) v.push_back(b.node(i).velocity_turns_s());
      return v;
    });
  }

  RobotConfig config;
  can::CanSocket host_end;
  std::unique_ptr<can::sim::SimBus> bus;
};

bool WaitFor(const std::function<bool()>& predicate, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (predicate()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return predicate();
}

// The motor speed (turns/s) a wheel speed becomes on wheel `w`'s drive.
double MotorTurnsS(const RobotConfig& config, std::size_t w, double wheel_rad_s) {
  const CanWheelSettings& cw = config.drive.socketcan.wheels[w];
  return wheel_rad_s * cw.gear_ratio * cw.direction / (2.0 * std::numbers::pi);
}

class CanEndToEnd : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    config_json = PresetJson(GetParam());
    sim = std::make_unique<SimulatedBus>(config_json);
    sim->Run();
    ProcessOptions options;
    options.WithConfig(config_json).WithArgs(sim->Args());
    options.inherit_fds = {sim->host_end.fd()};
    process = std::make_unique<MecanumdProcess>(options);
    // mecanumd owns its copy now; ours would keep the socket open after it exits.
    sim->host_end.Close();
  }
  void TearDown() override {
    if (process) process.reset();
    sim.reset();
  }

  // Sends a twist and waits until every wheel is measured at its command.
  json DriveAndSettle(httplib::Client& client, const json& twist) {
    const JsonReply reply = SendJson(client, "POST", "/api/v1/cmd/twist", twist);
    EXPECT_EQ(reply.status, 200) << reply.raw;
    return WaitForState(
        client,
        [&](const json& s) {
          // Re-send: the command watchdog (0.5 s) would stop a single twist.
          (void)SendJson(client, "POST", "/api/v1/cmd/twist", twist);
          if (s["mode"] != "moving") return false;
          for (const json& w : s["wheels"]) {
            const double c = w["command_rad_s"].get<double>();
            if (std::abs(c) < 0.5 || std::abs(w["measured_rad_s"].get<double>() - c) > 0.05) return false;
          }
          return true;
        },
        5s);
  }

  json config_json;
  std::unique_ptr<SimulatedBus> sim;
  std::unique_ptr<MecanumdProcess> process;
};

TEST_P(CanEndToEnd, StartsWithEveryDriveEnabledAndReportsTheBus) {
  httplib::Client client = process->Client();
  ASSERT_TRUE(sim->AllEnabled()) << "mecanumd printed its start-up line before every drive was enabled";
  const json state = Get(client, "/api/v1/state").body;
  EXPECT_EQ(state["backend"]["kind"], "socketcan");
  EXPECT_EQ(state["backend"]["lifecycle"], "active");
  EXPECT_EQ(state["backend"]["ok"], true);
  EXPECT_EQ(state["odometry_source"], "wheel_positions");
  ASSERT_TRUE(state["backend"]["can"].is_object()) << state.dump();
  EXPECT_GT(state["backend"]["can"]["tx_frames"].get<double>(), 0);
  EXPECT_GT(state["backend"]["can"]["rx_frames"].get<double>(), 0);
  const JsonReply metrics = Get(client, "/metrics");
  EXPECT_NE(metrics.raw.find("mecanumd_can_tx_frames_total"), std::string::npos) << metrics.raw.substr(0, 2000);
}

TEST_P(CanEndToEnd, RestTwistTurnsEveryMotorAtTheConvertedSpeed) {
  httplib::Client client = process->Client();
  const json twist{{"vx", 0.2}, {"vy", 0.1}, {"wz", 0.3}};
  const json state = DriveAndSettle(client, twist);
  ASSERT_EQ(state["mode"], "moving") << state.dump();
  const std::vector<double> motor = sim->VelocitiesTurnsS();
  ASSERT_EQ(motor.size(), 4u);
  for (std::size_t w = 0; w < 4; ++w) {
    const double wheel_rad_s = state["wheels"][w]["command_rad_s"].get<double>();
    // The nodes ramp with their own acceleration; settled, they turn at the
    // command times the gear ratio and the mounting sign (mirrored motors).
    EXPECT_NEAR(motor[w], MotorTurnsS(sim->config, w, wheel_rad_s), 0.05 * std::abs(MotorTurnsS(sim->config, w, wheel_rad_s)) + 0.01)
        << "wheel " << w;
  }
  // The measured twist (from the drives' feedback) is the one asked for.
  EXPECT_NEAR(state["measured_twist"]["vx"].get<double>(), 0.2, 0.01);
  EXPECT_NEAR(state["measured_twist"]["vy"].get<double>(), 0.1, 0.01);
  EXPECT_NEAR(state["measured_twist"]["wz"].get<double>(), 0.3, 0.02);
  // Stop: every motor reaches zero (still enabled, holding).
  ASSERT_EQ(SendJson(client, "POST", "/api/v1/cmd/stop", json::object()).status, 200);
  EXPECT_TRUE(WaitFor([&] { return sim->AllAtZero(); }, 3s));
  EXPECT_TRUE(sim->AllEnabled());
}

TEST_P(CanEndToEnd, WebSocketTwistReachesTheDrives) {
  WsTestClient ws;
  ASSERT_EQ(ws.Connect(process->ws_port()), 101);
  ASSERT_TRUE(ws.NextOfType("hello").has_value());
  bool moving = false;
  for (int i = 0; i < 300 && !moving; ++i) {
    ws.SendJson({{"type", "twist"}, {"id", i}, {"vx", 0.0}, {"vy", 0.2}, {"wz", 0.0}});
    const auto reply = ws.NextReply();
    ASSERT_TRUE(reply.has_value());
    ASSERT_EQ((*reply)["type"], "ack") << reply->dump();
    std::this_thread::sleep_for(10ms);
    const std::vector<double> v = sim->VelocitiesTurnsS();
    moving = true;
    for (std::size_t w = 0; w < 4; ++w) moving = moving && std::abs(v[w]) > 0.5;
  }
  EXPECT_TRUE(moving) << "the drives never turned";
  // Closing the commanding WebSocket stops the robot.
  ws.Close();
  EXPECT_TRUE(WaitFor([&] { return sim->AllAtZero(); }, 3s));
}

TEST_P(CanEndToEnd, DriveErrorStopsEveryWheelNamesItAndTheResetCompletesAsynchronously) {
  httplib::Client client = process->Client();
  ASSERT_EQ(DriveAndSettle(client, {{"vx", 0.3}, {"vy", 0.0}, {"wz", 0.0}})["mode"], "moving");
  // rear_right: an ODrive axis error (DRV_FAULT) or a CiA 402 fault with its EMCY.
  const bool odrive = sim->config.drive.socketcan.protocol == CanProtocol::kOdrive;
  can::sim::Outbox out;
  sim->bus->With([&](can::sim::SimBus& b) { b.node(2).RaiseError(odrive ? 0x20 : can::cia402::kEmcyOutputCurrent, b.now_s(), out); });
  for (const auto& f : out) sim->bus->Inject(f);
  const json faulted = WaitForState(client, [](const json& s) { return s["mode"] == "fault"; }, 3s);
  ASSERT_EQ(faulted["mode"], "fault") << faulted.dump();
  EXPECT_EQ(faulted["wheels"][2]["name"], "rear_right");
  EXPECT_FALSE(faulted["wheels"][2]["fault"].is_null()) << faulted["wheels"].dump();
  // All wheels commanded zero, and the healthy drives come to rest.
  for (const json& w : faulted["wheels"]) EXPECT_EQ(w["command_rad_s"], 0.0);
  EXPECT_TRUE(WaitFor(
      [&] {
        const std::vector<double> v = sim->VelocitiesTurnsS();
        return v[0] == 0.0 && v[1] == 0.0 && v[3] == 0.0;
      },
      3s));
  // Motion is refused until the reset.
  EXPECT_EQ(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.1}}).status, 409);
  const JsonReply clear = SendJson(client, "POST", "/api/v1/faults/clear", json::object());
  ASSERT_TRUE(clear.status == 200 || clear.status == 202) << clear.raw;
  const json recovered =
      WaitForState(client, [](const json& s) { return s["mode"] != "fault" && s["fault_reset_pending"] == false; }, 5s);
  EXPECT_NE(recovered["mode"], "fault") << recovered.dump();
  EXPECT_TRUE(WaitFor([&] { return sim->AllEnabled(); }, 3s)) << "the reset did not re-enable every drive";
  EXPECT_EQ(DriveAndSettle(client, {{"vx", 0.1}, {"vy", 0.0}, {"wz", 0.0}})["mode"], "moving");
}

TEST_P(CanEndToEnd, SigtermMidMotionZeroesThenDisablesEveryDrive) {
  httplib::Client client = process->Client();
  ASSERT_EQ(DriveAndSettle(client, {{"vx", 0.3}, {"vy", 0.2}, {"wz", 0.0}})["mode"], "moving");
  EXPECT_EQ(process->Terminate(10000ms), 0) << process->Output();
  // Shut down in order: zero, standstill, disable; nothing left turning or enabled.
  EXPECT_TRUE(sim->AllStoppedAndDisabled()) << process->Output();
  EXPECT_NE(process->Output().find("stopped: wheels commanded 0 rad/s"), std::string::npos) << process->Output();
}

TEST_P(CanEndToEnd, SigkillMidMotionTheDrivesStopThemselves) {
  httplib::Client client = process->Client();
  ASSERT_EQ(DriveAndSettle(client, {{"vx", 0.3}, {"vy", 0.0}, {"wz", 0.2}})["mode"], "moving");
  const auto killed_at = std::chrono::steady_clock::now();
  EXPECT_EQ(process->Signal(SIGKILL), 128 + SIGKILL);
  // The drive-side watchdog (ODrive axis watchdog / CiA 402 heartbeat
  // consumer, 0.5 s here) stops every node with nobody commanding it.
  // Generous bound on a shared machine: the watchdog plus the ramp.
  EXPECT_TRUE(WaitFor([&] { return sim->AllStoppedAndDisabled(); }, 3s));
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
  std::printf("%s: every drive stopped %.3f s after SIGKILL of mecanumd (drive watchdog 0.5 s)\n", GetParam().c_str(), took_s);
}

INSTANTIATE_TEST_SUITE_P(Presets, CanEndToEnd, ::testing::Values("socketcan_odrive.json", "socketcan_cia402.json"),
                         [](const auto& info) { return info.param.substr(10, info.param.size() - 15); });

// Start-up refuses, naming the drive that did not come up and its state.
TEST(CanStartup, RefusesToStartNamingTheDriveThatDidNotComeUp) {
  for (const std::string preset : {"socketcan_odrive.json", "socketcan_cia402.json"}) {
    json config = PresetJson(preset);
    // Long enough for the healthy drives on a loaded machine (CiA 402 set-up is a dozen SDOs each).
    config["drive"]["socketcan"]["startup_timeout_s"] = 3.0;
    SimulatedBus sim(config);
    sim.bus->node(1).faults.silent = true;  // front_right: cable pulled
    sim.Run();
    std::vector<std::string> args{"--config", WriteTempConfig(config), "--port", "0", "--ws-port", "0"};
    for (const std::string& a : sim.Args()) args.push_back(a);
    const RunResult r = RunToExit(args, {}, 15000ms, {sim.host_end.fd()});
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("front_right"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("listening"), std::string::npos) << r.output;
  }
}

TEST(CanStartup, CanFdRefusesWhatIsNotAFrameSocket) {
  // A sim drive with --can-fd.
  {
    auto [a, b] = can::CanSocket::Pair();
    const RunResult r = RunToExit({"--config", SourceDir() + "/config/paper_mecanum.json", "--can-fd", std::to_string(a.fd())}, {},
                                  5000ms, {a.fd()});
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("--can-fd: needs a socketcan drive"), std::string::npos) << r.output;
  }
  const std::string config = WriteTempConfig(PresetJson("socketcan_odrive.json"));
  // Not open in mecanumd.
  {
    const RunResult r = RunToExit({"--config", config, "--can-fd", "250"});
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("CAN descriptor 250: not open"), std::string::npos) << r.output;
  }
  // A regular file.
  {
    const int fd = ::open(config.c_str(), O_RDONLY | O_CLOEXEC);
    ASSERT_GE(fd, 0);
    const RunResult r = RunToExit({"--config", config, "--can-fd", std::to_string(fd)}, {}, 5000ms, {fd});
    ::close(fd);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("not a socket"), std::string::npos) << r.output;
  }
  // Not a number, or stdin/stdout/stderr.
  for (const std::string bad : {"x", "2", "-1", "3.5"}) {
    const RunResult r = RunToExit({"--config", config, "--can-fd", bad});
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("--can-fd: must be an open descriptor number >= 3"), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace mecanumd::server_test
