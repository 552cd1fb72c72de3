// Fault handling over the API, rehearsed with the simulator's scripted faults
// (/drive/sim/faults): the fault shows in the state, motion is refused while
// it is active, and faults/clear clears it unless it persists.

#include "tests/server/support/mecanumd_process.hpp"

#include <gtest/gtest.h>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// The default preset with a drive_error on front_left at 0.3 s of loop time.
json ConfigWithScriptedFault(bool persistent) {
  json config = DefaultConfig();
  config["drive"]["sim"]["faults"] =
      json::array({{{"wheel", "front_left"}, {"fault", "drive_error"}, {"at_s", 0.3}, {"persistent", persistent}}});
  return config;
}

json WaitForFault(httplib::Client& client) {
  return WaitForState(client, [](const json& s) { return s["mode"] == "fault"; }, 5s);
}

TEST(Faults, ScriptedDriveErrorShowsRefusesMotionAndClears) {
  MecanumdProcess server(ProcessOptions().WithConfig(ConfigWithScriptedFault(false)));
  httplib::Client client = server.Client();

  const json st = WaitForFault(client);
  ASSERT_EQ(st["mode"], "fault") << st.dump();
  EXPECT_GE(st["time_s"].get<double>(), 0.3);
  EXPECT_EQ(st["wheels"][0]["name"], "front_left");
  EXPECT_EQ(st["wheels"][0]["fault"], "drive_error");
  EXPECT_TRUE(st["wheels"][1]["fault"].is_null()) << st.dump();

  const JsonReply twist = SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.3}});
  EXPECT_EQ(twist.status, 409) << twist.raw;
  EXPECT_EQ(twist.body["error"]["code"], "fault_active") << twist.raw;

  const JsonReply clear = Send(client, "POST", "/api/v1/faults/clear", "");
  EXPECT_EQ(clear.status, 200) << clear.raw;
  const json after = WaitForState(client, [](const json& s) { return s["mode"] == "idle"; }, 2s);
  EXPECT_EQ(after["mode"], "idle") << after.dump();
  EXPECT_TRUE(after["wheels"][0]["fault"].is_null()) << after.dump();
  // The scripted fault fired once: motion is accepted again.
  EXPECT_EQ(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.1}}).status, 200);
}

TEST(Faults, PersistentScriptedFaultCannotBeCleared) {
  MecanumdProcess server(ProcessOptions().WithConfig(ConfigWithScriptedFault(true)));
  httplib::Client client = server.Client();

  ASSERT_EQ(WaitForFault(client)["mode"], "fault");
  const JsonReply clear = Send(client, "POST", "/api/v1/faults/clear", "");
  EXPECT_EQ(clear.status, 409) << clear.raw;
  EXPECT_EQ(clear.body["error"]["code"], "fault_persists") << clear.raw;
  EXPECT_NE(clear.body["error"]["message"].get<std::string>().find("front_left: drive_error"), std::string::npos)
      << clear.raw;
  const JsonReply state = Get(client, "/api/v1/state");
  EXPECT_EQ(state.body["mode"], "fault") << state.raw;
}

TEST(Faults, ConfigShowsTheScriptedFaultsByWheelName) {
  MecanumdProcess server(ProcessOptions().WithConfig(ConfigWithScriptedFault(true)));
  httplib::Client client = server.Client();
  const JsonReply config = Get(client, "/api/v1/config");
  ASSERT_EQ(config.status, 200) << config.raw;
  EXPECT_EQ(config.body["drive"]["sim"]["faults"],
            json::array({{{"wheel", "front_left"}, {"fault", "drive_error"}, {"at_s", 0.3}, {"persistent", true}}}));
}

}  // namespace
}  // namespace mecanumd::server_test
