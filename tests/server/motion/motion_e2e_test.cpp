// Planned motion end to end: the real mecanumd binary on the simulated drive,
// driven over REST and the WebSocket.
//
// Limits "at every cycle": the loop itself folds every cycle's wheel commands
// (and measured speeds) into the plan's peak ratios (state "plan.peak_ratios":
// max |u_i|/limit_i and max |du_i/dt|/accel_limit_i over every cycle of the
// plan); the tests assert them <= 1. Independently, a WebSocket client
// subscribed at the highest rate (200 Hz) checks every snapshot it receives
// against the limits, and the speed change between snapshots against the
// acceleration limit times the cycles between them (from "seq").

#include "tests/server/support/mecanumd_process.hpp"
#include "tests/server/ws/ws_test_client.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <thread>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

constexpr double kPi = std::numbers::pi;

// The paper preset's limits (config/paper_mecanum.json).
constexpr double kSpeedLimit_rad_s = 30.0;
constexpr double kAccelLimit_rad_s2 = 60.0;

bool Tracking(const json& state) {
  return state["plan"].is_object() && (state["plan"]["state"] == "running" || state["plan"]["state"] == "settling");
}

// Starts a plan and waits for it to end; returns the final state.
json RunPlan(httplib::Client& client, const std::string& path, const json& body, json* reply_out = nullptr) {
  const JsonReply reply = SendJson(client, "POST", path, body);
  EXPECT_EQ(reply.status, 200) << reply.raw;
  if (reply_out != nullptr) *reply_out = reply.body;
  if (reply.status != 200) return Get(client, "/api/v1/state").body;
  const auto limit = std::chrono::milliseconds(static_cast<int>(reply.body["duration_s"].get<double>() * 1000) + 5000);
  // The reply can come before the loop's first cycle of the plan: wait for
  // this plan (by id) to have ended, not for "no plan running".
  const json plan_id = reply.body["plan_id"];
  const json st = WaitForState(
      client, [&](const json& s) { return s.is_object() && s["plan"].is_object() && s["plan"]["id"] == plan_id && !Tracking(s); },
      limit);
  // Let the wheels ramp to zero.
  return WaitForState(client, [](const json& s) { return s["mode"] == "idle"; }, 2s);
}

// Idle means the commands are zero; the simulated wheels still coast for a
// few time constants. At rest: every measured wheel speed is (numerically) zero.
bool AtRest(const json& state) {
  if (state["mode"] != "idle") return false;
  for (const json& w : state["wheels"]) {
    if (std::abs(w["measured_rad_s"].get<double>()) > 1e-6) return false;
  }
  return true;
}

void ResetOdometry(httplib::Client& client) {
  WaitForState(client, AtRest, 3s);
  ASSERT_EQ(SendJson(client, "POST", "/api/v1/odometry/reset", {{"x", 0}, {"y", 0}, {"theta", 0}}).status, 200);
  std::this_thread::sleep_for(20ms);
}

void ExpectWithinLimits(const json& plan) {
  EXPECT_LE(plan["peak_ratios"]["command_speed"].get<double>(), 1.0 + 1e-9) << plan.dump();
  EXPECT_LE(plan["peak_ratios"]["command_accel"].get<double>(), 1.0 + 1e-9) << plan.dump();
  EXPECT_LE(plan["peak_ratios"]["measured_speed"].get<double>(), 1.0 + 1e-9) << plan.dump();
  EXPECT_GT(plan["peak_ratios"]["command_speed"].get<double>(), 0.5) << "it did drive fast: " << plan.dump();
}

// The WebSocket's view: every snapshot within the speed limit, every change
// between snapshots within the acceleration limit over the cycles between them.
struct WsLimitCheck {
  std::size_t snapshots{0};
  double worst_speed_ratio{0.0};
  double worst_accel_ratio{0.0};
};

