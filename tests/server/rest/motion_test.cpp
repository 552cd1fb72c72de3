// The API moves the simulated robot, and its safety rules hold: watchdog,
// stop, e-stop latch.

#include "tests/server/support/mecanumd_process.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <thread>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// A fresh server per test: motion leaves pose and mode behind.
class Motion : public ::testing::Test {
 protected:
  MecanumdProcess server_;
  httplib::Client client_ = server_.Client();
};

TEST_F(Motion, TwistMovesTheRobotForwardAndStateShowsIt) {
  const auto reply = SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}});
  ASSERT_EQ(reply.status, 200) << reply.raw;
  EXPECT_EQ(reply.body["accepted"], true);
  EXPECT_EQ(reply.body["scale"], 1.0);
  ASSERT_EQ(reply.body["wheel_speeds_rad_s"].size(), 4u);
  for (const auto& u : reply.body["wheel_speeds_rad_s"]) EXPECT_NEAR(u.get<double>(), 6.0, 1e-9);  // vx / r
  EXPECT_NEAR(reply.body["twist"]["vx"].get<double>(), 0.3, 1e-12);

  const json moving = WaitForState(client_, [](const json& s) { return s["mode"] == "moving" && s["pose"]["x"].get<double>() > 0.02; }, 1s);
  EXPECT_EQ(moving["mode"], "moving");
  EXPECT_EQ(moving["command"]["kind"], "twist");
  const double x1 = moving["pose"]["x"].get<double>();
  EXPECT_GT(x1, 0.02);
  std::this_thread::sleep_for(100ms);
  const json later = Get(client_, "/api/v1/state").body;
  EXPECT_GT(later["pose"]["x"].get<double>(), x1);
  EXPECT_NEAR(later["pose"]["y"].get<double>(), 0.0, 1e-6);
  EXPECT_GT(later["measured_twist"]["vx"].get<double>(), 0.2);
}

TEST_F(Motion, WatchdogStopsTheRobotAfterWatchdogS) {
  ASSERT_EQ(SendJson(client_, "PATCH", "/api/v1/config", {{"limits", {{"watchdog_s", 0.2}}}}).status, 200);
  const auto start = std::chrono::steady_clock::now();
  ASSERT_EQ(SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vy", 0.2}}).status, 200);
  const json moving = WaitForState(client_, [](const json& s) { return s["mode"] == "moving"; }, 500ms);
  EXPECT_EQ(moving["mode"], "moving");
  const json expired = WaitForState(client_, [](const json& s) { return s["reason"] == "watchdog_expired"; }, 2s);
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(expired["reason"], "watchdog_expired");
  EXPECT_GE(elapsed_s, 0.2);
  EXPECT_LT(elapsed_s, 1.0);  // well before the preset's 0.5 s would have added up with slack
  const json idle = WaitForState(client_, [](const json& s) { return s["mode"] == "idle"; }, 2s);
  EXPECT_EQ(idle["mode"], "idle");
  EXPECT_NEAR(idle["twist"]["vy"].get<double>(), 0.0, 1e-9);
}

TEST_F(Motion, StopRampsDownWithReasonStopRequested) {
  ASSERT_EQ(SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}}).status, 200);
  WaitForState(client_, [](const json& s) { return s["mode"] == "moving"; }, 500ms);
  ASSERT_EQ(Send(client_, "POST", "/api/v1/cmd/stop", "", "").status, 200);
  const json stopped = WaitForState(client_, [](const json& s) { return s["reason"] == "stop_requested" && s["mode"] == "idle"; }, 2s);
  EXPECT_EQ(stopped["reason"], "stop_requested");
  EXPECT_EQ(stopped["mode"], "idle");
}

