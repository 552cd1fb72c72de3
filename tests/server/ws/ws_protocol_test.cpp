// ws::Protocol without a transport: what a motion ack carries. Regression for
// a fuzz finding (tests/fuzz/corpus/fuzz_ws_messages/crash-twist-ack): the
// ack was built from a reference into a temporary that had already died, so
// its wheel speeds were read from a dead stack frame (ASan:
// stack-use-after-scope); the dev build could send garbage.

#include "core/config/config_json.hpp"
#include "core/drive/drive_factory.hpp"
#include "core/loop/control_loop.hpp"
#include "server/command_service.hpp"
#include "server/config_store.hpp"
#include "server/ws/ws_protocol.hpp"

#include <gtest/gtest.h>

namespace mecanumd::server::ws {
namespace {

using nlohmann::json;

class ProtocolTest : public ::testing::Test {
 protected:
  ProtocolTest()
      : config_(LoadConfigFile(MECANUMD_SOURCE_DIR "/config/paper_mecanum.json")),
        loop_(config_, MakeDrive(config_)),
        store_(config_),
        commands_(loop_, store_),
        protocol_(commands_, 200.0) {
    loop_.Start();
  }
  ~ProtocolTest() override { (void)loop_.Shutdown(); }

  json Ack(std::string_view text) {
    const Outcome out = protocol_.HandleText(text, 1);
    loop_.Step(0.001);
    EXPECT_TRUE(out.reply);
    EXPECT_TRUE(out.motion_accepted);
    return out.reply ? json::parse(*out.reply) : json();
  }

  RobotConfig config_;
  ControlLoop loop_;
  ConfigStore store_;
  CommandService commands_;
  Protocol protocol_;
};

// The docs' example: 5 m/s forward needs 100 rad/s per wheel, scaled to 30 (k = 0.3).
TEST_F(ProtocolTest, TwistAckCarriesTheSaturatedReply) {
  const json ack = Ack(R"({"type":"twist","vx":5,"id":3})");
  EXPECT_EQ(ack["type"], "ack");
  EXPECT_EQ(ack["id"], 3);
  ASSERT_EQ(ack["wheel_speeds_rad_s"].size(), 4u);
  for (const auto& u : ack["wheel_speeds_rad_s"]) EXPECT_NEAR(u.get<double>(), 30.0, 1e-9);
  EXPECT_NEAR(ack["scale"].get<double>(), 0.3, 1e-12);
  EXPECT_NEAR(ack["twist"]["vx"].get<double>(), 1.5, 1e-12);
}

TEST_F(ProtocolTest, WheelsAckCarriesTheScaledSpeeds) {
  const json ack = Ack(R"({"type":"wheels","wheel_speeds_rad_s":[60,-60,60,-60],"id":"w"})");
  EXPECT_EQ(ack["id"], "w");
  ASSERT_EQ(ack["wheel_speeds_rad_s"].size(), 4u);
  EXPECT_NEAR(ack["wheel_speeds_rad_s"][0].get<double>(), 30.0, 1e-9);
  EXPECT_NEAR(ack["wheel_speeds_rad_s"][1].get<double>(), -30.0, 1e-9);
  EXPECT_NEAR(ack["scale"].get<double>(), 0.5, 1e-12);
}

}  // namespace
}  // namespace mecanumd::server::ws