WsLimitCheck CheckTelemetry(const std::vector<test::WsMessage>& messages) {
  WsLimitCheck out;
  json prev;
  for (const test::WsMessage& m : messages) {
    const json t = json::parse(m.text, nullptr, false);
    if (!t.is_object() || t.value("type", "") != "telemetry" || !Tracking(t)) {
      prev = json();
      continue;
    }
    ++out.snapshots;
    for (std::size_t i = 0; i < t["wheels"].size(); ++i) {
      const double u = t["wheels"][i]["command_rad_s"].get<double>();
      out.worst_speed_ratio = std::max(out.worst_speed_ratio, std::abs(u) / kSpeedLimit_rad_s);
      if (prev.is_object()) {
        // The loop's ramps run on the measured period (a late cycle steps
        // further), so the limit is on the change over the time between them.
        const double dt_s = t["time_s"].get<double>() - prev["time_s"].get<double>();
        const double du = std::abs(u - prev["wheels"][i]["command_rad_s"].get<double>());
        if (dt_s > 0) out.worst_accel_ratio = std::max(out.worst_accel_ratio, du / (kAccelLimit_rad_s2 * dt_s));
      }
    }
    prev = t;
  }
  return out;
}

class Motion : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = new MecanumdProcess(); }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override {
    client_ = std::make_unique<httplib::Client>(server_->Client());
    client_->set_read_timeout(10, 0);
    // A clean start: not moving, no e-stop, at the origin.
    (void)Send(*client_, "DELETE", "/api/v1/estop", "");
    (void)Send(*client_, "POST", "/api/v1/cmd/stop", "");
    WaitForState(*client_, [](const json& s) { return s["mode"] == "idle"; }, 3s);
    ResetOdometry(*client_);
  }
  static MecanumdProcess* server_;
  std::unique_ptr<httplib::Client> client_;
};
MecanumdProcess* Motion::server_ = nullptr;

TEST_F(Motion, GotoEndsWithinOneCentimetreAndOneHundredthOfARadian) {
  json reply;
  const json st = RunPlan(*client_, "/api/v1/cmd/goto", {{"x_m", 1.2}, {"y_m", -0.4}, {"theta_rad", 1.0}}, &reply);
  EXPECT_EQ(reply["accepted"], true);
  EXPECT_GT(reply["plan_id"].get<int>(), 0);
  EXPECT_EQ(st["plan"]["state"], "completed") << st.dump();
  EXPECT_EQ(st["plan"]["end_reason"], "plan_completed");
  EXPECT_NEAR(st["pose"]["x"].get<double>(), 1.2, 0.01);
  EXPECT_NEAR(st["pose"]["y"].get<double>(), -0.4, 0.01);
  EXPECT_NEAR(st["pose"]["theta"].get<double>(), 1.0, 0.01);
  ExpectWithinLimits(st["plan"]);
  // Executed against planned: the settling adds little.
  EXPECT_NEAR(st["plan"]["elapsed_s"].get<double>(), reply["duration_s"].get<double>(), 0.5);
}

TEST_F(Motion, StraightLineDurationIsTheTrapezoidAtTheTrackingFraction) {
  // 2 m along x: every wheel at v/r; limits 0.9 * (30 rad/s, 60 rad/s^2) at
  // r = 0.05 m: v = 1.35 m/s, a = 2.7 m/s^2: T = 2/1.35 + 1.35/2.7.
  const JsonReply plan = SendJson(*client_, "POST", "/api/v1/motion/plan", {{"x_m", 2.0}, {"y_m", 0.0}, {"theta_rad", 0.0}});
  ASSERT_EQ(plan.status, 200) << plan.raw;
  const double expected = 2.0 / 1.35 + 1.35 / 2.7;
  EXPECT_NEAR(plan.body["duration_s"].get<double>(), expected, 0.02 * expected);
  EXPECT_EQ(plan.body["limit_fraction"].get<double>(), 0.9);
  ASSERT_GT(plan.body["samples"].size(), 10u);
  EXPECT_EQ(plan.body["samples"][plan.body["samples"].size() / 2]["limit"], "speed");
  EXPECT_EQ(plan.body["samples"][0]["limit"], "stop");
  // The preview moved nothing.
  const JsonReply st = Get(*client_, "/api/v1/state");
  EXPECT_EQ(st.body["mode"], "idle");
  EXPECT_NEAR(st.body["pose"]["x"].get<double>(), 0.0, 1e-6);
}

struct PathCase {
  const char* name;
  json body;
};