TEST_F(Motion, EStopLatchesRefusesMotionWith409AndDeleteClears) {
  ASSERT_EQ(SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}}).status, 200);
  ASSERT_EQ(Send(client_, "POST", "/api/v1/estop", "", "").status, 200);
  const json latched = WaitForState(client_, [](const json& s) { return s["mode"] == "estop"; }, 1s);
  EXPECT_EQ(latched["estop"], true);
  EXPECT_EQ(latched["reason"], "estop_latched");

  const auto twist = SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}});
  EXPECT_EQ(twist.status, 409);
  EXPECT_EQ(twist.body["error"]["code"], "estop_latched");
  const auto wheels = SendJson(client_, "POST", "/api/v1/cmd/wheels", {{"wheel_speeds_rad_s", {1, 1, 1, 1}}});
  EXPECT_EQ(wheels.status, 409);
  EXPECT_EQ(wheels.body["error"]["code"], "estop_latched");
  // Still latched a while later, and the robot stopped.
  std::this_thread::sleep_for(200ms);
  const json still = Get(client_, "/api/v1/state").body;
  EXPECT_EQ(still["mode"], "estop");
  EXPECT_NEAR(still["twist"]["vx"].get<double>(), 0.0, 1e-9);

  ASSERT_EQ(Send(client_, "DELETE", "/api/v1/estop", "", "").status, 200);
  const json cleared = WaitForState(client_, [](const json& s) { return s["estop"] == false; }, 1s);
  EXPECT_EQ(cleared["estop"], false);
  EXPECT_NE(cleared["mode"], "moving");  // clearing does not resume motion
  EXPECT_EQ(SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.1}}).status, 200);
}

TEST_F(Motion, WorldFrameTwistUsesTheOdometryHeading) {
  ASSERT_EQ(SendJson(client_, "POST", "/api/v1/odometry/reset", {{"theta", std::numbers::pi / 2}}).status, 200);
  WaitForState(client_, [](const json& s) { return s["pose"]["theta"].get<double>() > 1.5; }, 1s);
  const auto reply = SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}, {"frame", "world"}});
  ASSERT_EQ(reply.status, 200) << reply.raw;
  // Facing world +y, world +x is body -y.
  EXPECT_NEAR(reply.body["twist"]["vx"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(reply.body["twist"]["vy"].get<double>(), -0.3, 1e-9);
  const auto preview = SendJson(client_, "POST", "/api/v1/kinematics/inverse", {{"vx", 0.3}, {"frame", "world"}, {"theta", std::numbers::pi / 2}});
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(reply.body["wheel_speeds_rad_s"][i].get<double>(), preview.body["wheel_speeds_rad_s"][i].get<double>(), 1e-9);
  }
  const json moved = WaitForState(client_, [](const json& s) { return s["pose"]["x"].get<double>() > 0.05; }, 1s);
  EXPECT_GT(moved["pose"]["x"].get<double>(), 0.05);
  EXPECT_NEAR(moved["pose"]["y"].get<double>(), 0.0, 0.01);
  EXPECT_EQ(moved["command"]["frame"], "world");
}

TEST_F(Motion, OversizedTwistIsScaledUniformlyToTheWheelLimit) {
  const auto reply = SendJson(client_, "POST", "/api/v1/cmd/twist", {{"vx", 3.0}, {"vy", 0.0}});
  ASSERT_EQ(reply.status, 200);
  EXPECT_NEAR(reply.body["scale"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(reply.body["twist"]["vx"].get<double>(), 1.5, 1e-12);
  const json st = WaitForState(client_, [](const json& s) { return s["saturation"]["scale"].get<double>() < 0.99; }, 1s);
  EXPECT_NEAR(st["saturation"]["scale"].get<double>(), 0.5, 1e-9);
}

TEST_F(Motion, WheelsCommandDrivesAndRepliesTheForwardTwist) {
  const auto reply = SendJson(client_, "POST", "/api/v1/cmd/wheels", {{"wheel_speeds_rad_s", {60, 60, 60, 60}}});
  ASSERT_EQ(reply.status, 200) << reply.raw;
  EXPECT_NEAR(reply.body["scale"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(reply.body["twist"]["vx"].get<double>(), 1.5, 1e-12);
  const json st = WaitForState(client_, [](const json& s) { return s["command"]["kind"] == "wheels" && s["pose"]["x"].get<double>() > 0.01; }, 1s);
  EXPECT_EQ(st["command"]["kind"], "wheels");
  EXPECT_GT(st["pose"]["x"].get<double>(), 0.01);
}

}  // namespace
}  // namespace mecanumd::server_test