TEST_F(Motion, SquareFigureEightAndStrafeWhileTurningAreFollowedWithinTwoCentimetres) {
  json eight = json::array();
  for (int i = 1; i <= 16; ++i) {
    const double t = 2 * kPi * i / 16;
    eight.push_back({{"x_m", 1.0 * std::sin(t)}, {"y_m", 1.0 * std::sin(t) * std::cos(t)}});
  }
  const std::vector<PathCase> cases = {
      {"square", {{"waypoints", json::array({{{"x_m", 1}, {"y_m", 0}}, {{"x_m", 1}, {"y_m", 1}}, {{"x_m", 0}, {"y_m", 1}}, {{"x_m", 0}, {"y_m", 0}}})},
                  {"heading", "fixed"}, {"speed_scale", 1}}},
      {"figure_eight", {{"waypoints", eight}, {"heading", "path"}, {"speed_scale", 1}}},
      {"strafe_while_turning",
       {{"waypoints", json::array({{{"x_m", 0}, {"y_m", 1.5}, {"theta_rad", kPi}}, {{"x_m", 1.0}, {"y_m", 1.5}, {"theta_rad", 0.0}}})},
        {"heading", "waypoints"}, {"speed_scale", 1}}},
  };
  test::WsTestClient ws;
  ASSERT_EQ(ws.Connect(server_->ws_port()), 101);
  ws.SendJson({{"type", "subscribe"}, {"rate_hz", 200}});
  for (const PathCase& c : cases) {
    SCOPED_TRACE(c.name);
    ResetOdometry(*client_);
    json reply;
    const json st = RunPlan(*client_, "/api/v1/cmd/path", c.body, &reply);
    EXPECT_EQ(st["plan"]["state"], "completed") << st.dump();
    EXPECT_LT(st["plan"]["tracking_error"]["max_xy_m"].get<double>(), 0.02) << st["plan"].dump();
    EXPECT_LT(st["plan"]["tracking_error"]["max_theta_rad"].get<double>(), 0.02) << st["plan"].dump();
    ExpectWithinLimits(st["plan"]);
    const json& last = c.body["waypoints"].back();
    EXPECT_NEAR(st["pose"]["x"].get<double>(), last["x_m"].get<double>(), 0.01);
    EXPECT_NEAR(st["pose"]["y"].get<double>(), last["y_m"].get<double>(), 0.01);
    std::printf("%s: planned %.3f s, executed %.3f s, max tracking error %.4f m %.4f rad\n", c.name,
                reply["duration_s"].get<double>(), st["plan"]["elapsed_s"].get<double>(),
                st["plan"]["tracking_error"]["max_xy_m"].get<double>(), st["plan"]["tracking_error"]["max_theta_rad"].get<double>());
  }
  const WsLimitCheck check = CheckTelemetry(ws.Messages());
  EXPECT_GT(check.snapshots, 500u);
  EXPECT_LE(check.worst_speed_ratio, 1.0 + 1e-9);
  EXPECT_LE(check.worst_accel_ratio, 1.0 + 1e-9);
  std::printf("websocket: %zu snapshots while tracking, worst speed ratio %.4f, worst accel ratio %.4f\n", check.snapshots,
              check.worst_speed_ratio, check.worst_accel_ratio);
}

TEST_F(Motion, TwistDuringAPlanIs409UnlessItPreempts) {
  ASSERT_EQ(SendJson(*client_, "POST", "/api/v1/cmd/goto", {{"x_m", 3.0}, {"y_m", 0.0}, {"speed_scale", 0.3}}).status, 200);
  std::this_thread::sleep_for(200ms);
  const JsonReply refused = SendJson(*client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.1}});
  EXPECT_EQ(refused.status, 409) << refused.raw;
  EXPECT_EQ(refused.body["error"]["code"], "plan_active");
  EXPECT_TRUE(Tracking(Get(*client_, "/api/v1/state").body));

  const JsonReply preempt = SendJson(*client_, "POST", "/api/v1/cmd/twist", {{"vx", 0.1}, {"preempt", true}});
  EXPECT_EQ(preempt.status, 200) << preempt.raw;
  const json st = WaitForState(*client_, [](const json& s) { return !Tracking(s); }, 1s);
  EXPECT_EQ(st["plan"]["state"], "cancelled");
  EXPECT_EQ(st["plan"]["end_reason"], "plan_preempted");
  EXPECT_EQ(st["command"]["kind"], "twist");
}

TEST_F(Motion, StopCancelsAndANewGotoReplacesTheRunningOne) {
  ASSERT_EQ(SendJson(*client_, "POST", "/api/v1/cmd/goto", {{"x_m", 3.0}, {"y_m", 0.0}, {"speed_scale", 0.3}}).status, 200);
  std::this_thread::sleep_for(300ms);
  ASSERT_EQ(Send(*client_, "POST", "/api/v1/cmd/stop", "").status, 200);
  json st = WaitForState(*client_, [](const json& s) { return s["mode"] == "idle"; }, 2s);
  EXPECT_EQ(st["plan"]["state"], "cancelled");
  EXPECT_EQ(st["plan"]["end_reason"], "stop_requested");

  const JsonReply first = SendJson(*client_, "POST", "/api/v1/cmd/goto", {{"x_m", 3.0}, {"y_m", 0.0}, {"speed_scale", 0.5}});
  ASSERT_EQ(first.status, 200);
  std::this_thread::sleep_for(400ms);
  json second_reply;
  st = RunPlan(*client_, "/api/v1/cmd/goto", {{"x_m", 0.0}, {"y_m", 0.5}, {"theta_rad", 0.5}}, &second_reply);
  EXPECT_GT(second_reply["plan_id"].get<int>(), first.body["plan_id"].get<int>());
  EXPECT_EQ(st["plan"]["id"], second_reply["plan_id"]);
  EXPECT_EQ(st["plan"]["state"], "completed") << st.dump();
  EXPECT_NEAR(st["pose"]["x"].get<double>(), 0.0, 0.01);
  EXPECT_NEAR(st["pose"]["y"].get<double>(), 0.5, 0.01);
}

TEST_F(Motion, EStopCancelsAndClearingDoesNotResume) {
  ASSERT_EQ(SendJson(*client_, "POST", "/api/v1/cmd/goto", {{"x_m", 3.0}, {"y_m", 0.0}, {"speed_scale", 0.3}}).status, 200);
  std::this_thread::sleep_for(300ms);
  ASSERT_EQ(Send(*client_, "POST", "/api/v1/estop", "").status, 200);
  json st = WaitForState(*client_, [](const json& s) { return !Tracking(s); }, 1s);
  EXPECT_EQ(st["plan"]["state"], "cancelled");
  EXPECT_EQ(st["plan"]["end_reason"], "estop_latched");
  const JsonReply refused = SendJson(*client_, "POST", "/api/v1/cmd/goto", {{"x_m", 1.0}, {"y_m", 0.0}});
  EXPECT_EQ(refused.status, 409);
  EXPECT_EQ(refused.body["error"]["code"], "estop_latched");
  ASSERT_EQ(Send(*client_, "DELETE", "/api/v1/estop", "").status, 200);
  st = WaitForState(*client_, AtRest, 2s);
  const double x = st["pose"]["x"].get<double>();
  std::this_thread::sleep_for(500ms);
  st = Get(*client_, "/api/v1/state").body;
  EXPECT_EQ(st["mode"], "idle");
  EXPECT_EQ(st["plan"]["state"], "cancelled");
  EXPECT_NEAR(st["pose"]["x"].get<double>(), x, 1e-6);
}

TEST_F(Motion, GetMotionShowsPlanProgressAndError) {
  const JsonReply go = SendJson(*client_, "POST", "/api/v1/cmd/goto", {{"x_m", 1.5}, {"y_m", 0.0}, {"speed_scale", 0.5}});
  ASSERT_EQ(go.status, 200);
  std::this_thread::sleep_for(400ms);
  const JsonReply m = Get(*client_, "/api/v1/motion");
  ASSERT_EQ(m.status, 200) << m.raw;
  EXPECT_EQ(m.body["plan"]["id"], go.body["plan_id"]);
  EXPECT_EQ(m.body["plan"]["kind"], "goto");
  EXPECT_EQ(m.body["plan"]["state"], "running");
  EXPECT_GT(m.body["plan"]["progress"].get<double>(), 0.0);
  EXPECT_LT(m.body["plan"]["progress"].get<double>(), 1.0);
  EXPECT_GT(m.body["plan"]["remaining_s"].get<double>(), 0.0);
  EXPECT_LT(m.body["plan"]["tracking_error"]["xy_m"].get<double>(), 0.02);
  EXPECT_EQ(Get(*client_, "/api/v1/state").body["command"]["kind"], "plan");
}

TEST_F(Motion, BadRequestsAreRefusedNamingTheFieldAndChangeNothing) {
  json many = json::array();
  for (int i = 0; i < 1001; ++i) many.push_back({{"x_m", i + 1}, {"y_m", 0}});
  struct Bad {
    std::string path;
    json body;
    int status;
    std::string code;
    std::string field;
  };
  const std::vector<Bad> bad = {
      {"/api/v1/cmd/goto", {{"y_m", 1}}, 400, "missing_field", "x_m"},
      {"/api/v1/cmd/goto", {{"x_m", "1"}, {"y_m", 1}}, 400, "invalid_type", "x_m"},
      {"/api/v1/cmd/goto", {{"x_m", 1}, {"y_m", 1e7}}, 400, "out_of_range", "y_m"},
      {"/api/v1/cmd/goto", {{"x_m", 1}, {"y_m", 1}, {"speed_scale", 0}}, 400, "out_of_range", "speed_scale"},
      {"/api/v1/cmd/goto", {{"x_m", 1}, {"y_m", 1}, {"speed_scale", 1.5}}, 400, "out_of_range", "speed_scale"},
      {"/api/v1/cmd/goto", {{"x_m", 1}, {"y_m", 1}, {"speed", 1}}, 400, "unknown_field", "speed"},
      {"/api/v1/cmd/goto", {{"x_m", 0}, {"y_m", 0}, {"theta_rad", 0}}, 422, "zero_length", "waypoints"},
      {"/api/v1/cmd/path", {{"heading", "path"}}, 400, "missing_field", "waypoints"},
      {"/api/v1/cmd/path", {{"waypoints", {{"x_m", 1}}}}, 400, "invalid_type", "waypoints"},
      {"/api/v1/cmd/path", {{"waypoints", json::array()}}, 400, "missing_field", "waypoints"},
      {"/api/v1/cmd/path", {{"waypoints", many}}, 400, "too_many_waypoints", "waypoints"},
      {"/api/v1/cmd/path", {{"waypoints", json::array({{{"x_m", 1}}})}}, 400, "missing_field", "waypoints/0/y_m"},
      {"/api/v1/cmd/path", {{"waypoints", json::array({{{"x_m", 1}, {"y_m", 0}}, {{"x_m", 2}, {"y_m", 0}, {"z", 1}}})}}, 400, "unknown_field", "waypoints/1/z"},
      {"/api/v1/cmd/path", {{"waypoints", json::array({{{"x_m", 1}, {"y_m", 0}, {"theta_rad", 1}}})}, {"heading", "path"}}, 400, "not_allowed", "waypoints/0/theta_rad"},
      {"/api/v1/cmd/path", {{"waypoints", json::array({{{"x_m", 1}, {"y_m", 0}}, {{"x_m", 1}, {"y_m", 0}}})}}, 422, "waypoint_too_close", "waypoints/1"},
      {"/api/v1/cmd/path", {{"waypoints", json::array({{{"x_m", 1}, {"y_m", 0}}})}, {"heading", "sideways"}}, 400, "invalid_value", "heading"},
      {"/api/v1/cmd/path", {{"waypoints", json::array({{{"x_m", 1}, {"y_m", 0}}})}, {"corner_tolerance_m", -1}}, 400, "out_of_range", "corner_tolerance_m"},
      {"/api/v1/motion/plan", {{"x_m", 1}, {"y_m", 1}, {"speed_scale", -1}}, 400, "out_of_range", "speed_scale"},
      {"/api/v1/cmd/twist", {{"vx", 0.1}, {"preempt", "yes"}}, 400, "invalid_type", "preempt"},
  };
  const json before = Get(*client_, "/api/v1/state").body;
  for (const Bad& b : bad) {
    const JsonReply r = SendJson(*client_, "POST", b.path, b.body);
    EXPECT_EQ(r.status, b.status) << b.path << " " << b.body.dump().substr(0, 200) << " -> " << r.raw.substr(0, 300);
    EXPECT_EQ(r.body["error"]["code"], b.code) << r.raw.substr(0, 300);
    EXPECT_EQ(r.body["error"]["field"], b.field) << r.raw.substr(0, 300);
    EXPECT_NE(r.body["error"]["message"].get<std::string>().find(b.field), std::string::npos) << r.raw.substr(0, 300);
  }
  const json after = Get(*client_, "/api/v1/state").body;
  EXPECT_EQ(after["mode"], "idle");
  for (const char* k : {"x", "y", "theta"}) EXPECT_NEAR(after["pose"][k].get<double>(), before["pose"][k].get<double>(), 1e-6) << k;
  EXPECT_EQ(after["plan"], before["plan"]);
}

TEST_F(Motion, WebSocketGotoPlanAndMotionMessages) {
  test::WsTestClient ws;
  ASSERT_EQ(ws.Connect(server_->ws_port()), 101);
  ASSERT_TRUE(ws.NextOfType("hello"));
  ws.SendJson({{"type", "plan"}, {"id", 1}, {"x_m", 0.5}, {"y_m", 0.0}});
  auto plan = ws.NextReply();
  ASSERT_TRUE(plan);
  EXPECT_EQ((*plan)["type"], "plan") << plan->dump().substr(0, 200);
  EXPECT_GT((*plan)["duration_s"].get<double>(), 0.0);

  ws.SendJson({{"type", "goto"}, {"id", 2}, {"x_m", 0.5}, {"y_m", 0.2}, {"theta_rad", 0.3}});
  auto ack = ws.NextReply();
  ASSERT_TRUE(ack);
  EXPECT_EQ((*ack)["type"], "ack") << ack->dump();
  EXPECT_GT((*ack)["plan_id"].get<int>(), 0);

  ws.SendJson({{"type", "twist"}, {"id", 3}, {"vx", 0.1}});
  auto err = ws.NextReply();
  ASSERT_TRUE(err);
  EXPECT_EQ((*err)["code"], "plan_active") << err->dump();

  ws.SendJson({{"type", "goto"}, {"id", 4}, {"x_m", 0.0}, {"y_m", 0.0}});
  err = ws.NextReply();
  ASSERT_TRUE(err);
  EXPECT_EQ((*err)["code"], "not_at_rest") << err->dump();

  ws.SendJson({{"type", "motion"}, {"id", 5}});
  auto m = ws.NextReply();
  ASSERT_TRUE(m);
  EXPECT_EQ((*m)["type"], "motion");
  EXPECT_EQ((*m)["plan"]["id"], (*ack)["plan_id"]);
  const json st = WaitForState(*client_, [](const json& s) { return !Tracking(s) && s["mode"] == "idle"; }, 5s);
  EXPECT_EQ(st["plan"]["state"], "completed");
  EXPECT_NEAR(st["pose"]["x"].get<double>(), 0.5, 0.01);
}

TEST(MotionFault, AFaultMidPlanStopsIt) {
  json config = DefaultConfig();
  config["drive"]["sim"]["faults"] = json::array({{{"wheel", "rear_right"}, {"fault", "drive_error"}, {"at_s", 1.5}, {"persistent", false}}});
  MecanumdProcess server(ProcessOptions().WithConfig(config));
  httplib::Client client = server.Client();
  WaitForState(client, [](const json& s) { return s["time_s"].get<double>() > 0.2; }, 2s);
  ASSERT_EQ(SendJson(client, "POST", "/api/v1/cmd/goto", {{"x_m", 5.0}, {"y_m", 0.0}, {"speed_scale", 0.5}}).status, 200);
  const json st = WaitForState(client, [](const json& s) { return s["mode"] == "fault"; }, 5s);
  ASSERT_EQ(st["mode"], "fault") << st.dump();
  EXPECT_EQ(st["plan"]["state"], "aborted");
  EXPECT_EQ(st["plan"]["end_reason"], "drive_fault");
  for (const json& w : st["wheels"]) EXPECT_EQ(w["command_rad_s"].get<double>(), 0.0);
  const JsonReply again = SendJson(client, "POST", "/api/v1/cmd/goto", {{"x_m", 0.0}, {"y_m", 0.0}});
  EXPECT_EQ(again.status, 409);
  EXPECT_EQ(again.body["error"]["code"], "fault_active");
}

}  // namespace
}  // namespace mecanumd::server_test
